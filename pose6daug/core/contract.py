"""Read and write episode folders (DESIGN.md section 3): the contract every later stage reads.

``write_episode`` writes the whole folder atomically; ``load_episode`` validates what it reads and names the file and
field when something is wrong.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from pose6daug.core.geometry import check_rigid
from pose6daug.core.io_utils import atomic, load_npz, read_json, save_npz, write_json
from pose6daug.core.settings import SceneParams
from pose6daug.core.video import write_preview

# Labels of ``frames/<cam>.npz: seg`` (DESIGN.md section 3), plus LABEL_MARKER: a visual-only marker, rendered but
# not physical (robosuite's Visual* objects, e.g. the goal markers of PickPlace), which hides nothing it stands in
# front of: the plates erase it where it covers the object.
LABEL_BACKGROUND, LABEL_ROBOT, LABEL_OBJECT, LABEL_FIXTURE, LABEL_MARKER = 0, 1, 2, 3, 4
# what an episode's meta.json records as ``segmentation_labels`` (the only place the names are spelled)
SEGMENTATION_LABELS = {"background": LABEL_BACKGROUND, "robot": LABEL_ROBOT, "object": LABEL_OBJECT,
                       "fixture": LABEL_FIXTURE, "marker": LABEL_MARKER}  # fmt: skip

MATRIX_COLUMNS = ("T_world_eef", "T_world_obj")
VECTOR_COLUMNS = ("action", "joint_pos")
# ``sim_state``: the simulator state for exact replay, where a simulator made the episode (a real rig has none)
OPTIONAL_VECTOR_COLUMNS = ("sim_state",)
REQUIRED_COLUMNS = MATRIX_COLUMNS + VECTOR_COLUMNS + ("gripper_opening_m", "gripper_closed")
# The gripper's geometry, recorded with the episode where it is known (pose6daug.sim.gripper)
GRIPPER_FILE = "gripper.npz"


@dataclass
class CameraFrames:
    rgb: np.ndarray  # (T, H, W, 3) uint8
    depth_m: np.ndarray  # (T, H, W) float32
    seg: np.ndarray  # (T, H, W) uint8 labels


@dataclass
class Episode:
    dir: Path | None
    meta: dict
    K: dict[str, np.ndarray]  # camera -> (3, 3)
    T_cam_world: dict[str, np.ndarray]  # camera -> (T, 4, 4)
    frames: dict[str, CameraFrames]
    trajectory: pd.DataFrame
    # ``pads_world (T, P, 3)``: points on the finger pads, left pad first; ``closing_axis_eef (3,)``; optionally
    # ``hand_eef (M, 3)``: the hand's surface points in the eef frame; None when the episode records no gripper
    # geometry (the swap then takes the Panda default, pose6daug.sim.gripper)
    gripper: dict | None = None

    @property
    def cameras(self) -> list[str]:
        return list(self.meta["cameras"])

    @property
    def n_frames(self) -> int:
        return len(self.trajectory)

    def matrices(self, column: str) -> np.ndarray:
        """A matrix column as (T, 4, 4)."""
        return np.stack(self.trajectory[column].to_numpy()).reshape(-1, 4, 4)

    def vectors(self, column: str) -> np.ndarray:
        return np.stack(self.trajectory[column].to_numpy())


def write_episode_files(
    folder: Path,
    ep: Episode,
    object_mesh: str | os.PathLike,
    preview_views: list[np.ndarray] | None = None,
    preview: bool = True,
) -> None:
    """Write the files of an episode into an existing (temporary) folder; ``object_mesh`` is copied in as
    ``object_mesh.glb``; the preview shows ``preview_views`` (default: the episode's views; none if ``preview`` is
    false).  Frames go through ``save_npz`` (lossless; what ``load_episode`` reads back is bit-identical)."""

    folder = Path(folder)
    write_json(folder / "meta.json", ep.meta)
    cams = {}
    for c in ep.cameras:
        cams[f"K_{c}"] = ep.K[c]
        cams[f"T_cam_world_{c}"] = ep.T_cam_world[c]
    np.savez(folder / "cameras.npz", **cams)
    (folder / "frames").mkdir()
    for c in ep.cameras:
        f = ep.frames[c]
        save_npz(folder / "frames" / f"{c}.npz", rgb=f.rgb, depth=f.depth_m, seg=f.seg)
    table = ep.trajectory.copy()
    for col in MATRIX_COLUMNS:
        table[col] = [np.asarray(m, np.float64).reshape(16).tolist() for m in table[col]]
    table.to_parquet(folder / "trajectory.parquet", index=False)
    if ep.gripper is not None:
        np.savez(
            folder / GRIPPER_FILE,
            pads_world=np.asarray(ep.gripper["pads_world"], np.float32),
            closing_axis_eef=np.asarray(ep.gripper["closing_axis_eef"], np.float64),
            **({"hand_eef": np.asarray(ep.gripper["hand_eef"], np.float32)} if "hand_eef" in ep.gripper else {}),
        )
    shutil.copyfile(object_mesh, folder / "object_mesh.glb")
    if preview:
        views = preview_views if preview_views is not None else [ep.frames[c].rgb for c in ep.cameras]
        write_preview(folder / "preview.mp4", views, ep.meta["fps"])


def write_episode(out_dir: str | os.PathLike, ep: Episode, object_mesh: str | os.PathLike) -> None:
    """Write an episode folder atomically."""
    with atomic(out_dir, folder=True) as tmp:
        write_episode_files(tmp, ep, object_mesh)


def _fail(path: Path, msg: str):
    raise ValueError(f"{path}: {msg}")


def _is_name(v) -> bool:
    return isinstance(v, str) and v != ""


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and bool(np.isfinite(v))


def _is_interval(v) -> bool:
    return isinstance(v, list) and len(v) == 2 and all(map(_is_number, v)) and v[0] <= v[1]


def _is_support(s) -> bool:
    return isinstance(s, dict) and _is_interval(s.get("x")) and _is_interval(s.get("y")) and _is_number(s.get("z"))


# The fields of meta.json that some stage reads: what each must be and a check of (value, meta).
META_FIELDS = {
    "episode": ("a non-empty string", lambda v, m: _is_name(v)),
    "task": ("a non-empty string", lambda v, m: _is_name(v)),
    "object_id": ("a non-empty string", lambda v, m: _is_name(v)),
    "fps": ("a positive number", lambda v, m: _is_number(v) and v > 0),
    "cameras": (
        "a non-empty list of distinct camera names",
        lambda v, m: isinstance(v, list) and len(v) > 0 and all(map(_is_name, v)) and len(set(v)) == len(v),
    ),
    "image_size": (
        "[height, width], two positive integers",
        lambda v, m: isinstance(v, list) and len(v) == 2 and all(type(x) is int and x > 0 for x in v),
    ),
    "success": ("true or false", lambda v, m: isinstance(v, bool)),
}
# Fields read where present (a default otherwise).
OPTIONAL_META_FIELDS = {
    "scene": ("a mapping of scene.geometry settings", lambda v, m: isinstance(v, dict)),
    "supports": (
        "a list of support rectangles {'x': [lo, hi], 'y': [lo, hi], 'z': height} in metres",
        lambda v, m: isinstance(v, list) and all(map(_is_support, v)),
    ),
    "mujoco_cameras": (
        "a mapping from each of the episode's cameras to a MuJoCo camera name",
        lambda v, m: isinstance(v, dict) and all(_is_name(v.get(c)) for c in m["cameras"]),
    ),
    "software": ("a mapping", lambda v, m: isinstance(v, dict)),
    "object_body": (
        "a non-empty string (the object's body in an imported episode's model)",
        lambda v, m: _is_name(v),
    ),
    "source": ("a mapping (where an imported episode came from)", lambda v, m: isinstance(v, dict)),
    "lighting": (
        "{'direction_world': [x, y, z], 'ambient': number, 'diffuse': number} (the ray caster's lighting)",
        lambda v, m: (
            isinstance(v, dict)
            and set(v) == {"direction_world", "ambient", "diffuse"}
            and isinstance(v["direction_world"], list)
            and len(v["direction_world"]) == 3
            and all(map(_is_number, v["direction_world"] + [v["ambient"], v["diffuse"]]))
        ),
    ),
}


def _check_meta(path: Path, meta) -> None:
    """Every field of ``meta.json`` that a stage reads is there (or optional) and of the right type."""
    if not isinstance(meta, dict):
        _fail(path, f"must hold a JSON object, got {type(meta).__name__}")
    for key, (what, _) in META_FIELDS.items():
        if key not in meta:
            _fail(path, f"missing field {key!r} ({what})")
    for key, (what, ok) in (META_FIELDS | OPTIONAL_META_FIELDS).items():
        if key in meta and not ok(meta[key], meta):
            _fail(path, f"field {key!r} must be {what}, got {meta[key]!r:.100}")
    if "scene" in meta:
        try:
            SceneParams.from_dict(meta["scene"])
        except ValueError as e:
            _fail(path, f"field 'scene': {e}")


def _check_columns(path: Path, traj: pd.DataFrame) -> None:
    """The trajectory's vector and scalar columns: finite numbers, one vector length per column."""
    for col in VECTOR_COLUMNS + tuple(c for c in OPTIONAL_VECTOR_COLUMNS if c in traj.columns):
        try:
            v = np.stack(traj[col].to_numpy()).astype(np.float64)
        except (ValueError, TypeError):
            v = None
        if v is None or v.ndim != 2 or not np.all(np.isfinite(v)):
            _fail(path, f"column {col!r} must hold a list of finite floats per row, of one length")
    opening = traj["gripper_opening_m"]
    numeric = pd.api.types.is_numeric_dtype(opening) and not pd.api.types.is_bool_dtype(opening)
    if not numeric or not np.all(np.isfinite(opening.to_numpy(np.float64))):
        _fail(path, f"column 'gripper_opening_m' must hold finite floats (metres), got {opening.dtype}")
    closed = traj["gripper_closed"]
    if not (pd.api.types.is_numeric_dtype(closed) and closed.isin([0, 1]).all()):
        _fail(path, f"column 'gripper_closed' must hold booleans (or 0/1), got {closed.dtype}")


