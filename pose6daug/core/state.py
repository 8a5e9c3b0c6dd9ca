"""The robot's ``observation.state`` and the dataset's feature keys: one definition for the recorder
(:mod:`pose6daug.sim.episode`), the datasets (:mod:`pose6daug.learn.dataset`) and the rollouts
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

STATE_NAMES = [f"joint_{i}" for i in range(1, 8)] + ["gripper_opening_m"]
ACTION_NAMES = ["dx", "dy", "dz", "droll", "dpitch", "dyaw", "gripper"]  # the env's OSC_POSE action


def image_key(camera: str) -> str:
    """The feature key of one camera's images: ``observation.images.<camera>``."""
    return f"{OBS_IMAGES}.{camera}"


def robot_state(joint_pos, gripper_opening_m) -> np.ndarray:
    """``observation.state``: the arm's 7 joint positions (rad) and the gripper opening (m), ``(..., 8) float32``;
    ``joint_pos (..., 7)``, ``gripper_opening_m (...)`` (one frame or a whole trajectory)."""
    joint_pos = np.asarray(joint_pos, np.float64)
    gripper = np.asarray(gripper_opening_m, np.float64)
    if joint_pos.shape[-1:] != (len(STATE_NAMES) - 1,) or gripper.shape != joint_pos.shape[:-1]:
        raise ValueError(
            f"robot_state: joint_pos must be (..., {len(STATE_NAMES) - 1}) and gripper_opening_m (...); got "
            f"{joint_pos.shape} and {gripper.shape}"
        )
    return np.concatenate([joint_pos, gripper[..., None]], -1).astype(np.float32)
