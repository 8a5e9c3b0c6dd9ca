"""Episodes in the project's scene: a policy simulated in the loop (the recorded trajectory's rows), the recorded
simulator states rendered in every camera, and the robot's joints as the recorder and the rollouts read them.  The
expert's recorder (:mod:`pose6daug.sources.expert`), MimicGen-style generation and the HDF5 import build on these."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pose6daug.core.contract import CameraFrames
from pose6daug.core.state import robot_state
from pose6daug.sim import jit
from pose6daug.sim.gripper import pad_gap
from pose6daug.sim.render import MultiCameraRenderer


def attempt_seed(seed: int, attempt: int) -> int:
    """Placement seed of one attempt: a pure function of the episode's scene seed and the attempt number."""
    return int(np.random.SeedSequence([seed, attempt]).generate_state(1)[0])


def robot_joints(env) -> tuple[np.ndarray, float]:
    """The robot's joint positions ``(7,) float64`` and gripper opening (m) now: what the recorder writes as
    ``joint_pos`` and ``gripper_opening_m`` and what a rollout feeds :func:`pose6daug.core.state.robot_state`."""
    robot = env.robots[0]
    joint_pos = np.asarray(env.sim.data.qpos[robot._ref_joint_pos_indexes], np.float64)
    # the gap between the finger pads in metres, for any robosuite gripper (not a difference of joint values)
    return joint_pos, pad_gap(env)


def observed_state(env) -> np.ndarray:
    """``observation.state`` of the env now, built as the datasets build it from the recorded columns."""
    return robot_state(*robot_joints(env), env.T_world_eef())


def frame_row(env, t: int, phase: str, action: np.ndarray, state: np.ndarray) -> dict:
    """One row of ``trajectory.parquet``: the state before the frame's action, and the action."""
    joint_pos, gripper_opening_m = robot_joints(env)
    return {
        "frame": t,
        "time_s": t / env.control_freq,
        "phase": phase,
        "action": np.asarray(action, np.float64),
        "joint_pos": joint_pos,
        "T_world_eef": env.T_world_eef(),
        "gripper_opening_m": gripper_opening_m,
        "gripper_closed": bool(action[-1] > 0),
        "T_world_obj": env.T_world_obj(),
        "sim_state": np.asarray(state, np.float64),
    }


class CommandNoise:
    """Temporally correlated noise on the expert's position command (an Ornstein-Uhlenbeck process in OSC_POSE
    units, stationary standard deviation ``std``, correlation time about ``1 / theta`` steps), as DART (Laskey et al.,
    CoRL 2017) injects it while recording: the executed commands drift, and the expert's own commands, computed
    closed loop from where the robot really is, show how to come back.  The noise is capped at ``ratio`` times the
    command's size (none once the expert holds still), so the path is perturbed but every step still heads for the
    waypoint and the waypoints (grasp, release: millimetre tolerances) are reached.  ``std`` 0 adds nothing."""

    def __init__(self, std: float, seed: int, theta: float = 0.2, ratio: float = 0.5):
        self.std, self.theta, self.ratio = float(std), theta, ratio
        self.rng = np.random.default_rng(np.random.SeedSequence([seed, 23]))
        self.n = np.zeros(3)

    def __call__(self, action: np.ndarray) -> np.ndarray:
        if self.std <= 0:
            return action
        th = self.theta
        self.n = (1 - th) * self.n + self.std * np.sqrt(2 * th - th * th) * self.rng.standard_normal(3)
        out = np.array(action, np.float64)
        cap = self.ratio * float(np.linalg.norm(out[:3]))
        size = float(np.linalg.norm(self.n))
        out[:3] = np.clip(out[:3] + self.n * min(1.0, cap / max(size, 1e-12)), -1, 1)
        return out


def simulate(
    env, expert, horizon: int, settle_steps: int = 5, noise: CommandNoise | None = None
) -> tuple[pd.DataFrame, bool]:
    """Run the expert from the current reset; one row per frame (state before the frame's action).  With
    ``noise``, the executed command (``action``) is the expert's plus the noise, and ``expert_action`` is the
    expert's own."""
    rows = []
    for t in range(horizon):
        if expert.done and settle_steps <= 0:
            break
        if expert.done:
            settle_steps -= 1
        state = env.sim.get_state().flatten()
        command = expert.act(env)
        action = noise(command) if noise is not None and not expert.done else command
        row = frame_row(env, t, expert.phase, action, state)
        if noise is not None:
            row["expert_action"] = np.asarray(command, np.float64)
        rows.append(row)
        env.step(action)
    jit.mark_jit_warm()  # the controllers' jitted functions have run: renderers may be made now
    return pd.DataFrame(rows), env.is_success()


def render_states(
    env,
    states: np.ndarray,
    cameras: dict[str, str],
    width: int,
    height: int,
    shadows: bool = True,
    reflections: bool = False,
    labels: np.ndarray | None = None,
):
    """Render every camera at every recorded simulator state: frames and (K, T_cam_world) per camera (``labels``:
    each geom's segmentation label, :class:`~pose6daug.sim.render.MultiCameraRenderer`)."""

    model, data = env.sim.model._model, env.sim.data._data
    buf = {c: ([], [], []) for c in cameras}
    T_cam_world = {c: [] for c in cameras}
    with MultiCameraRenderer(model, cameras, width, height, shadows, reflections, labels) as r:
        K = r.intrinsics()
        for s in states:
            env.sim.set_state_from_flattened(s)
            env.sim.forward()
            out = r.render(data)
            ext = r.extrinsics(data)
            for c in cameras:
                for lst, arr in zip(buf[c], out[c], strict=False):
                    lst.append(arr)
                T_cam_world[c].append(ext[c])
    frames = {c: CameraFrames(*(np.stack(lst) for lst in buf[c])) for c in cameras}
    return frames, K, {c: np.stack(v) for c, v in T_cam_world.items()}
