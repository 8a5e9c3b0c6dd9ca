"""LeRobot datasets (rules ``dataset_part`` and ``dataset``): each source episode encoded once, datasets assembled.

Written with lerobot's own API, LeRobot v3.0 format, loadable offline with ``LeRobotDataset(repo_id, root=...)``
and trainable with ``lerobot-train``.  Features (keys from :mod:`pose6daug.core.state`):
``observation.images.{left,right,wrist}`` (video), ``observation.state`` (the arm's 7 joint positions, the gripper
opening and the end-effector pose), ``action`` (the end-effector pose each step commands, and the gripper: 10-D),
``env_action`` (the env's own 7-D OSC_POSE action, as recorded), and the task string.

Two steps, so that an episode is encoded (SVT-AV1, the cost here) once, not once per dataset that lists it:

* ``part``: one LeRobot dataset per part of a dataset source (``original``: the source episodes; ``pose6daug``,
  ``mimicgen``, ``edit2d``: a method's episodes for the swap targets; ``hard_<method>``: its episodes for the
  failure-driven pairs; ``dataset_parts.per_job`` episodes a part), written with ``LeRobotDataset.create`` /
  ``add_frame`` / ``save_episode`` / ``finalize``.  Only valid episodes go in (rejected swaps and failed
  MimicGen-style attempts are left out); its ``sources.json`` lists every episode considered, with the reason for
  those left out.  A part with no valid episode holds only
  ``sources.json``.  A few episodes a part, not one: every job pays about 5 s of imports (torch, lerobot), as
  much as encoding one episode of the default run.
* ``assemble``: a named dataset (config section ``datasets``) from its sources' parts, in order, with
  ``lerobot.datasets.aggregate.aggregate_datasets``: data and metadata re-indexed, the encoded video streams copied
  (remuxed), never re-encoded.  Its ``sources.json`` lists every episode of every part, in order, with the dataset
  episode index it became or the reason it was left out; its ``meta/calibration*`` and ``meta/modality.json``
  carry each camera's calibration and GR00T's key map (:mod:`pose6daug.learn.export`).

    python -m pose6daug.learn.dataset part --source hard_pose6daug --out results/dataset_parts/hard_pose6daug/0 \\
        --entries results/augmented/ep000/jar_3/0 results/augmented/ep002/can_1/0 ...
    python -m pose6daug.learn.dataset assemble --name swap --repo-id pose6daug/swap --out results/datasets/swap \\
        --parts results/dataset_parts/original/0 results/dataset_parts/original/1 results/dataset_parts/hard_pose6daug/0
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

import numpy as np

from pose6daug.core import cli
from pose6daug.core.contract import load_episode
from pose6daug.core.io_utils import atomic, read_job, read_json, write_json
from pose6daug.core.methods import DATASET_SOURCES, ORIGINAL, source_method
from pose6daug.core.state import (
    ACTION,
    ACTION_NAMES,
    ENV_ACTION,
    ENV_ACTION_NAMES,
    OBS_STATE,
    STATE_NAMES,
    TASK_KEY,
    absolute_action,
    image_key,
    robot_state,
)
from pose6daug.learn.export import write_exports

log = logging.getLogger("pose6daug.learn.dataset")

PART_REPO_ID = "pose6daug/part"


def features(cameras: list[str], height: int, width: int) -> dict:
    f = {
        image_key(c): {
            "dtype": "video",
            "shape": (height, width, 3),
            "names": ["height", "width", "channels"],
        }
        for c in cameras
    }
    f[OBS_STATE] = {"dtype": "float32", "shape": (len(STATE_NAMES),), "names": STATE_NAMES}
    f[ACTION] = {"dtype": "float32", "shape": (len(ACTION_NAMES),), "names": ACTION_NAMES}
    f[ENV_ACTION] = {"dtype": "float32", "shape": (len(ENV_ACTION_NAMES),), "names": ENV_ACTION_NAMES}
    return f


def episode_state(ep) -> np.ndarray:
    """``observation.state`` per frame from the recorded joint positions, gripper opening and end-effector pose,
    ``(T, 17) float32``."""
    return robot_state(
        ep.vectors("joint_pos"), ep.trajectory["gripper_opening_m"].to_numpy(), ep.matrices("T_world_eef")
    )


def episode_actions(ep) -> tuple[np.ndarray, np.ndarray]:
    """Per frame ``action`` (the commanded end-effector pose, ``(T, 10)``) and ``env_action`` (the env's OSC_POSE
    action, ``(T, 7)``), float32: of the expert's own command (``expert_action``) where the episode was recorded
    with command noise (``scene.expert_noise``), else of the recorded action."""
    column = "expert_action" if "expert_action" in ep.trajectory.columns else "action"
    env_action = ep.vectors(column)
    return absolute_action(env_action, ep.matrices("T_world_eef")), env_action.astype(np.float32)


def validity(folder: Path) -> tuple[bool, str]:
    """Whether an episode folder is usable for training, and why not: the method's verdict in its ``job.json``
    (the swap's checks, a MimicGen-style attempt's success); a source episode has none and is usable."""
    rec = read_job(folder)
    if rec is None or rec["valid"]:
        return True, ""
    return False, f"{rec['method']} marked it invalid: {'; '.join(rec['reasons'])}"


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


def _new_dataset_dir(out_dir) -> Path:
    """``out_dir``, which must not exist yet (a dataset is never overwritten in place)."""
    out_dir = Path(out_dir)
    if out_dir.exists():
        raise FileExistsError(f"{out_dir}: already exists; remove it to rebuild the dataset")
    return out_dir


def _sources(name: str, repo_id: str, records: list[dict], cpu_seconds: float) -> dict:
    return {
        "name": name,
        "repo_id": repo_id,
        "episodes": records,
        "n_episodes": sum(r["included"] for r in records),
        "n_frames": int(sum(r.get("frames", 0) for r in records if r["included"])),
        "cpu_seconds": cpu_seconds,
    }


def build_dataset(
    episodes: list[str], repo_id: str, out_dir, name: str, method_of: dict | None = None, allow_empty: bool = False
) -> dict:
    """Encode the valid ``episodes`` into one LeRobot dataset at ``out_dir`` (atomically); returns its
    ``sources.json``.  With ``allow_empty`` (a part), no valid episode writes ``sources.json`` alone."""
    out_dir = _new_dataset_dir(out_dir)
    t0 = time.process_time()
    records, ds, shape = [], None, None
    with atomic(out_dir) as tmp:  # lerobot creates the dataset folder itself
        for folder in map(Path, episodes):
            ok, why = validity(folder)
            rec = {"folder": str(folder), "method": (method_of or {}).get(str(folder), "original")}
            if not ok:
                records.append({**rec, "included": False, "reason": why})
                continue
            ep = load_episode(folder)
            H, W = ep.meta["image_size"]
            if ds is None:
                from lerobot.datasets.lerobot_dataset import LeRobotDataset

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
            state, (action, env_action) = episode_state(ep), episode_actions(ep)
            for t in range(ep.n_frames):
                frame = {image_key(c): ep.frames[c].rgb[t] for c in ep.cameras}
                frame[OBS_STATE] = state[t]
                frame[ACTION] = action[t]
                frame[ENV_ACTION] = env_action[t]
                frame[TASK_KEY] = ep.meta["task"]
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
        if ds is None and not allow_empty:
            raise ValueError(f"dataset {name!r}: none of the {len(episodes)} episodes is valid: {records}")
        tmp.mkdir(exist_ok=True)
        if ds is not None:
            ds.finalize()
            check_video_spans(tmp, out_dir)
        sources = _sources(name, repo_id, records, time.process_time() - t0)
        write_json(tmp / "sources.json", sources)
    return sources


def build_part(source: str, entries: list[str], out_dir) -> dict:
    """One part: the LeRobot dataset of one dataset source's entries (episode folders, or batch manifests standing
    for the folders they list), encoded once for every dataset that lists the source."""
    method, _ = source_method(source)
    folders, method_of = expand_manifests(
        list(entries), dict.fromkeys(entries, method.name if method else ORIGINAL)
    )
    return build_dataset(folders, PART_REPO_ID, out_dir, source, method_of, allow_empty=True)


def assemble_dataset(parts: list[str], repo_id: str, out_dir, name: str) -> dict:
    """The named dataset of ``parts`` (in order), written atomically with lerobot's ``aggregate_datasets``: the
    parts' encoded video streams are copied (remuxed), never re-encoded; returns its ``sources.json``."""
    from lerobot.datasets.aggregate import aggregate_datasets

    out_dir = _new_dataset_dir(out_dir)
    t0 = time.process_time()
    records, roots, index = [], [], 0
    for part in map(Path, parts):
        src = read_json(part / "sources.json")
        for r in src["episodes"]:
            records.append({**r, "part": str(part)})
            if r["included"]:  # the part's episodes follow the previous parts' in the aggregate
                records[-1]["index"], index = index, index + 1
        if src["n_episodes"]:
            roots.append(part)
    if not roots:
        raise ValueError(f"dataset {name!r}: none of the {len(records)} episodes is valid: {records}")
    with atomic(out_dir) as tmp:  # lerobot creates the dataset folder itself
        aggregate_datasets([PART_REPO_ID] * len(roots), repo_id, roots=roots, aggr_root=tmp)
        check_video_spans(tmp, out_dir)
        included = [(r["index"], r["folder"]) for r in records if r["included"]]
        write_exports(tmp, included, read_json(Path(included[0][1]) / "meta.json")["cameras"])
        sources = _sources(name, repo_id, records, time.process_time() - t0)
        write_json(tmp / "sources.json", sources)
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
    sub = ap.add_subparsers(dest="cmd", required=True)
    part = sub.add_parser("part", help="encode one dataset source's episodes, once for every dataset")
    part.add_argument("--source", required=True, choices=DATASET_SOURCES, help="the dataset source")
    part.add_argument("--out", required=True)
    part.add_argument("--entries", nargs="*", default=[], help="folders or batch manifests, in order ('-': stdin)")
    asm = sub.add_parser("assemble", help="a named dataset from its parts, in order (no re-encoding)")
    asm.add_argument("--name", required=True)
    asm.add_argument("--repo-id", required=True)
    asm.add_argument("--out", required=True)
    asm.add_argument("--parts", nargs="+", required=True)
    args = ap.parse_args(argv)
    if args.cmd == "part":
        entries = sys.stdin.read().split("\n") if args.entries == ["-"] else args.entries
        src = build_part(args.source, [e for e in entries if e], args.out)
    else:
        src = assemble_dataset(args.parts, args.repo_id, args.out, args.name)
    log.info(
        "%s: %d episodes, %d frames (%d left out), %.1f s CPU",
        args.out,
        src["n_episodes"],
        src["n_frames"],
        sum(not r["included"] for r in src["episodes"]),
        src["cpu_seconds"],
    )
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