def load_episode(ep_dir: str | os.PathLike, frames: bool = True, meta: dict | None = None) -> Episode:
    """Load and validate an episode folder; ``frames=False`` skips the (large) image arrays; ``meta``: the folder's
    ``meta.json`` as an import completes it (its id, its source), instead of the file."""
    ep_dir = Path(ep_dir)
    if not ep_dir.is_dir():
        raise FileNotFoundError(f"{ep_dir}: episode folder not found")
    meta = read_json(ep_dir / "meta.json") if meta is None else meta
    _check_meta(ep_dir / "meta.json", meta)
    traj_path = ep_dir / "trajectory.parquet"
    try:
        traj = pd.read_parquet(traj_path)
    except FileNotFoundError:
        _fail(traj_path, "file not found")
    except Exception as e:  # pyarrow raises several kinds on corrupt files
        _fail(traj_path, f"cannot be read as parquet ({e})")
    missing = [c for c in REQUIRED_COLUMNS if c not in traj.columns]
    if missing:
        _fail(traj_path, f"missing columns {missing}")
    T = len(traj)
    if T == 0:
        _fail(traj_path, "no rows")
    _check_columns(traj_path, traj)
    for col in MATRIX_COLUMNS:
        try:
            m = np.stack(traj[col].to_numpy()).astype(np.float64)
        except (ValueError, TypeError):
            _fail(traj_path, f"column {col!r} must hold 16 finite floats per row")
        if m.shape != (T, 16) or not np.all(np.isfinite(m)):
            _fail(traj_path, f"column {col!r} must hold 16 finite floats per row, got shape {m.shape}")
        check_rigid(m.reshape(T, 4, 4), f"{traj_path}: column {col!r}")
    cams_path = ep_dir / "cameras.npz"
    z = load_npz(cams_path)
    listed = {f"{kind}_{c}" for c in meta["cameras"] for kind in ("K", "T_cam_world")}
    extra = sorted(set(z) - listed)
    if extra:
        _fail(cams_path, f"arrays {extra} for cameras that meta.json does not list ({meta['cameras']})")
    K, T_cam_world = {}, {}
    for c in meta["cameras"]:
        for key in (f"K_{c}", f"T_cam_world_{c}"):
            if key not in z:
                _fail(cams_path, f"missing array {key!r} for camera {c!r} (has {sorted(z)})")
        K[c], T_cam_world[c] = z[f"K_{c}"], z[f"T_cam_world_{c}"]
        if K[c].shape != (3, 3) or not np.all(np.isfinite(K[c])) or K[c][0, 0] <= 0 or K[c][1, 1] <= 0:
            _fail(cams_path, f"K_{c} must be a finite (3, 3) intrinsic matrix with positive focal lengths")
        if T_cam_world[c].shape != (T, 4, 4):
            _fail(cams_path, f"T_cam_world_{c} must be ({T}, 4, 4) for {T} frames, got {T_cam_world[c].shape}")
        check_rigid(T_cam_world[c], f"{cams_path}: T_cam_world_{c}")
    gripper = _load_gripper(ep_dir / GRIPPER_FILE, T) if (ep_dir / GRIPPER_FILE).exists() else None
    out = load_frames(ep_dir, meta, T) if frames else {}
    return Episode(ep_dir, meta, K, T_cam_world, out, traj, gripper)


