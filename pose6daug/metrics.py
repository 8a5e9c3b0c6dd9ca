"""Rollout metrics and the paper's tables (rule ``report``), mean and spread (std) over training seeds.

* success rate per object, and over objects by split (ID, OOD) and on average (mean of the ID and OOD rates);
* turnover ratio: of the objects that never succeeded under the base policy, the share that succeed at least
  once under the other policy (NaN when the base policy succeeds at least once on every object);
* class recovery per hard object: its success under a fine-tuned policy minus the base policy's.

Tables: **Table 1** (failure episodes, by method: policies trained from scratch on original + augmented data,
success on the rollouts the base policy failed), **Table 2** (hard objects: base vs fine-tuned success and
recovery per object), **appendix** (all episodes, ID / OOD / average, every policy), and **task progress** (share
of rollouts that grasped, lifted, reached the cabinet, succeeded: where success is rare, how far policies get).

    python -m pose6daug.metrics --rollouts results/rollouts --base base --policies '{"base": {...}}' \\
        --hard results/hard/targets.json --out-dir results/report
"""

from __future__ import annotations

import argparse
import json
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


def _mean_std(df: pd.DataFrame, by: list[str], cols: list[str]) -> pd.DataFrame:
    """Mean and standard deviation (over training seeds) of ``cols``, as ``<col>_mean`` / ``<col>_std``."""
    g = df.groupby(by, sort=False)[cols].agg(["mean", "std"])
    g.columns = [f"{a}_{b}" for a, b in g.columns]
    g["train_seeds"] = df.groupby(by, sort=False).size()
    return g.reset_index()


def appendix_table(df: pd.DataFrame) -> pd.DataFrame:
    """The appendix table: success on all episodes, ID / OOD / average, per policy (mean, std over seeds)."""
    rates = success_rates(per_object(df))
    out = _mean_std(rates, ["policy"], ["id", "ood", "average"])
    out.insert(1, "rollouts", df.groupby("policy", sort=False).size().reindex(out["policy"]).to_numpy())
    return out


STAGES = ["grasped", "lifted", "reached_cabinet", "success"]


def progress_table(df: pd.DataFrame) -> pd.DataFrame:
    """Share of rollouts that reached each stage of the task (grasped, lifted, reached the cabinet, success), per
    policy (mean, std over seeds): where success is rare, this shows how far each policy gets."""
    missing = [c for c in STAGES if c not in df.columns]
    if missing:
        raise ValueError(f"rollout tables lack the task-progress columns {missing} (rerun the rollouts)")
    rates = df.groupby(["policy", "train_seed"], sort=False)[STAGES].mean().astype(float).reset_index()
    out = _mean_std(rates, ["policy"], STAGES)
    out.insert(1, "rollouts", df.groupby("policy", sort=False).size().reindex(out["policy"]).to_numpy())
    return out


def failure_episodes(df: pd.DataFrame, base_policy: str) -> pd.DataFrame:
    """Success of every policy on the base policy's failure episodes: the rollouts (same training seed, object, job
    seed and rollout index, hence the same initial placement) on which the base policy failed."""
    key = ["train_seed", "object_id", "seed", "rollout"]
    failed = df[(df["policy"] == base_policy) & ~df["success"].astype(bool)][key]
    sub = df.merge(failed, on=key)
    rows = []
    for (pol, seed), g in df.groupby(["policy", "train_seed"]):
        f = sub[(sub["policy"] == pol) & (sub["train_seed"] == seed)]["success"]
        rows.append({"policy": pol, "train_seed": seed, "failure_episodes": len(f),
                     "failure_success": float(f.mean()) if len(f) else np.nan})  # fmt: skip
    return pd.DataFrame(rows)


