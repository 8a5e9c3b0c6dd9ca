"""What a dataset carries for the tools users train with, beside lerobot's own files.

* **Camera calibration** (LeRobot v3 has no place for it yet: lerobot issue 4417).  ``meta/calibration.json``
  describes it: the convention (OpenCV: x right, y down, z forward; ``T_cam_world`` maps world points into the
  camera), each camera's image size and whether it moves; ``meta/calibration/episode_{index:06d}.npz`` holds, per
  dataset episode, ``K_<cam> (3, 3)`` and ``T_cam_world_<cam> (T, 4, 4)`` (one matrix per frame; a fixed camera
  repeats one), exactly the source episode's ``cameras.npz``.  :func:`load_calibration` reads it back.
* **GR00T's** ``meta/modality.json``: where in ``observation.state`` and ``action`` each part lies
  (``{start, end}``), and the video keys (``original_key``), so that GR00T's LeRobot loaders find them.  The 6D
  rotations stack the matrix's first two columns (``pose6daug.core.state``), not GR00T's rows, so no
  ``rotation_type`` is declared for them.
* **robomimic HDF5** (:func:`export_robomimic`, rule ``export_robomimic``): ``data/demo_<i>`` with
  ``obs/<cam>_image`` (T, H, W, 3) uint8, ``obs/robot0_eef_pos``, ``obs/robot0_eef_quat`` (xyzw),
  ``obs/robot0_joint_pos``, ``obs/robot0_gripper_qpos``, ``actions`` (the env's own action), ``states`` (where
  the episode has simulator states), attribute ``num_samples`` (and ``model_file`` for imported episodes); ``data``
  attributes ``total`` and ``env_args`` (robomimic's JSON: ``env_name``, ``type`` 1 for robosuite,
  ``env_kwargs``); ``mask/train``: every demo.  robomimic's and MimicGen's users train on it with their own tools.
"""

from __future__ import annotations

import json
import logging
import sys
from pathlib import Path

import numpy as np

from pose6daug.core import cli
from pose6daug.core.contract import load_episode
from pose6daug.core.io_utils import atomic, load_npz, write_json
from pose6daug.core.state import ACTION_NAMES, JOINT_NAMES, OBS_STATE, STATE_NAMES, image_key

log = logging.getLogger("pose6daug.learn.export")

CALIBRATION = "meta/calibration.json"
CALIBRATION_DIR = "meta/calibration"


def write_calibration(root, episodes: list[tuple[int, str]]) -> None:
    """``meta/calibration.json`` and one ``.npz`` per dataset episode (``episodes``: (dataset index, episode folder)
    pairs), from each episode's ``cameras.npz``."""
    root = Path(root)
    (root / CALIBRATION_DIR).mkdir(parents=True, exist_ok=True)
    cameras = {}
    for index, folder in episodes:
        z = load_npz(Path(folder) / "cameras.npz")
        np.savez(root / CALIBRATION_DIR / f"episode_{index:06d}.npz", **z)
        meta = json.loads((Path(folder) / "meta.json").read_text())
        for c in meta["cameras"]:
            T = z[f"T_cam_world_{c}"]
            moves = bool(np.abs(T - T[0]).max() > 1e-9)
            prev = cameras.setdefault(c, {"image_size": meta["image_size"], "moves": moves})
            prev["moves"] = prev["moves"] or moves
    write_json(
        root / CALIBRATION,
        {
            "convention": "OpenCV camera frame (x right, y down, z forward); K (3, 3) pixel intrinsics; T_cam_world "
            "(T, 4, 4) maps world points (metres) into the camera frame, one matrix per frame",
            "files": f"{CALIBRATION_DIR}/episode_{{episode_index:06d}}.npz",
            "arrays": "K_<camera> (3, 3), T_cam_world_<camera> (T, 4, 4) float64",
            "cameras": {c: {"video_key": image_key(c), **v} for c, v in cameras.items()},
        },
    )