def load_frames(ep_dir: str | os.PathLike, meta: dict, T: int) -> dict[str, CameraFrames]:
    """The frames of every camera of an episode folder (``meta``: its ``meta.json``; ``T``: its frame count),
    validated: what :func:`load_episode` adds to an episode loaded with ``frames=False``."""
    ep_dir = Path(ep_dir)
    H, W = meta["image_size"]
    out = {}
    for c in meta["cameras"]:
        p = ep_dir / "frames" / f"{c}.npz"
        if not p.exists():
            _fail(p, f"frames of camera {c!r} not found")
        z = load_npz(p, ("rgb", "depth", "seg"))
        f = CameraFrames(z["rgb"], z["depth"], z["seg"])
        for name, arr, shape, dtype in (
            ("rgb", f.rgb, (T, H, W, 3), np.uint8),
            ("depth", f.depth_m, (T, H, W), np.float32),
            ("seg", f.seg, (T, H, W), np.uint8),
        ):
            if arr.shape != shape:
                _fail(p, f"array {name!r} must have shape {shape} ({T} frames of {H}x{W}), got {arr.shape}")
            if arr.dtype != dtype:
                _fail(p, f"array {name!r} must be {np.dtype(dtype).name}, got {arr.dtype}")
        out[c] = f
    return out


