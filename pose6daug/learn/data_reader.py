"""Reading a LeRobot v3.0 dataset for training: state, action, episode and task columns from its parquet files, and
every camera's frames as the policy sees them (:func:`policy_view`, the one path for training and rollouts).

The videos are decoded once each, sequentially, with PyAV (lerobot's per-item decoding seeks for every frame: 30x
slower here); the frames are matched to the dataset's timestamps.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pose6daug.core.state import ACTION, OBS_STATE, image_key


def decode_video(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """All frames of a video, in order: ``(timestamps_s (N,), rgb (N, H, W, 3) uint8)``."""
    import av

    with av.open(str(path)) as c:
        s = c.streams.video[0]
        s.thread_type = "AUTO"
        ts, frames = [], []
        for f in c.decode(s):
            ts.append(float(f.pts * s.time_base))
            frames.append(f.to_ndarray(format="rgb24"))
    return np.asarray(ts), np.stack(frames)


def policy_view(frame: np.ndarray, image_size: int, box: list[float] | None = None) -> np.ndarray:
    """One view as the policy sees it, ``(3, S, S) uint8``: the frame ``(H, W, 3)`` cropped to ``box`` (``[x0, y0,
    x1, y1]``, fractions of its width and height; None: the whole frame), then resized (area interpolation).  The
    one path for training (decoded video frames) and rollouts (rendered frames)."""
    import cv2

    if box is not None:
        H, W = frame.shape[:2]
        frame = frame[round(box[1] * H) : round(box[3] * H), round(box[0] * W) : round(box[2] * W)]
    return cv2.resize(frame, (image_size, image_size), interpolation=cv2.INTER_AREA).transpose(2, 0, 1)


def load_arrays(
    root, repo_id: str, cameras: list[str], image_size: int, action_key: str = ACTION, crop: dict | None = None
) -> dict:
    """State, action (the dataset's ``action_key`` column), episode/frame indices and the images of a whole
    LeRobot dataset, each view through :func:`policy_view` (``crop``: camera -> box)."""
    import pandas as pd
    from lerobot.datasets.dataset_metadata import LeRobotDatasetMetadata

    root = Path(root)
    meta = LeRobotDatasetMetadata(repo_id, root=root)
    data = pd.concat([pd.read_parquet(p) for p in sorted((root / "data").rglob("*.parquet"))], ignore_index=True)
    data = data.sort_values("index").reset_index(drop=True)
    n = len(data)
    images = np.empty((n, len(cameras), 3, image_size, image_size), np.uint8)
    cache: dict[Path, tuple[np.ndarray, np.ndarray]] = {}
    for e in range(meta.total_episodes):
        ep = meta.episodes[e]
        rows = np.arange(ep["dataset_from_index"], ep["dataset_to_index"])
        for v, cam in enumerate(cameras):
            key = image_key(cam)
            path = root / meta.get_video_file_path(e, key)
            if path not in cache:
                cache[path] = decode_video(path)
            ts, frames = cache[path]
            want = ep[f"videos/{key}/from_timestamp"] + data["frame_index"].to_numpy()[rows] / meta.fps
            idx = np.clip(np.searchsorted(ts, want - 0.5 / meta.fps), 0, len(ts) - 1)
            if np.abs(ts[idx] - want).max() > 0.5 / meta.fps:
                raise ValueError(f"{path}: frames for episode {e} not found at the dataset's timestamps")
            box = (crop or {}).get(cam)
            for r, i in zip(rows, idx, strict=True):
                images[r, v] = policy_view(frames[i], image_size, box)
    tasks = pd.read_parquet(root / "meta" / "tasks.parquet")
    return {
        "images": images,
        "state": np.stack(data[OBS_STATE].to_numpy()).astype(np.float32),
        "action": np.stack(data[action_key].to_numpy()).astype(np.float32),
        "episode": data["episode_index"].to_numpy(),
        "task": data["task_index"].to_numpy(),
        "task_names": list(tasks.index) if "task" not in tasks.columns else list(tasks["task"]),
        "fps": meta.fps,
        "n_episodes": meta.total_episodes,
    }


def action_chunks(action: np.ndarray, episode: np.ndarray, chunk: int) -> tuple[np.ndarray, np.ndarray]:
    """For every frame, the next ``chunk`` actions of its episode ``(N, chunk, A)``, padded with the last action,
    and the padding mask ``(N, chunk)`` (True = padded)."""
    n = len(action)
    idx = np.arange(n)[:, None] + np.arange(chunk)[None]
    last = np.empty(n, int)
    for e in np.unique(episode):
        rows = np.flatnonzero(episode == e)
        last[rows] = rows[-1]
    pad = idx > last[:, None]
    idx = np.minimum(idx, last[:, None])
    return action[idx], pad
