"""The report's plots: success by policy and object, and the hard objects' recovery."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd


def _save_figure(fig, path: Path) -> None:
    """Write a figure through a temporary file and a rename, then close it."""
    import matplotlib.pyplot as plt

    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)


def _ci_err(t: pd.DataFrame, col: str) -> np.ndarray:
    """Error bars from ``<col>_mean`` to the ends of its interval ``<col>_ci_lo`` / ``<col>_ci_hi`` (none where
    there is no interval; clipped at 0 where the mean lies outside it, as a mean of per-object rates can)."""
    m = t[f"{col}_mean"].to_numpy(float)
    err = np.stack([m - t[f"{col}_ci_lo"].to_numpy(float), t[f"{col}_ci_hi"].to_numpy(float) - m])
    return np.clip(np.nan_to_num(err), 0, None)


def plot_success(summary: pd.DataFrame, path: Path) -> None:
    """Bar chart of success (ID, OOD, average) by policy (mean over seeds), with the Wilson 95% intervals as error
    bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.arange(len(summary))
    fig, ax = plt.subplots(figsize=(max(4, 1.2 * len(summary) + 2), 3), dpi=120)
    for k, (col, label) in enumerate((("id", "ID"), ("ood", "OOD"), ("average", "average"))):
        err = _ci_err(summary, col)
        ax.bar(x + (k - 1) * 0.27, summary[f"{col}_mean"].fillna(0), 0.27, yerr=err, label=label, capsize=2)
    ax.set_xticks(x, summary["policy"])
    ax.set_ylim(0, 1)
    ax.set_ylabel("success rate (95% CI)")
    ax.legend(frameon=False, ncols=3, loc="upper left")
    fig.tight_layout()
    _save_figure(fig, path)


def plot_hard(t2: pd.DataFrame, path: Path) -> None:
    """Bar chart of success on each hard object: the base policy and each fine-tuned policy (Table 2), with the
    Wilson 95% intervals as error bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pols = [c[: -len("_mean")] for c in t2.columns if c.endswith("_mean") and not c.startswith("recovery_")]
    x = np.arange(len(t2))
    w = 0.8 / max(1, len(pols))
    fig, ax = plt.subplots(figsize=(max(4, 0.18 * len(t2) * len(pols) + 3.5), 3.2), dpi=120)
    if not len(t2):
        ax.text(0.5, 0.5, "no hard objects", ha="center", va="center", transform=ax.transAxes)
        t2 = pd.DataFrame({"object_id": []})
    for k, p in enumerate(pols):
        err = _ci_err(t2, p)
        ax.bar(x + (k - (len(pols) - 1) / 2) * w, t2[f"{p}_mean"].fillna(0), w, yerr=err, label=p, capsize=2)
    ax.set_xticks(x, t2["object_id"], rotation=30, ha="right")
    ax.set_ylim(0, 1)
    ax.set_ylabel("success rate (95% CI)")
    ax.set_title("Table 2: success on the hard objects")
    if pols:  # beside the axes, one policy a line: every label shows and no bar is hidden
        ax.legend(frameon=False, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    _save_figure(fig, path)
