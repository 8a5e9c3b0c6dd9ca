"""The physics check's replay and the rollouts step the scene with :func:`pose6daug.sim.osc.env_step`: its controller
gives robosuite's own torques bit for bit, and its steps are robosuite's ``env.step`` as far as the physics goes."""

import numpy as np
import pytest

from pose6daug.sim.osc import LeanArm, env_step
from pose6daug.sim.replay import physics_replay
from pose6daug.sim.scene import make_env


def _random_actions(env, n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (n, env.action_dim))
    actions[:, -1] = np.where(np.arange(n) < n // 2, -1.0, 1.0)  # open, then close
    return actions


def test_lean_torques_are_robosuites_own():
    import mujoco

    env = make_env(None, seed=1)
    env.reset()
    arm, rs = LeanArm(env), env.robots[0].part_controllers["right"]
    m, d = env.sim.model._model, env.sim.data._data
    for a in _random_actions(env, 12):
        for k in range(5):
            mujoco.mj_step1(m, d)
            if k == 0:
                arm.command(a)
            arm.torques()
            ours = d.ctrl[arm.actuators].copy()
            theirs = np.clip(rs.run_controller(), arm.lo, arm.hi)  # as env.step runs it, after the goal
            np.testing.assert_array_equal(ours, theirs)
            mujoco.mj_step2(m, d)
    env.close()


@pytest.mark.parametrize("seed", [2, 3])
def test_lean_steps_are_env_steps(seed):
    """The same actions from the same state, through ``env.step`` and through :func:`env_step`, reach the same
    state, bit for bit."""
    envs = [make_env(None, seed=seed) for _ in range(2)]
    for e in envs:
        e.reset()
    actions = _random_actions(envs[0], 30, seed)
    step = env_step(envs[1])
    for a in actions:
        envs[0].step(a)
        step(a)
    np.testing.assert_array_equal(envs[0].sim.get_state().flatten(), envs[1].sim.get_state().flatten())
    for e in envs:
        e.close()


def test_a_foreign_controller_is_replayed_through_env_step(monkeypatch):
    """An environment whose controller the kernel does not implement (here, declared so) replays through robosuite's
    own ``env.step``: the same outcome."""
    outcomes = []
    for supported in (True, False):
        env = make_env(None, seed=4)
        env.reset()
        states, T0 = np.array([env.sim.get_state().flatten()] * 20), env.T_world_obj()
        actions = _random_actions(env, 20)
        monkeypatch.setattr(LeanArm, "supported", staticmethod(lambda env, s=supported: s))
        outcomes.append(physics_replay(env, states, actions, np.array([T0] * 20)))
        env.close()
    assert outcomes[0]["final_position_error_m"] == pytest.approx(outcomes[1]["final_position_error_m"], abs=1e-6)