def table1(df: pd.DataFrame, base_policy: str, policies: dict[str, dict]) -> pd.DataFrame:
    """Table 1: policies trained from scratch, by the method that augmented their data: success on the base
    policy's failure episodes, on all episodes (average of ID and OOD), and turnover (mean, std over seeds)."""
    obj = per_object(df)
    rows = failure_episodes(df, base_policy).merge(success_rates(obj), on=["policy", "train_seed"])
    turn = []
    for (pol, seed), g in obj.groupby(["policy", "train_seed"]):
        b = obj[(obj["policy"] == base_policy) & (obj["train_seed"] == seed)].set_index("object_id")["success"]
        turn.append({"policy": pol, "train_seed": seed,
                     "turnover": np.nan if pol == base_policy else turnover(b, g.set_index("object_id")["success"])})  # fmt: skip
    rows = rows.merge(pd.DataFrame(turn), on=["policy", "train_seed"])
    rows["turnover"] = rows["turnover"].astype(float)
    scratch = [p for p in policies if not policies[p].get("init")]
    rows = rows[rows["policy"].isin(scratch)]
    out = _mean_std(rows, ["policy"], ["failure_success", "average", "turnover"])
    out.insert(1, "data", [" + ".join(policies[p]["sources"]) for p in out["policy"]])
    out.insert(2, "failure_episodes", rows.groupby("policy", sort=False)["failure_episodes"].mean().to_numpy())
    return out


def table2(df: pd.DataFrame, base_policy: str, hard: list[str], policies: dict[str, dict]) -> pd.DataFrame:
    """Table 2: on each hard object, the base policy's success and each fine-tuned policy's (one continued from
    another), and the per-object recovery (after - base); the last row averages over the hard objects."""
    obj = per_object(df)
    obj = obj[obj["object_id"].isin(hard)]
    tuned = [p for p in policies if policies[p].get("init") and p in set(obj["policy"])]
    wide = obj.pivot_table(index=["train_seed", "object_id"], columns="policy", values="success").reset_index()
    cols = [base_policy] + tuned
    for p in tuned:
        wide[f"recovery_{p}"] = wide[p] - wide[base_policy]
    value_cols = cols + [f"recovery_{p}" for p in tuned]
    mean_all = wide.groupby("train_seed")[value_cols].mean().reset_index().assign(object_id="all hard objects")
    wide = pd.concat([wide, mean_all], ignore_index=True)
    out = _mean_std(wide, ["object_id"], value_cols)
    order = {o: k for k, o in enumerate(list(hard) + ["all hard objects"])}
    return out.sort_values("object_id", key=lambda s: s.map(order)).reset_index(drop=True)


def load_rollouts(root: Path, policies: list[str] | None = None) -> pd.DataFrame:
    """Every ``{policy}/{train_seed}/{object}/{seed}.parquet`` under ``root`` (of ``policies``, if given)."""
    frames = []
    for p in sorted(Path(root).glob("*/*/*/*.parquet")):
        if policies is not None and p.parts[-4] not in policies:
            continue
        d = pd.read_parquet(p)
        d["policy"], d["train_seed"] = p.parts[-4], int(p.parts[-3])
        frames.append(d)
    if not frames:
        raise FileNotFoundError(
            f"{root}: no rollout tables ({{policy}}/{{train_seed}}/{{object}}/{{seed}}.parquet)"
        )
    return pd.concat(frames, ignore_index=True)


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


COUNTS = ("failure_episodes", "rollouts", "train_seeds")


def _cell(v, count: bool = False) -> str:
    if isinstance(v, float) and np.isfinite(v):
        return f"{v:g}" if count else f"{v:.2f}"
    return "n/a" if isinstance(v, float) else str(v)


