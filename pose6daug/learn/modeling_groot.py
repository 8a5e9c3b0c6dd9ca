"""A small GR00T-style policy (rule ``train``), trainable on CPU.

In the spirit of GR00T N1.5, scaled down: one convolutional image encoder shared by the three views (each view a
grid of tokens, with a learned view embedding), a state encoder (one token), an embodiment/task token, and a
flow-matching action head: a transformer over the noisy action chunk that cross-attends to the observation tokens
and predicts the velocity field; actions are sampled by Euler integration from Gaussian noise.  Trained with
AdamW and a cosine learning-rate decay after a linear warm-up.

This is not GR00T N1.5 (no pretrained vision-language backbone: nothing can be downloaded here); cluster users with
GPUs and weights can train lerobot's ``groot`` policy on the same datasets instead (``policy: lerobot:groot``).

Data are read from a LeRobot v3.0 dataset: the parquet files for state and action, the videos decoded once,
sequentially, with PyAV (lerobot's per-item decoding seeks for every frame: 30x slower here).
"""

from __future__ import annotations

import math
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from numpy.lib.stride_tricks import sliding_window_view
from torch import nn

import pose6daug
from pose6daug.core.settings import PolicyConfig
from pose6daug.core.state import ACTION, OBS_STATE, image_key


# --- data ------------------------------------------------------------------------------------------------------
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
            for r, i in zip(rows, idx):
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


# --- model -----------------------------------------------------------------------------------------------------
def _block(cin, cout, k, s):
    return nn.Sequential(nn.Conv2d(cin, cout, k, s, k // 2), nn.GroupNorm(8, cout), nn.SiLU())


class ImageEncoder(nn.Module):
    """uint8 ``(B, 3, S, S)`` -> tokens ``(B, (S/16)^2, d)``: a patchify stem (4x4 patches, as in ConvNeXt and
    ViTs) then two stride-2 convolutions.  The stem is what makes it cheap on CPU: six times less compute per
    training step than a stride-2 5x5 first layer at 64 pixels (measured here), for the same token grid."""

    def __init__(self, d: int):
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(3, 32, 4, 4), nn.GroupNorm(8, 32), nn.SiLU(), _block(32, 64, 3, 2), _block(64, d, 3, 2)
        )

    def forward(self, x):
        f = self.net(x.float() / 127.5 - 1.0)
        return f.flatten(2).transpose(1, 2)


def timestep_embedding(t: torch.Tensor, dim: int) -> torch.Tensor:
    half = dim // 2
    freqs = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float32) / half)
    args = t[:, None].float() * 1000.0 * freqs[None]
    return torch.cat([torch.cos(args), torch.sin(args)], -1)


