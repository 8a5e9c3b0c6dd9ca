"""``load_episode`` validates every field of ``meta.json`` that a stage reads and every trajectory column, and names
the file, the field and what it must be; a stage's command line fails with that message, not a KeyError."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pose6daug.core.contract import CameraFrames, Episode, load_episode, write_episode
from tests.conftest import REPO

T, H, W = 4, 16, 16


def _meta_fields_read() -> tuple[set[str], set[str]]:
    """Keys the stages read from an episode's meta: ``meta["k"]`` / ``x.meta["k"]`` (required) and
    ``x.meta.get("k")`` (optional), found in the source of every module but the validator's."""
    required, optional = set(), set()
    for path in (REPO / "pose6daug").rglob("*.py"):
        if path == REPO / "pose6daug" / "core" / "contract.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if (
                isinstance(node, ast.Subscript)
                and isinstance(node.ctx, ast.Load)
                and isinstance(node.slice, ast.Constant)
                and isinstance(node.slice.value, str)
                and (
                    (isinstance(node.value, ast.Attribute) and node.value.attr == "meta")
                    or (isinstance(node.value, ast.Name) and node.value.id == "meta")
                )
            ):
                required.add(node.slice.value)
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == "get"
                and isinstance(node.func.value, ast.Attribute)
                and node.func.value.attr == "meta"
                and node.args
                and isinstance(node.args[0], ast.Constant)
            ):
                optional.add(node.args[0].value)
    return required, optional


REQUIRED = ["episode", "task", "object_id", "fps", "cameras", "image_size", "success"]
# A wrong value for each field, and the message expected.
BAD_VALUES = [
    ("episode", "", r"field 'episode' must be a non-empty string"),
    ("task", 3, r"field 'task' must be a non-empty string"),
    ("object_id", None, r"field 'object_id' must be a non-empty string"),
    ("fps", "20", r"field 'fps' must be a positive number"),
    ("fps", 0, r"field 'fps' must be a positive number"),
    ("cameras", "left", r"field 'cameras' must be a non-empty list of distinct camera names"),
    ("cameras", [], r"field 'cameras' must be a non-empty list"),
    ("image_size", [H], r"field 'image_size' must be \[height, width\], two positive integers"),
    ("image_size", [H, 16.5], r"field 'image_size' must be \[height, width\]"),
    ("success", "yes", r"field 'success' must be true or false"),
    ("scene", [], r"field 'scene' must be a mapping of scene\.geometry settings"),
    ("scene", {"counter_hieght": 0.8}, r"field 'scene': scene\.geometry: unknown keys \['counter_hieght'\]"),
    ("supports", [{"x": [0, 1], "y": [0, 1]}], r"field 'supports' must be a list of support rectangles"),
    ("mujoco_cameras", {"right": "right"}, r"field 'mujoco_cameras' must be a mapping from each of the episode's"),
    ("software", "1.0", r"field 'software' must be a mapping"),
    ("lighting", {"ambient": 0.5}, r"field 'lighting' must be \{'direction_world'"),
    ("object_body", "", r"field 'object_body' must be a non-empty string"),
    ("source", "robosuite", r"field 'source' must be a mapping"),
]


@pytest.fixture(scope="module")
def episode_dir(tmp_path_factory) -> Path:
    """A small valid episode folder (one camera, a few frames), written by the contract's writer."""
    import trimesh

    tmp = tmp_path_factory.mktemp("loader")
    trimesh.creation.box((0.05, 0.05, 0.1)).export(tmp / "mesh.glb")
    rng = np.random.default_rng(0)
    meta = {
        "episode": "e0",
        "task": "pick",
        "object_id": "box_0",
        "fps": 20,
        "cameras": ["left"],
        "mujoco_cameras": {"left": "left"},
        "image_size": [H, W],
        "success": True,
        "scene": {},
        "supports": [{"name": "counter", "x": [-0.4, 0.4], "y": [-0.6, 0.6], "z": 0.8}],
        "software": {"pose6daug": "0.1.0"},
    }
    frames = {
        "left": CameraFrames(
            rng.integers(0, 255, (T, H, W, 3), dtype=np.uint8),
            np.ones((T, H, W), np.float32),
            np.zeros((T, H, W), np.uint8),
        )
    }
    K = {"left": np.array([[20.0, 0, 8], [0, 20, 8], [0, 0, 1]])}
    traj = pd.DataFrame(
        {
            "action": [np.zeros(7) for _ in range(T)],
            "joint_pos": [np.zeros(7) for _ in range(T)],
            "sim_state": [np.zeros(10) for _ in range(T)],
            "T_world_eef": [np.eye(4) for _ in range(T)],
            "T_world_obj": [np.eye(4) for _ in range(T)],
            "gripper_opening_m": np.linspace(0.08, 0.05, T),
            "gripper_closed": [False, True, True, False],
        }
    )
    write_episode(
        tmp / "ep",
        Episode(None, meta, K, {"left": np.repeat(np.eye(4)[None], T, 0)}, frames, traj),
        tmp / "mesh.glb",
    )
    return tmp / "ep"