def _load_gripper(path: Path, T: int) -> dict:
    """``gripper.npz``: ``pads_world (T, P, 3)`` finite points (P even: the left pad's, then the right one's),
    ``closing_axis_eef (3,)`` a unit vector and, optionally, ``hand_eef (M, 3)`` finite points."""
    z = load_npz(path)
    for key in ("pads_world", "closing_axis_eef"):
        if key not in z:
            _fail(path, f"missing array {key!r} (has {sorted(z)})")
    pads, axis = z["pads_world"].astype(np.float64), z["closing_axis_eef"].astype(np.float64)
    if pads.ndim != 3 or pads.shape[0] != T or pads.shape[2] != 3 or pads.shape[1] % 2 or not pads.shape[1]:
        _fail(path, f"array 'pads_world' must be ({T}, P, 3) with P even (left pad, then right), got {pads.shape}")
    if not np.all(np.isfinite(pads)):
        _fail(path, "array 'pads_world' holds non-finite values")
    if axis.shape != (3,) or not np.all(np.isfinite(axis)) or abs(np.linalg.norm(axis) - 1) > 1e-3:
        _fail(path, f"array 'closing_axis_eef' must be a unit 3-vector, got {axis.tolist()}")
    out = {"pads_world": pads, "closing_axis_eef": axis}
    if "hand_eef" in z:
        hand = z["hand_eef"].astype(np.float64)
        if hand.ndim != 2 or hand.shape[1] != 3 or not len(hand) or not np.all(np.isfinite(hand)):
            _fail(
                path,
                f"array 'hand_eef' must be (M, 3) finite points (the hand in the eef frame), got {hand.shape}",
            )
        out["hand_eef"] = hand
    return out
