"""One definition of ``observation.state`` and of the feature keys, used by recording, datasets and rollouts."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from pose6daug.core import state

PACKAGE = Path(__file__).resolve().parent.parent / "pose6daug"


def test_robot_state_is_the_joints_then_the_gripper_opening_as_float32():
    joints = np.arange(7, dtype=np.float64) / 10
    s = state.robot_state(joints, 0.04)
    assert s.dtype == np.float32 and s.shape == (8,) and len(state.STATE_NAMES) == 8
    np.testing.assert_array_equal(s, np.float32([0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.04]))
    traj = state.robot_state(np.stack([joints, joints + 1]), np.array([0.01, 0.02]))  # a whole trajectory
    assert traj.shape == (2, 8) and traj[1, 7] == np.float32(0.02) and traj[1, 0] == np.float32(1.0)
    with pytest.raises(ValueError, match=r"joint_pos must be \(\.\.\., 7\)"):
        state.robot_state(np.zeros(6), 0.0)
    with pytest.raises(ValueError, match="gripper_opening_m"):
        state.robot_state(np.zeros((3, 7)), np.zeros(2))


def test_the_keys_are_lerobots():
    from lerobot.utils import constants

    ours = (state.OBS_STATE, state.ACTION, state.OBS_IMAGES)
    assert ours == (constants.OBS_STATE, constants.ACTION, constants.OBS_IMAGES)
    assert state.image_key("left") == "observation.images.left"


def _strings(path: Path) -> set[str]:
    nodes = ast.walk(ast.parse(path.read_text()))
    return {n.value for n in nodes if isinstance(n, ast.Constant) and isinstance(n.value, str)}


def _names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    return {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} | {
        n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)
    }


def test_the_state_and_the_keys_are_defined_once():
    """No module spells a feature key or builds the state vector but pose6daug.core.state; the recorder, the
    datasets and the rollouts all go through it (so training and rollouts cannot diverge)."""
    for path in sorted(PACKAGE.rglob("*.py")):
        found = [s for s in _strings(path) if s.startswith(("observation.state", "observation.images"))]
        if path != PACKAGE / "core" / "state.py":
            assert not found, f"{path.relative_to(PACKAGE)} spells {found}: use pose6daug.core.state's constants"
    uses = {m: _names(PACKAGE / m) for m in ("sim/episode.py", "learn/dataset.py", "learn/rollout.py")}
    assert "robot_state" in uses["sim/episode.py"] and "robot_joints" in uses["sim/episode.py"]
    assert "robot_state" in uses["learn/dataset.py"]  # episode_state: from the recorded columns
    assert "observed_state" in uses["learn/rollout.py"]  # sim.episode.observed_state = robot_state(*robot_joints)
    # the recorder's columns are the ones the rollout reads: both from robot_joints
    readers = [p for p in PACKAGE.rglob("*.py") if "_ref_joint_pos_indexes]" in p.read_text()]
    assert [p.relative_to(PACKAGE).as_posix() for p in readers] == ["sim/episode.py"]
