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


def plot_success(summary: pd.DataFrame, path: Path) -> None:
    """Bar chart of success (ID, OOD, average) by policy, with the spread over seeds as error bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.arange(len(summary))
    fig, ax = plt.subplots(figsize=(max(4, 1.2 * len(summary) + 2), 3), dpi=120)
    for k, (col, label) in enumerate((("id", "ID"), ("ood", "OOD"), ("average", "average"))):
        err = summary[f"{col}_std"].fillna(0).to_numpy()
        ax.bar(x + (k - 1) * 0.27, summary[f"{col}_mean"].fillna(0), 0.27, yerr=err, label=label, capsize=2)
    ax.set_xticks(x, summary["policy"])
    ax.set_ylim(0, 1)
    ax.set_ylabel("success rate")
    ax.legend(frameon=False, ncols=3, loc="upper left")
    fig.tight_layout()
    _save_figure(fig, path)


def plot_hard(t2: pd.DataFrame, path: Path) -> None:
    """Bar chart of success on each hard object: the base policy and each fine-tuned policy (Table 2)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pols = [c[: -len("_mean")] for c in t2.columns if c.endswith("_mean") and not c.startswith("recovery_")]
    x = np.arange(len(t2))
    w = 0.8 / max(1, len(pols))
    fig, ax = plt.subplots(figsize=(max(4, 0.9 * len(t2) + 2), 3), dpi=120)
    if not len(t2):
        ax.text(0.5, 0.5, "no hard objects", ha="center", va="center", transform=ax.transAxes)
        t2 = pd.DataFrame({"object_id": []})
    for k, p in enumerate(pols):
        err = t2[f"{p}_std"].fillna(0).to_numpy()
        ax.bar(x + (k - (len(pols) - 1) / 2) * w, t2[f"{p}_mean"].fillna(0), w, yerr=err, label=p, capsize=2)
    ax.set_xticks(x, t2["object_id"], rotation=30, ha="right")
    ax.set_ylim(0, 1)
    ax.set_ylabel("success rate")
    ax.set_title("Table 2: success on the hard objects")
    if pols:
        ax.legend(frameon=False, ncols=len(pols), loc="upper left")
    fig.tight_layout()
    _save_figure(fig, path)
