"""Recording with command noise (``scene.expert_noise``, DART): the executed command drifts, the expert's own command
is kept beside it, and the datasets train on the expert's."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pose6daug.core.state import absolute_action
from pose6daug.sim.episode import CommandNoise, simulate
from pose6daug.sim.expert import ScriptedExpert
from pose6daug.sim.scene import make_env


def test_command_noise_is_seeded_correlated_and_on_positions_only():
    a = np.array([0.3, -0.4, 0.3, 0.05, 0.0, -0.05, 1.0])  # moving: the full noise
    n1, n2, other = CommandNoise(0.2, 7), CommandNoise(0.2, 7), CommandNoise(0.2, 8)
    x = np.stack([n1(a) for _ in range(400)])
    np.testing.assert_array_equal(x, np.stack([n2(a) for _ in range(400)]))  # same seed, same draws
    assert not np.array_equal(x, np.stack([other(a) for _ in range(400)]))
    np.testing.assert_array_equal(x[:, 3:], np.tile(a[3:], (400, 1)))  # rotation and gripper untouched
    d = x[:, :3] - a[:3]
    assert 0.1 < d.std() < 0.3  # about the stationary std
    lag1 = np.corrcoef(d[:-1, 0], d[1:, 0])[0, 1]
    assert lag1 > 0.6  # temporally correlated (theta 0.2: about 0.8), not white
    np.testing.assert_array_equal(CommandNoise(0.0, 7)(a), a)
    still = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0])  # holding a waypoint: no noise
    np.testing.assert_array_equal(CommandNoise(0.2, 7)(still), still)


def test_a_noisy_recording_keeps_the_experts_command_and_still_succeeds(object_dir):
    env = make_env(object_dir, seed=5)
    env.reset()
    expert = ScriptedExpert()
    expert.reset(env)
    traj, success = simulate(env, expert, horizon=600, noise=CommandNoise(0.2, 5))
    assert success
    executed, command = np.stack(traj["action"].to_numpy()), np.stack(traj["expert_action"].to_numpy())
    moved = np.abs(executed[:, :3] - command[:, :3]).max(1) > 1e-9
    assert moved.mean() > 0.5  # the executed command drifts ...
    np.testing.assert_array_equal(executed[:, 3:], command[:, 3:])  # ... in position only
    # the expert's commands correct the drift: the commanded pose pulls back towards the expert's path
    eef = np.stack(traj["T_world_eef"].to_numpy()).reshape(-1, 4, 4)
    target_cmd, target_exec = absolute_action(command, eef), absolute_action(executed, eef)
    assert not np.allclose(target_cmd[:, :3], target_exec[:, :3])


def test_the_dataset_trains_on_the_experts_command(object_dir):
    from pose6daug.learn.dataset import episode_actions

    class Ep:  # the two columns episode_actions reads, as load_episode gives them
        def __init__(self, traj):
            self.trajectory = traj

        def vectors(self, c):
            return np.stack(self.trajectory[c].to_numpy())

        def matrices(self, c):
            return np.stack(self.trajectory[c].to_numpy()).reshape(-1, 4, 4)

    eye = [np.eye(4).ravel()] * 2
    noisy = pd.DataFrame({"action": [np.full(7, 0.5)] * 2, "expert_action": [np.zeros(7)] * 2, "T_world_eef": eye})
    action, env_action = episode_actions(Ep(noisy))
    np.testing.assert_array_equal(env_action, 0)
    np.testing.assert_allclose(action[:, :3], 0, atol=1e-7)
    plain = noisy.drop(columns=["expert_action"])
    _, env_action = episode_actions(Ep(plain))
    np.testing.assert_array_equal(env_action, 0.5)