def _copy_with_meta(src: Path, dst: Path, change) -> Path:
    import shutil

    shutil.copytree(src, dst)
    meta = json.loads((dst / "meta.json").read_text())
    (dst / "meta.json").write_text(json.dumps(change(meta)))
    return dst


def _raised_by_load_episode(excinfo) -> bool:
    return any(
        entry.name == "load_episode" and Path(entry.path).name == "contract.py" for entry in excinfo.traceback
    )


def test_the_valid_episode_loads(episode_dir):
    ep = load_episode(episode_dir)
    assert ep.n_frames == T and ep.cameras == ["left"]


def test_every_field_a_stage_reads_is_validated():
    required, optional = _meta_fields_read()
    assert required <= set(REQUIRED), (
        f"fields read with meta[...] that this test does not remove: {required - set(REQUIRED)}"
    )
    bad = {key for key, _, _ in BAD_VALUES}
    assert optional | required <= bad, (
        f"fields read without a wrong-value case here: {(optional | required) - bad}"
    )


@pytest.mark.parametrize("key", REQUIRED)
def test_a_missing_field_is_named(episode_dir, tmp_path, key):
    d = _copy_with_meta(episode_dir, tmp_path / "ep", lambda m: {k: v for k, v in m.items() if k != key})
    with pytest.raises(ValueError, match=rf"meta\.json: missing field '{key}' \(") as excinfo:
        load_episode(d, frames=False)
    assert str(d / "meta.json") in str(excinfo.value) and _raised_by_load_episode(excinfo)


@pytest.mark.parametrize("key,value,message", BAD_VALUES, ids=[f"{k}={v!r}" for k, v, _ in BAD_VALUES])
def test_a_field_of_the_wrong_type_is_named(episode_dir, tmp_path, key, value, message):
    d = _copy_with_meta(episode_dir, tmp_path / "ep", lambda m: {**m, key: value})
    with pytest.raises(ValueError, match=r"meta\.json: " + message) as excinfo:
        load_episode(d, frames=False)
    assert _raised_by_load_episode(excinfo)


def test_meta_that_is_not_an_object_is_named(episode_dir, tmp_path):
    d = _copy_with_meta(episode_dir, tmp_path / "ep", lambda m: [m])
    with pytest.raises(ValueError, match=r"meta\.json: must hold a JSON object, got list"):
        load_episode(d, frames=False)


def _ragged(df):
    return df.assign(sim_state=[np.zeros(10)] * (T - 1) + [np.zeros(9)])


TRAJECTORY_CASES = [
    ("ragged vectors", _ragged, r"column 'sim_state' must hold a list of finite floats per row, of one length"),
    ("NaN in a vector", lambda df: df.assign(action=[np.full(7, np.nan)] * T), r"column 'action' must hold"),
    ("opening as text", lambda df: df.assign(gripper_opening_m=["wide"] * T), r"column 'gripper_opening_m' must"),
    ("NaN opening", lambda df: df.assign(gripper_opening_m=np.nan), r"column 'gripper_opening_m' must hold finite"),
    ("closed as text", lambda df: df.assign(gripper_closed=["no"] * T), r"column 'gripper_closed' must hold booleans"),
    ("no rows", lambda df: df.iloc[:0], r"trajectory\.parquet: no rows"),
]  # fmt: skip


@pytest.mark.parametrize("case,change,message", TRAJECTORY_CASES, ids=[c[0] for c in TRAJECTORY_CASES])
def test_a_bad_trajectory_column_is_named(episode_dir, tmp_path, case, change, message):
    import shutil

    d = tmp_path / "ep"
    shutil.copytree(episode_dir, d)
    change(pd.read_parquet(d / "trajectory.parquet")).to_parquet(d / "trajectory.parquet")
    with pytest.raises(
        ValueError, match=r"trajectory\.parquet: " + message.removeprefix(r"trajectory\.parquet: ")
    ):
        load_episode(d, frames=False)


def test_the_poses_command_names_the_missing_field(episode_dir, object_dir, tmp_path):
    """Without the check the stage replays the episode and then stops on ``KeyError: 'episode'``."""
    from pose6daug.sim.scene import make_env

    env = make_env(object_dir, seed=0)
    env.reset()
    state = env.sim.get_state().flatten()  # a state the poses stage can replay with this object
    env.close()
    d = _copy_with_meta(episode_dir, tmp_path / "ep", lambda m: {k: v for k, v in m.items() if k != "episode"})
    traj = pd.read_parquet(d / "trajectory.parquet")
    traj.assign(sim_state=[state] * T).to_parquet(d / "trajectory.parquet")
    out = tmp_path / "poses"
    proc = subprocess.run(
        [sys.executable, "-m", "pose6daug.swap.poses", "--episode", str(d), "--out", str(out)],
        capture_output=True, text=True, cwd=REPO,
    )  # fmt: skip
    assert proc.returncode != 0
    assert f"{d / 'meta.json'}: missing field 'episode'" in proc.stderr, proc.stderr[-2000:]
    assert "KeyError" not in proc.stderr and not out.exists()
