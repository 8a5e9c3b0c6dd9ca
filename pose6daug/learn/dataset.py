"""LeRobot datasets (rule ``dataset``, one per named dataset in config section ``datasets``).

Written with lerobot's own API (``LeRobotDataset.create``, ``add_frame``, ``save_episode``, ``finalize``), LeRobot
v3.0 format, loadable offline with ``LeRobotDataset(repo_id, root=...)`` and trainable with ``lerobot-train``.
Features: ``observation.images.{left,right,wrist}`` (video), ``observation.state`` (the arm's 7 joint positions
and the gripper opening), ``action`` (the env's 7-D OSC_POSE action), and the task string.

A named dataset lists its sources: ``original`` (the source episodes) and the augmented episodes of each method
(``pose6daug``, ``mimicgen``, ``edit2d``).  Only valid episodes go in (rejected swaps and failed MimicGen-style
attempts are left out); ``sources.json`` in the dataset folder lists every episode considered, in order, with the
dataset episode index it became or the reason it was left out.

    python -m pose6daug.learn.dataset --name swap --repo-id pose6daug/swap --out results/datasets/swap \\
        --episodes results/episodes/ep000 results/augmented/ep000/jar_3/0 ...
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from pose6daug.core.contract import load_episode
from pose6daug.core.io_utils import read_json, write_json

log = logging.getLogger("pose6daug.learn.dataset")

STATE_NAMES = [f"joint_{i}" for i in range(1, 8)] + ["gripper_opening_m"]
ACTION_NAMES = ["dx", "dy", "dz", "droll", "dpitch", "dyaw", "gripper"]


def features(cameras: list[str], height: int, width: int) -> dict:
    f = {
        f"observation.images.{c}": {
            "dtype": "video",
            "shape": (height, width, 3),
            "names": ["height", "width", "channels"],
        }
        for c in cameras
    }
    f["observation.state"] = {"dtype": "float32", "shape": (len(STATE_NAMES),), "names": STATE_NAMES}
    f["action"] = {"dtype": "float32", "shape": (len(ACTION_NAMES),), "names": ACTION_NAMES}
    return f


def episode_state(ep) -> np.ndarray:
    """``observation.state`` per frame: joint positions and gripper opening, ``(T, 8) float32``."""
    return np.concatenate(
        [ep.vectors("joint_pos"), ep.trajectory["gripper_opening_m"].to_numpy()[:, None]], 1
    ).astype(np.float32)


def validity(folder: Path) -> tuple[bool, str]:
    """Whether an episode folder is usable for training, and why not."""

    if (folder / "attempt.json").exists():
        rec = read_json(folder / "attempt.json")
        if not rec.get("valid"):
            return False, "MimicGen-style attempt failed (task not completed)"
    if (folder / "qc.json").exists():
        qc = read_json(folder / "qc.json")
        if not qc.get("pass"):
            return False, "rejected by the swap's checks: " + "; ".join(qc.get("reasons", []))
    return True, ""


def check_video_spans(root: Path, shown: Path) -> None:
    """Every episode's stretch of every video lasts exactly its frame count (a dropped frame shortens it)."""
    import pandas as pd

    info = read_json(root / "meta" / "info.json")
    fps = info["fps"]
    keys = [k for k, f in info["features"].items() if f["dtype"] == "video"]
    eps = pd.concat([pd.read_parquet(p) for p in sorted((root / "meta" / "episodes").rglob("*.parquet"))])
    for _, ep in eps.iterrows():
        for k in keys:
            frames = (ep[f"videos/{k}/to_timestamp"] - ep[f"videos/{k}/from_timestamp"]) * fps
            if abs(frames - ep["length"]) > 0.5:
                raise RuntimeError(
                    f"{shown}/videos/{k}: episode {ep['episode_index']} has {frames:.0f} video frames for "
                    f"{ep['length']} dataset frames (the encoder lost frames); nothing was written"
                )