class GrootStylePolicy(nn.Module):
    def __init__(self, cfg: PolicyConfig, stats: dict):
        super().__init__()
        self.cfg = cfg
        d = cfg.d_model
        n_tok = (cfg.image_size // 16) ** 2
        self.image_encoder = ImageEncoder(d)
        self.view_embed = nn.Parameter(torch.zeros(len(cfg.cameras), 1, d))
        self.patch_embed = nn.Parameter(torch.randn(1, n_tok, d) * 0.02)
        self.state_encoder = nn.Sequential(nn.Linear(cfg.state_dim, d), nn.SiLU(), nn.Linear(d, d))
        self.task_embed = nn.Embedding(cfg.n_tasks, d)
        self.action_in = nn.Sequential(nn.Linear(cfg.action_dim + d, d), nn.SiLU(), nn.Linear(d, d))
        self.action_pos = nn.Parameter(torch.randn(1, cfg.chunk, d) * 0.02)
        layer = nn.TransformerDecoderLayer(d, cfg.n_heads, 4 * d, dropout=0.0, batch_first=True, norm_first=True)
        self.head = nn.TransformerDecoder(layer, cfg.n_layers)
        self.action_out = nn.Linear(d, cfg.action_dim)
        for k in ("state_mean", "state_std", "action_mean", "action_std"):
            self.register_buffer(k, torch.as_tensor(np.asarray(stats[k], np.float32)))

    def context(self, images, state, task):
        """Observation tokens: image tokens of every view, the state token and the task token."""
        B, V = images.shape[:2]
        tok = self.image_encoder(images.flatten(0, 1)).view(B, V, -1, self.cfg.d_model)
        tok = (tok + self.patch_embed[:, None] + self.view_embed[None]).flatten(1, 2)
        s = self.state_encoder((state - self.state_mean) / self.state_std)[:, None]
        return torch.cat([tok, s, self.task_embed(task)[:, None]], 1)

    def velocity(self, x_t, t, ctx):
        temb = timestep_embedding(t, self.cfg.d_model)[:, None].expand(-1, x_t.shape[1], -1)
        h = self.action_in(torch.cat([x_t, temb], -1)) + self.action_pos
        return self.action_out(self.head(h, ctx))

    def loss(self, images, state, task, actions, pad):
        """Flow matching: ``x_t = (1 - t) noise + t a``, the target velocity ``a - noise``; padded steps masked."""
        a = (actions - self.action_mean) / self.action_std
        noise = torch.randn_like(a)
        t = torch.rand(a.shape[0])
        x_t = (1 - t)[:, None, None] * noise + t[:, None, None] * a
        err = (self.velocity(x_t, t, self.context(images, state, task)) - (a - noise)) ** 2
        keep = (~pad).float()[..., None]
        return (err * keep).sum() / (keep.sum() * a.shape[-1]).clamp(min=1)

    @torch.no_grad()
    def predict(self, images, state, task, generator: torch.Generator | None = None, noise: float = 1.0):
        """An action chunk ``(B, chunk, A)`` in the env's units, by Euler integration of the velocity field from
        Gaussian noise scaled by ``noise`` (0: from the centre of the noise distribution, deterministic)."""
        ctx = self.context(images, state, task)
        x = noise * torch.randn(images.shape[0], self.cfg.chunk, self.cfg.action_dim, generator=generator)
        n = self.cfg.flow_steps
        for k in range(n):
            t = torch.full((x.shape[0],), k / n)
            x = x + self.velocity(x, t, ctx) / n
        return x * self.action_std + self.action_mean


def normalisation_stats(arrays: dict) -> dict:
    s, a = arrays["state"], arrays["action"]
    return {
        "state_mean": s.mean(0).tolist(),
        "state_std": np.maximum(s.std(0), 1e-3).tolist(),
        "action_mean": a.mean(0).tolist(),
        "action_std": np.maximum(a.std(0), 1e-3).tolist(),
    }


# --- training --------------------------------------------------------------------------------------------------
def cosine_schedule(step: int, total: int, warmup: int) -> float:
    if step < warmup:
        return (step + 1) / warmup
    p = (step - warmup) / max(1, total - warmup)
    return 0.5 * (1 + math.cos(math.pi * min(1.0, p)))


def random_shift(images: torch.Tensor, pad: int, rng: np.random.Generator) -> torch.Tensor:
    """Each image shifted by up to ``pad`` pixels (edge-replicate padding, then a random crop), as in DrQ and
    Diffusion Policy: the few-demonstration regime's standard guard against memorising pixel positions.  One
    gather from numpy's window view of the padded batch (a loop of crops costs four times as much, a tenth of a
    training step)."""
    if pad <= 0:
        return images
    shape = images.shape
    x = images.reshape(-1, *shape[-3:]).numpy()
    H, W = shape[-2:]
    dx, dy = rng.integers(0, 2 * pad + 1, (2, x.shape[0]))
    padded = np.pad(x, ((0, 0), (0, 0), (pad, pad), (pad, pad)), mode="edge")
    windows = sliding_window_view(padded, (H, W), axis=(2, 3))  # (K, C, 2 pad + 1, 2 pad + 1, H, W)
    return torch.from_numpy(np.ascontiguousarray(windows[np.arange(x.shape[0]), :, dy, dx])).reshape(shape)


def train(arrays: dict, cfg: PolicyConfig, init: dict | None = None, progress: bool = True):
    """Train (or continue training ``init``, a loaded checkpoint) on ``arrays``; returns the model and losses."""
    from tqdm import tqdm

    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)
    rng = np.random.default_rng(cfg.seed)
    stats = init["stats"] if init else normalisation_stats(arrays)
    model = GrootStylePolicy(cfg, stats)
    if init:
        model.load_state_dict(init["state_dict"])
    chunks, pad = action_chunks(arrays["action"], arrays["episode"], cfg.chunk)
    images = torch.from_numpy(arrays["images"])
    state = torch.from_numpy(arrays["state"])
    task = torch.from_numpy(np.minimum(arrays["task"], cfg.n_tasks - 1).astype(np.int64))
    chunks, pad = torch.from_numpy(chunks), torch.from_numpy(pad)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda s: cosine_schedule(s, cfg.steps, cfg.warmup_steps))
    losses = []
    bar = tqdm(range(cfg.steps), desc="train", disable=not progress, mininterval=5)
    model.train()
    for _ in bar:
        b = torch.from_numpy(rng.integers(0, len(state), cfg.batch_size))
        loss = model.loss(random_shift(images[b], cfg.shift_px, rng), state[b], task[b], chunks[b], pad[b])
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        sched.step()
        losses.append(float(loss.detach()))
        bar.set_postfix(loss=f"{np.mean(losses[-20:]):.4f}", refresh=False)
    model.eval()
    return model, stats, losses


def save_checkpoint(path, model: GrootStylePolicy, stats: dict, losses: list, dataset: dict, extra: dict) -> None:
    torch.save(
        {
            "state_dict": model.state_dict(),
            "config": asdict(model.cfg),
            "stats": stats,
            "losses": losses,
            "dataset": dataset,
            "code_version": pose6daug.__version__,
            **extra,
        },
        path,
    )


def load_checkpoint(path) -> tuple[GrootStylePolicy, dict]:
    """A checkpoint written by :func:`save_checkpoint`, loaded with ``weights_only=True``."""
    path = Path(path)
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: checkpoint not found") from None
    except Exception as e:
        raise ValueError(f"{path}: not a loadable checkpoint ({type(e).__name__}: {e})") from None
    for key in ("state_dict", "config", "stats"):
        if key not in ckpt:
            raise ValueError(f"{path}: missing field {key!r}")
    model = GrootStylePolicy(PolicyConfig.from_dict(ckpt["config"]), ckpt["stats"])
    model.load_state_dict(ckpt["state_dict"])
    model.eval()
    return model, ckpt