def load_calibration(root, episode_index: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{camera: (K (3, 3), T_cam_world (T, 4, 4))}`` of one dataset episode, as :func:`write_calibration` wrote
    them."""
    root = Path(root)
    info = json.loads((root / CALIBRATION).read_text())
    z = load_npz(root / CALIBRATION_DIR / f"episode_{episode_index:06d}.npz")
    return {c: (z[f"K_{c}"], z[f"T_cam_world_{c}"]) for c in info["cameras"]}


def modality(cameras: list[str]) -> dict:
    """GR00T's ``meta/modality.json`` for this project's features."""

    def spans(groups):
        out, k = {}, 0
        for name, n in groups:
            out[name] = {"start": k, "end": k + n}
            k += n
        return out

    state = spans([("joint_pos", len(JOINT_NAMES)), ("gripper_opening", 1), ("eef_pos", 3), ("eef_rot6d", 6)])
    assert max(v["end"] for v in state.values()) == len(STATE_NAMES)
    action = spans([("eef_pos", 3), ("eef_rot6d", 6), ("gripper", 1)])
    assert max(v["end"] for v in action.values()) == len(ACTION_NAMES)
    return {
        "state": {k: dict(v, original_key=OBS_STATE) for k, v in state.items()},
        "action": action,
        "video": {c: {"original_key": image_key(c)} for c in cameras},
        "annotation": {"human.task_description": {"original_key": "task_index"}},
    }


def write_exports(root, episodes: list[tuple[int, str]], cameras: list[str]) -> None:
    """The calibration and ``meta/modality.json`` of a dataset (written into its folder ``root``)."""
    write_calibration(root, episodes)
    write_json(Path(root) / "meta" / "modality.json", modality(cameras))


def env_args_of(ep) -> dict:
    """robomimic's ``env_args`` for an episode: an imported one's own; else the project's scene (not a robosuite
    registered environment: robomimic can train on the file but not roll out in it)."""
    src = ep.meta.get("source") or {}
    if src.get("env_name"):
        return {"env_name": src["env_name"], "type": 1, "env_kwargs": src.get("env_kwargs") or {}}
    return {
        "env_name": "Pose6DAugCounterToCabinet",
        "type": 1,
        "env_kwargs": {"scene": ep.meta.get("scene") or {}},
    }


def export_robomimic(folders: list[str], out_path) -> dict:
    """One robomimic HDF5 file of the episode folders, in order (written to a temporary file, then renamed)."""
    import h5py
    from scipy.spatial.transform import Rotation

    env_args, total = None, 0
    with atomic(out_path) as tmp:
        with h5py.File(tmp, "w") as f:
            data = f.create_group("data")
            for i, folder in enumerate(folders, start=1):
                ep = load_episode(folder)
                g = data.create_group(f"demo_{i}")
                T = ep.matrices("T_world_eef")
                obs = g.create_group("obs")
                for c in ep.cameras:
                    obs.create_dataset(f"{c}_image", data=ep.frames[c].rgb, compression="gzip", compression_opts=1)
                obs["robot0_eef_pos"] = T[:, :3, 3]
                obs["robot0_eef_quat"] = Rotation.from_matrix(T[:, :3, :3]).as_quat()  # xyzw, robosuite's
                obs["robot0_joint_pos"] = ep.vectors("joint_pos")
                opening = ep.trajectory["gripper_opening_m"].to_numpy(np.float64)
                obs["robot0_gripper_qpos"] = np.stack([opening / 2, -opening / 2], 1)
                g["actions"] = ep.vectors("action")  # the env's own action, as recorded
                if "sim_state" in ep.trajectory:
                    g["states"] = ep.vectors("sim_state")
                if (Path(folder) / "source_model.xml").exists():
                    g.attrs["model_file"] = (Path(folder) / "source_model.xml").read_text()
                g.attrs["num_samples"] = ep.n_frames
                g.attrs["source_folder"] = str(folder)
                total += ep.n_frames
                args = env_args_of(ep)
                if env_args is not None and args["env_name"] != env_args["env_name"]:
                    raise ValueError(
                        f"{folder}: environment {args['env_name']!r}, but the file's first demo is of "
                        f"{env_args['env_name']!r}; a robomimic HDF5 file holds one environment (export a dataset "
                        "of one task)"
                    )
                env_args = env_args or args
            data.attrs["total"] = total
            data.attrs["env_args"] = json.dumps(env_args or {})
            f.create_dataset("mask/train", data=np.array([f"demo_{i}" for i in range(1, len(folders) + 1)], "S"))
    return {"demos": len(folders), "frames": total, "env_args": env_args}


def main(argv=None) -> int:
    import argparse

    from pose6daug.core.io_utils import read_json

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", required=True, help="a dataset folder (its sources.json lists the episodes)")
    ap.add_argument("--out", required=True, help="the robomimic HDF5 file to write")
    args = ap.parse_args(argv)
    rows = sorted((r for r in read_json(Path(args.dataset) / "sources.json")["episodes"] if r["included"]),
                  key=lambda r: r["index"])  # fmt: skip
    res = export_robomimic([r["folder"] for r in rows], args.out)
    log.info("%s: %d demos, %d frames", args.out, res["demos"], res["frames"])
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