def build_dataset(episodes: list[str], repo_id: str, out_dir, name: str, method_of: dict | None = None) -> dict:
    """Write the LeRobot dataset of the valid ``episodes`` to ``out_dir`` (atomically); returns ``sources.json``."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    out_dir = Path(out_dir)
    if out_dir.exists():
        raise FileExistsError(f"{out_dir}: already exists; remove it to rebuild the dataset")
    t0 = time.process_time()
    tmp = out_dir.parent / f".{out_dir.name}.tmp-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    records, ds, shape = [], None, None
    try:
        for folder in map(Path, episodes):
            ok, why = validity(folder)
            rec = {"folder": str(folder), "method": (method_of or {}).get(str(folder), "original")}
            if not ok:
                records.append({**rec, "included": False, "reason": why})
                continue
            ep = load_episode(folder)
            H, W = ep.meta["image_size"]
            if ds is None:
                shape = (ep.cameras, H, W, ep.meta["fps"])
                ds = LeRobotDataset.create(
                    repo_id=repo_id,
                    fps=ep.meta["fps"],
                    features=features(ep.cameras, H, W),
                    root=tmp,
                    robot_type="panda",
                    use_videos=True,
                    # Frames go to the encoder as they come (no PNG round trip).  lerobot's streaming encoder is
                    # made for live recording: with a bounded queue it drops frames when the encoder falls behind
                    # (a busy node); offline every frame must be kept, so the queue is unbounded.
                    streaming_encoding=True,
                    encoder_queue_maxsize=0,
                )
            elif (ep.cameras, H, W, ep.meta["fps"]) != shape:
                raise ValueError(
                    f"{folder}/meta.json: cameras, image size and fps {(ep.cameras, H, W, ep.meta['fps'])} differ "
                    f"from the dataset's first episode {shape}"
                )
            state, action = episode_state(ep), ep.vectors("action").astype(np.float32)
            for t in range(ep.n_frames):
                frame = {f"observation.images.{c}": ep.frames[c].rgb[t] for c in ep.cameras}
                frame["observation.state"] = state[t]
                frame["action"] = action[t]
                frame["task"] = ep.meta["task"]
                ds.add_frame(frame)
            ds.save_episode(parallel_encoding=False)
            records.append(
                {
                    **rec,
                    "included": True,
                    "index": ds.meta.total_episodes - 1,
                    "frames": ep.n_frames,
                    "object_id": ep.meta["object_id"],
                }
            )
        if ds is None:
            raise ValueError(f"dataset {name!r}: none of the {len(episodes)} episodes is valid: {records}")
        ds.finalize()
        check_video_spans(tmp, out_dir)
        sources = {
            "name": name,
            "repo_id": repo_id,
            "episodes": records,
            "n_episodes": sum(r["included"] for r in records),
            "n_frames": int(sum(r.get("frames", 0) for r in records)),
            "cpu_seconds": time.process_time() - t0,
        }
        write_json(tmp / "sources.json", sources)
        os.replace(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return sources


def expand_manifests(entries: list[str], methods: dict) -> tuple[list[str], dict]:
    """Episode folders in order: a batch manifest (``results/augmented/{ep}/batch_{k}.json``) stands for the folders
    it lists, which inherit its method."""

    folders, out = [], dict(methods)
    for e in entries:
        if not e.endswith(".json"):
            folders.append(e)
            continue
        rows = read_json(e).get("episodes")
        if not isinstance(rows, list) or not all(isinstance(r, dict) and "folder" in r for r in rows):
            raise ValueError(f"{e}: not a batch manifest (no 'episodes' list of folders)")
        for r in rows:
            folders.append(r["folder"])
            out[r["folder"]] = methods.get(e, "original")
    return folders, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--name", required=True)
    ap.add_argument("--repo-id", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--episodes", nargs="+", required=True, help="episode folders or batch manifests, in order")
    ap.add_argument("--methods", default="{}", help="JSON: folder or manifest -> method (others are 'original')")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    folders, methods = expand_manifests(args.episodes, json.loads(args.methods))
    src = build_dataset(folders, args.repo_id, args.out, args.name, methods)
    log.info(
        "%s: %d episodes, %d frames (%d left out)",
        args.out,
        src["n_episodes"],
        src["n_frames"],
        sum(not r["included"] for r in src["episodes"]),
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
