"""The robot's ``observation.state`` and the dataset's feature keys: one definition for the recorder
(:mod:`pose6daug.sources.expert`, through :mod:`pose6daug.sim.episode`), the datasets (:mod:`pose6daug.learn.dataset`) and the rollouts
(:mod:`pose6daug.learn.rollout`), so what a policy is trained on and what it sees in the loop cannot drift apart.

The keys are lerobot's (``lerobot.utils.constants``: ``OBS_STATE``, ``ACTION``, ``OBS_IMAGES``); they are spelled
out here so that the low layers need not import lerobot.
"""

from __future__ import annotations

import numpy as np

OBS_STATE = "observation.state"
ACTION = "action"
OBS_IMAGES = "observation.images"
TASK_KEY = "task"

JOINT_NAMES = [f"joint_{i}" for i in range(1, 8)]
ROT6_NAMES = ["r11", "r21", "r31", "r12", "r22", "r32"]  # the first two columns of a rotation matrix
STATE_NAMES = JOINT_NAMES + ["gripper_opening_m", "eef_x", "eef_y", "eef_z"] + [f"eef_{n}" for n in ROT6_NAMES]
# ``action``: the end-effector pose the step commands (world frame: position, then the 6D rotation of Zhou et al.,
# CVPR 2019) and the gripper command (-1 open, +1 closed).  Absolute targets do not accumulate drift over a chunk,
# which is why chunked policies learn them far more easily than deltas.
ACTION_NAMES = ["x", "y", "z"] + ROT6_NAMES + ["gripper"]
# ``env_action``: the env's own OSC_POSE action (position and axis-angle deltas in [-1, 1], then the gripper), what
# the episode recorded and what the env executes; kept in the dataset beside ``action``.
ENV_ACTION = "env_action"
ENV_ACTION_NAMES = ["dx", "dy", "dz", "droll", "dpitch", "dyaw", "gripper"]
OSC_POS_SCALE_M = 0.05  # robosuite's OSC_POSE maps [-1, 1] to +-0.05 m ...
OSC_ROT_SCALE_RAD = 0.5  # ... and to +-0.5 rad (axis-angle, applied in the world frame: R_goal = R_delta @ R)


def image_key(camera: str) -> str:
    """The feature key of one camera's images: ``observation.images.<camera>``."""
    return f"{OBS_IMAGES}.{camera}"


def rot6(R: np.ndarray) -> np.ndarray:
    """The 6D rotation of ``R (..., 3, 3)``: its first two columns, ``(..., 6)``."""
    return np.concatenate([R[..., :, 0], R[..., :, 1]], -1)


def from_rot6(v: np.ndarray) -> np.ndarray:
    """The rotation matrix ``(3, 3)`` nearest a 6D rotation ``(6,)`` (Gram-Schmidt on its two columns)."""
    a, b = np.asarray(v[:3], np.float64), np.asarray(v[3:6], np.float64)
    a = a / max(np.linalg.norm(a), 1e-9)
    b = b - a * (a @ b)
    b = b / max(np.linalg.norm(b), 1e-9)
    return np.stack([a, b, np.cross(a, b)], 1)


def robot_state(joint_pos, gripper_opening_m, T_world_eef) -> np.ndarray:
    """``observation.state``: the arm's 7 joint positions (rad), the gripper opening (m) and the end-effector pose
    (world position, 6D rotation), ``(..., 17) float32``; ``joint_pos (..., 7)``, ``gripper_opening_m (...)``,
    ``T_world_eef (..., 4, 4)`` (one frame or a whole trajectory)."""
    joint_pos = np.asarray(joint_pos, np.float64)
    gripper = np.asarray(gripper_opening_m, np.float64)
    T = np.asarray(T_world_eef, np.float64)
    if (
        joint_pos.shape[-1:] != (len(JOINT_NAMES),)
        or gripper.shape != joint_pos.shape[:-1]
        or T.shape != joint_pos.shape[:-1] + (4, 4)
    ):
        raise ValueError(
            f"robot_state: joint_pos must be (..., {len(JOINT_NAMES)}), gripper_opening_m (...) and T_world_eef "
            f"(..., 4, 4); got {joint_pos.shape}, {gripper.shape} and {T.shape}"
        )
    parts = [joint_pos, gripper[..., None], T[..., :3, 3], rot6(T[..., :3, :3])]
    return np.concatenate(parts, -1).astype(np.float32)


def absolute_action(env_action, T_world_eef) -> np.ndarray:
    """``action`` from the env's OSC_POSE action and the end-effector pose it was given at: the pose the step
    commands, ``(..., 10) float32`` (``env_action (..., 7)``, ``T_world_eef (..., 4, 4)``)."""
    from scipy.spatial.transform import Rotation

    a, T = np.asarray(env_action, np.float64), np.asarray(T_world_eef, np.float64)
    lead = a.shape[:-1]
    a2, T2 = a.reshape(-1, 7), T.reshape(-1, 4, 4)
    p = T2[:, :3, 3] + a2[:, :3] * OSC_POS_SCALE_M
    R = Rotation.from_rotvec(a2[:, 3:6] * OSC_ROT_SCALE_RAD).as_matrix() @ T2[:, :3, :3]
    out = np.concatenate([p, rot6(R), a2[:, 6:7]], 1)
    return out.reshape(*lead, len(ACTION_NAMES)).astype(np.float32)


def to_env_action(action, T_world_eef) -> np.ndarray:
    """The env's OSC_POSE action ``(7,)`` that commands the pose ``action (10,)`` from the end-effector pose
    ``T_world_eef (4, 4)`` now, clipped to the controller's [-1, 1]: the inverse of :func:`absolute_action`.  The
    gripper command is binarised (closed where it is positive), as the demonstrations' is: a predicted 0.3 would
    close the fingers only part way, and a bottle slips out of a half-closed grasp."""
    from scipy.spatial.transform import Rotation

    a, T = np.asarray(action, np.float64), np.asarray(T_world_eef, np.float64)
    dp = (a[:3] - T[:3, 3]) / OSC_POS_SCALE_M
    dr = Rotation.from_matrix(from_rot6(a[3:9]) @ T[:3, :3].T).as_rotvec() / OSC_ROT_SCALE_RAD
    grip = 1.0 if a[9] > 0 else -1.0
    return np.concatenate([np.clip(np.concatenate([dp, dr]), -1.0, 1.0), [grip]])