def _md(df: pd.DataFrame) -> str:
    """A markdown table; ``<x>_mean`` and ``<x>_std`` columns merge into one ``x`` column, ``mean ± std``."""
    cols, seen = [], set()
    for c in df.columns:
        base = c.rsplit("_", 1)[0] if c.endswith(("_mean", "_std")) else c
        if base not in seen:
            seen.add(base)
            cols.append(base)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        cells = []
        for c in cols:
            if f"{c}_mean" in df.columns:
                m, sd = r[f"{c}_mean"], r[f"{c}_std"]
                cells.append(_cell(float(m)) + (f" ± {sd:.2f}" if np.isfinite(sd) else ""))
            else:
                cells.append(_cell(r[c], c in COUNTS))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    from pose6daug.io_utils import atomic_write_text

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rollouts", required=True)
    ap.add_argument("--base", required=True, help="the base policy's name")
    ap.add_argument("--policies", required=True, help="JSON: policy -> {dataset, sources, init}")
    ap.add_argument(
        "--hard", default="", help="targets.json of the failure-driven choice (else: base <= threshold)"
    )
    ap.add_argument("--hard-threshold", type=float, default=0.3)
    ap.add_argument("--out-dir", required=True)
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    policies = json.loads(args.policies)
    df = load_rollouts(Path(args.rollouts), policies=list(policies))
    out = Path(args.out_dir)
    appendix = appendix_table(df)
    progress = progress_table(df)
    md = [
        "# Policy success in Counter-to-Cabinet rollouts",
        "",
        f"{len(df)} rollouts; mean ± std over training seeds.",
        "",
    ]
    t1 = t2 = pd.DataFrame()
    if args.base in policies:
        t1 = table1(df, args.base, policies)
        if args.hard:
            info = json.loads(Path(args.hard).read_text())
            hard, why = info["hard"], {o: "; ".join(info["objects"][o]["reasons"]) for o in info["hard"]}
        else:
            rates = per_object(df[df["policy"] == args.base]).groupby("object_id")["success"].mean()
            hard = list(rates[rates <= args.hard_threshold].index)
            why = {o: f"success {rates[o]:.0%} <= {args.hard_threshold:.0%}" for o in hard}
        t2 = table2(df, args.base, hard, policies) if hard else pd.DataFrame()
        md += [
            "## Table 1: failure episodes, by method",
            "",
            f"Policies trained from scratch on the listed data. `failure_success`: success on the "
            f"{int(t1['failure_episodes'].max()) if len(t1) else 0} rollouts (same placements) on which `{args.base}` "
            f"failed; `average`: mean of ID and OOD success over all rollouts; `turnover`: share of the objects "
            f"`{args.base}` never succeeded on that now succeed at least once.",
            "",
            _md(t1),
            "",
            "## Table 2: hard objects",
            "",
            f"Objects `{args.base}` finds hard ({'; '.join(f'{o}: {w}' for o, w in why.items()) or 'none'}); success "
            f"of `{args.base}` and of each policy continued from another; `recovery_<policy>`: its success minus "
            f"`{args.base}`'s.",
            "",
            _md(t2) if len(t2) else "(no hard objects)",
            "",
        ]
    else:
        md += ["(no base policy: no Table 1 or Table 2)", ""]
    atomic_write_text(out / "table1_failure_episodes.csv", t1.to_csv(index=False))
    atomic_write_text(out / "table2_hard_objects.csv", t2.to_csv(index=False))
    atomic_write_text(out / "appendix_all_episodes.csv", appendix.to_csv(index=False))
    atomic_write_text(out / "progress_all_episodes.csv", progress.to_csv(index=False))
    plot_hard(t2, out / "hard_objects.png")
    md += ["## Appendix: all episodes, ID / OOD", "", _md(appendix), ""]
    md += [
        "## Task progress: how far rollouts get",
        "",
        "Share of all rollouts that ever grasped the object (both finger pads on it), lifted it "
        "(grasped, 5 cm above its start), brought it inside the cabinet, and succeeded.",
        "",
        _md(progress),
        "",
    ]
    atomic_write_text(out / "policies.md", "\n".join(md))
    plot_success(appendix, out / "policies_success.png")
    log.info("\n%s", "\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main())
