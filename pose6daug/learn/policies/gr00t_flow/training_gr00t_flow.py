"""Training the gr00t_flow policy (rule ``train``): from scratch on a dataset, or continuing from a base checkpoint
on another (the paper's fine-tuning regime).  AdamW with a linear warm-up then a cosine learning-rate decay,
random-shift image augmentation, gradients clipped to norm 1; the same configuration and seed give the same
weights and losses."""

from __future__ import annotations

import logging
import math
import time
from dataclasses import replace

import numpy as np
import torch
from numpy.lib.stride_tricks import sliding_window_view

from pose6daug.core.io_utils import atomic, write_json
from pose6daug.core.state import ACTION, ENV_ACTION, OBS_IMAGES, OBS_STATE
from pose6daug.learn.checkpoint import save_checkpoint
from pose6daug.learn.data_reader import action_chunks, load_arrays
from pose6daug.learn.policies.base import TrainJob
from pose6daug.learn.policies.gr00t_flow.configuration_gr00t_flow import Gr00tFlowConfig
from pose6daug.learn.policies.gr00t_flow.modeling_gr00t_flow import (
    ACTION_IS_PAD,
    POLICY_TYPE,
    TASK_INDEX,
    Gr00tFlowPolicy,
    normalisation_stats,
)

log = logging.getLogger("pose6daug.learn.train")

# The keys a fine-tuning job must share with its base checkpoint: they shape the weights or what they mean.
ARCHITECTURE = ("cameras", "image_size", "crop", "d_model", "n_heads", "n_layers", "chunk", "action_space",
                "state_dim", "action_dim")  # fmt: skip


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


def train(arrays: dict, cfg: Gr00tFlowConfig, init: dict | None = None, progress: bool = True):
    """Train (or continue training ``init``, a loaded checkpoint) on ``arrays``
    (:func:`pose6daug.learn.data_reader.load_arrays`); returns the model, its normalisation stats and the losses."""
    from tqdm import tqdm

    torch.manual_seed(cfg.seed)
    torch.set_num_threads(cfg.threads)
    rng = np.random.default_rng(cfg.seed)
    stats = init["stats"] if init else normalisation_stats(arrays)
    model = Gr00tFlowPolicy(cfg, stats)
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
        batch = {OBS_IMAGES: random_shift(images[b], cfg.shift_px, rng), OBS_STATE: state[b], TASK_INDEX: task[b],
                 ACTION: chunks[b], ACTION_IS_PAD: pad[b]}  # fmt: skip
        loss, info = model(batch)
        opt.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        sched.step()
        losses.append(info["loss"])
        bar.set_postfix(loss=f"{np.mean(losses[-20:]):.4f}", refresh=False)
    model.eval()
    return model, stats, losses


def train_policy(job: TrainJob) -> dict:
    """Rule ``train`` for gr00t_flow: the policy folder ``job.out`` with ``checkpoint.pt`` and ``train.json``
    (losses, CPU seconds); with ``job.init``, training continues from that folder's checkpoint, whose
    architecture must match."""
    params = {"threads": job.threads, **job.params}  # the job's threads unless the params set them
    cfg = Gr00tFlowConfig.from_dict({**params, "seed": job.seed})
    t0 = time.process_time()
    action_key = ACTION if cfg.action_space == "absolute" else ENV_ACTION
    arrays = load_arrays(job.dataset, job.repo_id, cfg.cameras, cfg.image_size, action_key, cfg.crop)
    t_load = time.process_time() - t0
    cfg = replace(cfg, state_dim=arrays["state"].shape[1], action_dim=arrays["action"].shape[1])
    init = None
    if job.init is not None:
        _, init = Gr00tFlowPolicy.from_checkpoint(job.init / "checkpoint.pt")
        base_cfg = Gr00tFlowConfig.from_dict(init["config"])
        diff = [k for k in ARCHITECTURE if getattr(base_cfg, k) != getattr(cfg, k)]
        if diff:
            raise ValueError(f"{job.init}/checkpoint.pt: trained with another architecture ({diff} differ)")
    model, stats, losses = train(arrays, cfg, init)
    regime = "finetune" if job.init else "scratch"
    record = {
        "policy": POLICY_TYPE,
        "seed": job.seed,
        "regime": regime,
        "init": str(job.init) if job.init else None,
        "config": params,
        "loss_first": float(np.mean(losses[:20])),
        "loss_last": float(np.mean(losses[-20:])),
        "losses": [round(x, 5) for x in losses],
        "cpu_seconds": {"load": t_load, "train": time.process_time() - t0 - t_load},
        "n_params": sum(p.numel() for p in model.parameters()),
    }
    dataset = job.dataset_record()
    with atomic(job.out, folder=True) as tmp:
        save_checkpoint(tmp / "checkpoint.pt", POLICY_TYPE, model, stats, losses=losses, dataset=dataset,
                        regime=regime)  # fmt: skip
        write_json(tmp / "train.json", {**record, "dataset": dataset})
    log.info("%s: loss %.4f -> %.4f, %.0f s CPU", job.out, record["loss_first"], record["loss_last"],
             record["cpu_seconds"]["train"])  # fmt: skip
    return record
