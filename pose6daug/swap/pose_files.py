"""The files of the poses stage (:data:`pose6daug.plan.paths.POSES`): ``poses.npz`` and ``poses.json``, written
and read here and nowhere else, without a simulator (the swap and the baselines read them)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pose6daug.core.geometry import check_rigid
from pose6daug.core.io_utils import atomic, load_npz, read_json, write_json

ARRAYS, SUMMARY = "poses.npz", "poses.json"


def load_gripper(poses_dir, n_frames: int) -> tuple[np.ndarray, np.ndarray]:
    """``(pads_world (T, P, 3), closing_axis_eef (3,))`` written by the poses stage."""
    path = Path(poses_dir) / ARRAYS
    with np.load(path) as z:
        for key in ("pads_world", "closing_axis_eef"):
            if key not in z:
                raise ValueError(f"{path}: missing array {key!r} (written by the poses rule; re-run it)")
        pads, axis = z["pads_world"].astype(np.float64), z["closing_axis_eef"]
    if pads.shape[0] != n_frames or not np.all(np.isfinite(pads)):
        raise ValueError(f"{path}: 'pads_world' must hold finite points for {n_frames} frames, got {pads.shape}")
    return pads, axis


def load_hand(poses_dir) -> np.ndarray | None:
    """``hand_eef (M, 3)``, the gripper's hand in the eef frame, written by the poses stage; None when the
    episode's gripper record has none."""
    with np.load(Path(poses_dir) / ARRAYS) as z:
        return z["hand_eef"].astype(np.float64) if "hand_eef" in z else None


def write_poses(out_dir, poses: dict, episode: str, cpu_seconds: float | None = None, gripper: str = "") -> dict:
    onset, release = (int(v) for v in poses["grasp"])
    grasped = slice(onset, release)
    summary = {
        "episode": episode,
        "grasp_onset": onset,
        "release": release,
        "n_frames": len(poses["error_mm"]),
        "error_mm": {
            "mean": float(poses["error_mm"].mean()),
            "max": float(poses["error_mm"].max()),
            "grasped_max": float(poses["error_mm"][grasped].max()),
        },
        "error_deg": {
            "mean": float(poses["error_deg"].mean()),
            "max": float(poses["error_deg"].max()),
            "grasped_max": float(poses["error_deg"][grasped].max()),
        },
        "gripper": gripper,
        "supports": poses.get("supports") or [],
        "cpu_seconds": cpu_seconds,
    }
    with atomic(out_dir, folder=True) as tmp:
        np.savez(tmp / ARRAYS, **{k: v for k, v in poses.items() if k != "supports"})
        write_json(tmp / SUMMARY, summary)
    return summary


def load_poses(poses_dir, source: str = "kinematic") -> tuple[np.ndarray, tuple[int, int]]:
    """``T_world_obj (T, 4, 4)`` of the chosen source (``kinematic`` or ``sim``) and the grasp interval."""
    path = Path(poses_dir) / ARRAYS
    key = {"kinematic": "T_world_obj_kinematic", "sim": "T_world_obj_sim"}.get(source)
    if key is None:
        raise ValueError(f"pose source must be 'kinematic' or 'sim'. Got {source!r}")
    z = load_npz(path, [key, "grasp"])
    T = z[key]
    check_rigid(T, f"{path}: array {key!r}")
    onset, release = (int(v) for v in z["grasp"])
    if not 0 <= onset <= release <= len(T):
        raise ValueError(f"{path}: grasp interval {onset}-{release} outside the {len(T)} frames")
    return T, (onset, release)


def load_optional(poses_dir, key: str) -> np.ndarray | None:
    """An array the poses stage writes where it can (``T_obj_canon``: the source's canonical frame at rest;
    ``error_mm``: the kinematic pose's error per frame), or None."""
    with np.load(Path(poses_dir) / ARRAYS) as z:
        return z[key] if key in z else None


def load_summary(poses_dir) -> dict:
    """``poses.json``: the grasp interval, the pose errors, the gripper, the supports found, the CPU time."""
    return read_json(Path(poses_dir) / SUMMARY)
