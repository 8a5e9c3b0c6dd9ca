"""Rollout metrics and the results table (rule ``report``).

* success rate per object, and over objects by split (ID, OOD) and on average (mean of the ID and OOD rates);
* turnover ratio: of the objects that never succeeded under the base policy, the share that succeed at least
  once under the other policy (``None`` when the base policy never fails on every rollout of any object);
* class recovery per object: the success rate under the other policy against the base's (difference), for the
  objects the base policy finds hard (success <= ``hard_threshold``);
* mean and spread (standard deviation) over training seeds.

    python -m pose6daug.metrics --rollouts results/rollouts --base base --out-prefix results/report/policies
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import numpy as np
import pandas as pd

log = logging.getLogger("pose6daug.metrics")


def per_object(df: pd.DataFrame) -> pd.DataFrame:
    """Success rate per (policy, training seed, object), with the object's split."""
    g = df.groupby(["policy", "train_seed", "object_id"])
    return g.agg(
        success=("success", "mean"), rollouts=("success", "size"), split=("object_split", "first")
    ).reset_index()


def success_rates(obj: pd.DataFrame) -> pd.DataFrame:
    """ID, OOD and average success rate per (policy, training seed); average = mean of the split rates present."""
    rows = []
    for (pol, seed), g in obj.groupby(["policy", "train_seed"]):
        r = {"policy": pol, "train_seed": seed}
        for split in ("id", "ood"):
            s = g[g["split"] == split]["success"]
            r[split] = float(s.mean()) if len(s) else np.nan
        r["average"] = float(np.nanmean([r["id"], r["ood"]]))
        rows.append(r)
    return pd.DataFrame(rows)


def turnover(base: pd.Series, other: pd.Series) -> float | None:
    """Share of the objects with zero base successes that succeed at least once under ``other`` (rates indexed by
    object id)."""
    never = base[base == 0].index
    if len(never) == 0:
        return None
    return float((other.reindex(never).fillna(0) > 0).mean())


def class_recovery(base: pd.Series, other: pd.Series, hard_threshold: float = 0.3) -> pd.DataFrame:
    hard = base[base <= hard_threshold].index
    out = pd.DataFrame({"base": base.reindex(hard), "after": other.reindex(hard).fillna(0)})
    out["recovery"] = out["after"] - out["base"]
    return out


def table(df: pd.DataFrame, base_policy: str, hard_threshold: float = 0.3) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per policy: success ID/OOD/average and turnover (mean and std over training seeds); per hard object: the
    recovery of each policy."""
    obj = per_object(df)
    rates = success_rates(obj)
    turn = []
    recov = []
    for (pol, seed), g in obj.groupby(["policy", "train_seed"]):
        b = obj[(obj["policy"] == base_policy) & (obj["train_seed"] == seed)].set_index("object_id")["success"]
        o = g.set_index("object_id")["success"]
        turn.append(
            {"policy": pol, "train_seed": seed, "turnover": turnover(b, o) if pol != base_policy else None}
        )
        if pol != base_policy:
            rc = class_recovery(b, o, hard_threshold).reset_index().rename(columns={"index": "object_id"})
            rc["policy"], rc["train_seed"] = pol, seed
            recov.append(rc)
    rates = rates.merge(pd.DataFrame(turn), on=["policy", "train_seed"])
    summary = rates.drop(columns="train_seed").groupby("policy").agg(["mean", "std"])
    summary.columns = [f"{a}_{b}" for a, b in summary.columns]
    summary["train_seeds"] = rates.groupby("policy").size()
    recovery = pd.concat(recov, ignore_index=True) if recov else pd.DataFrame()
    return summary.reset_index(), recovery


def load_rollouts(root: Path) -> pd.DataFrame:
    """Every ``{policy}/{train_seed}/{object}/{seed}.parquet`` under ``root``."""
    frames = []
    for p in sorted(Path(root).glob("*/*/*/*.parquet")):
        d = pd.read_parquet(p)
        d["policy"], d["train_seed"] = p.parts[-4], int(p.parts[-3])
        frames.append(d)
    if not frames:
        raise FileNotFoundError(
            f"{root}: no rollout tables ({{policy}}/{{train_seed}}/{{object}}/{{seed}}.parquet)"
        )
    return pd.concat(frames, ignore_index=True)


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
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)


def _md(df: pd.DataFrame) -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        cells = [f"{v:.2f}" if isinstance(v, float) and np.isfinite(v) else ("n/a" if isinstance(v, float) else str(v))
                 for v in r]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    from pose6daug.io_utils import atomic_write_text

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rollouts", required=True)
    ap.add_argument("--base", required=True, help="the base policy's name")
    ap.add_argument("--hard-threshold", type=float, default=0.3)
    ap.add_argument("--out-prefix", required=True)
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    df = load_rollouts(Path(args.rollouts))
    summary, recovery = table(df, args.base, args.hard_threshold)
    out = Path(args.out_prefix)
    atomic_write_text(out.with_name(out.name + "_success.csv"), summary.to_csv(index=False))
    atomic_write_text(out.with_name(out.name + "_recovery.csv"), recovery.to_csv(index=False))
    md = [
        "# Policy success in Counter-to-Cabinet rollouts",
        "",
        f"Success rate (ID, OOD, average of the two), turnover ratio against `{args.base}`; mean and std over",
        f"training seeds; {len(df)} rollouts.",
        "",
        _md(summary),
        "",
        f"## Class recovery on the objects `{args.base}` finds hard (success <= {args.hard_threshold:.0%})",
        "",
        _md(recovery) if len(recovery) else "(no hard objects)",
    ]
    atomic_write_text(out.with_name(out.name + ".md"), "\n".join(md) + "\n")
    plot_success(summary, out.with_name(out.name + "_success.png"))
    log.info("\n%s", summary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
