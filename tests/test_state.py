"""One definition of ``observation.state`` and of the feature keys, used by recording, datasets and rollouts."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

from pose6daug.core import state

PACKAGE = Path(__file__).resolve().parent.parent / "pose6daug"


def _pose(yaw: float, p) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = [[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]]
    T[:3, 3] = p
    return T


def test_robot_state_is_the_joints_the_gripper_opening_then_the_eef_pose_as_float32():
    joints = np.arange(7, dtype=np.float64) / 10
    T = _pose(np.pi / 2, [0.1, 0.2, 0.3])
    s = state.robot_state(joints, 0.04, T)
    assert s.dtype == np.float32 and s.shape == (17,) and len(state.STATE_NAMES) == 17
    np.testing.assert_array_equal(s[:8], np.float32([0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.04]))
    np.testing.assert_allclose(s[8:11], [0.1, 0.2, 0.3], atol=1e-7)
    np.testing.assert_allclose(s[11:], [0, 1, 0, -1, 0, 0], atol=1e-7)  # the first two columns of R
    traj = state.robot_state(np.stack([joints, joints + 1]), np.array([0.01, 0.02]), np.stack([T, T]))
    assert traj.shape == (2, 17) and traj[1, 7] == np.float32(0.02) and traj[1, 0] == np.float32(1.0)
    with pytest.raises(ValueError, match=r"joint_pos must be \(\.\.\., 7\)"):
        state.robot_state(np.zeros(6), 0.0, T)
    with pytest.raises(ValueError, match="gripper_opening_m"):
        state.robot_state(np.zeros((3, 7)), np.zeros(2), np.stack([T] * 3))
    with pytest.raises(ValueError, match="T_world_eef"):
        state.robot_state(joints, 0.0, np.eye(3))


def test_absolute_actions_are_the_commanded_pose_and_convert_back_to_the_env_action():
    """``action`` is where the OSC_POSE step sends the end effector (position + 0.05 m per unit, axis-angle of
    0.5 rad per unit applied in the world frame); converting it back at the same pose gives the env's action."""
    rng = np.random.default_rng(0)
    T = np.stack([_pose(y, p) for y, p in zip(rng.uniform(-3, 3, 5), rng.uniform(-1, 1, (5, 3)), strict=False)])
    env = np.concatenate([rng.uniform(-0.9, 0.9, (5, 6)), np.sign(rng.uniform(-1, 1, (5, 1)))], 1)
    a = state.absolute_action(env, T)
    assert a.shape == (5, 10) and a.dtype == np.float32
    np.testing.assert_allclose(a[:, :3], T[:, :3, 3] + 0.05 * env[:, :3], atol=1e-6)
    np.testing.assert_array_equal(a[:, 9], env[:, 6])
    zero = state.absolute_action(np.array([0, 0, 0, 0, 0, 0.4, 1.0]), T[0])  # a pure yaw of 0.2 rad
    np.testing.assert_allclose(state.from_rot6(zero[3:9]), _pose(0.2, [0, 0, 0])[:3, :3] @ T[0, :3, :3], atol=1e-6)
    for k in range(5):
        np.testing.assert_allclose(state.to_env_action(a[k], T[k]), env[k], atol=1e-5)
    far = state.to_env_action(np.concatenate([T[0, :3, 3] + [1.0, 0, 0], a[0, 3:]]), T[0])
    assert far[0] == 1.0  # clipped to the controller's range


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
