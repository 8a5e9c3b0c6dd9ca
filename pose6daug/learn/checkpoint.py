"""Checkpoint files (``checkpoint.pt``): a policy's weights with everything needed to rebuild and audit it (its
type, configuration, normalisation statistics, losses, dataset, code version), saved with ``torch.save`` and loaded
with ``weights_only=True``, so loading never runs code."""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import torch

import pose6daug

REQUIRED = ("state_dict", "config", "stats", "type")


def save_checkpoint(path, policy_type: str, model, stats: dict, **fields) -> None:
    """``model`` (with its configuration dataclass ``model.cfg``) of ``policy_type``, its normalisation ``stats``
    and further ``fields`` (losses, dataset, regime, ...)."""
    torch.save(
        {
            "type": policy_type,
            "state_dict": model.state_dict(),
            "config": asdict(model.cfg),
            "stats": stats,
            "code_version": pose6daug.__version__,
            **fields,
        },
        path,
    )


def read_checkpoint(path, policy_type: str) -> dict:
    """The contents of a checkpoint of ``policy_type`` written by :func:`save_checkpoint`; an error names the file
    and what is wrong (missing, not loadable without running code, a field missing, another policy type)."""
    path = Path(path)
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise FileNotFoundError(f"{path}: checkpoint not found") from None
    except Exception as e:
        raise ValueError(f"{path}: not a loadable checkpoint ({type(e).__name__}: {e})") from None
    if not isinstance(ckpt, dict):
        raise ValueError(f"{path}: not a checkpoint (a {type(ckpt).__name__}, not a dict)")
    for key in REQUIRED:
        if key not in ckpt:
            raise ValueError(f"{path}: missing field {key!r}")
    if ckpt["type"] != policy_type:
        raise ValueError(f"{path}: a checkpoint of policy type {ckpt['type']!r}, not {policy_type!r}")
    return ckpt
