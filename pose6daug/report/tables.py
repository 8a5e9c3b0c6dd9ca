"""Rollout metrics and the paper's tables (rule ``report``: :mod:`pose6daug.report.__main__`), mean and spread (std) over training seeds.

* success rate per object, and over objects by split (ID, OOD) and on average (mean of the ID and OOD rates);
* turnover ratio: of the objects that never succeeded under the base policy, the share that succeed at least
  once under the other policy (NaN when the base policy succeeds at least once on every object);
* class recovery per hard object: its success under a fine-tuned policy minus the base policy's.

Tables: **Table 1** (failure episodes, by method: policies trained from scratch on original + augmented data,
success on the rollouts the base policy failed), **Table 2** (hard objects: base vs fine-tuned success and
recovery per object), **appendix** (all episodes, ID / OOD / average, every policy), and **task progress** (share
of rollouts that grasped, lifted, reached the cabinet, succeeded: where success is rare, how far policies get).

    python -m pose6daug.report --rollouts results/rollouts/base/0/rs_can/0.parquet ... --base base \\
        --policies '{"base": {...}}' --hard results/hard/targets.json --out-dir results/report
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import numpy as np
import pandas as pd

log = logging.getLogger("pose6daug.report.tables")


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


def load_rollouts(paths: list[str | Path]) -> pd.DataFrame:
    """Exactly the rollout tables ``paths`` (each ``.../{policy}/{train_seed}/{object}/{seed}.parquet``), nothing
    else: the workflow passes the files of the current config, so a stale table left in ``results/rollouts`` (an
    object, seed or policy no longer configured) never enters a table.  Read in path order, so tables do not depend
    on the order of the arguments."""
    paths = [Path(p) for p in sorted(set(map(str, paths)))]  # in path order, whatever order they came in
    if not paths:
        raise ValueError("no rollout tables given")
    missing = [str(p) for p in paths if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"rollout tables missing: {missing[:5]}{' ...' if len(missing) > 5 else ''}")
    frames = []
    for p in paths:
        if len(p.parts) < 4 or not p.parts[-3].isdigit() or p.suffix != ".parquet":
            raise ValueError(f"{p}: not a rollout table ({{policy}}/{{train_seed}}/{{object}}/{{seed}}.parquet)")
        d = pd.read_parquet(p, use_threads=False)  # small tables; no thread pool left running at exit
        d["policy"], d["train_seed"] = p.parts[-4], int(p.parts[-3])
        frames.append(d)
    return pd.concat(frames, ignore_index=True)


def add_rollouts_argument(ap, whose: str = "") -> None:
    """The ``--rollouts`` option of the report's command lines (read with :func:`rollout_paths`)."""
    ap.add_argument(
        "--rollouts",
        nargs="+",
        required=True,
        help=f"{whose}rollout tables ({{policy}}/{{train_seed}}/{{obj}}/{{seed}}.parquet); '-' reads their paths from stdin",
    )


def rollout_paths(args: list[str], stdin=None) -> list[str]:
    """The rollout tables named on a command line: file paths, and ``-`` for a list read from stdin (one path per
    line), which is how the rules pass thousands of them (a pipe from the shell's ``printf`` builtin has no
    argument-length limit)."""
    out = []
    for a in args:
        if a == "-":
            out += [line.strip() for line in (stdin or sys.stdin).read().splitlines() if line.strip()]
        else:
            out.append(a)
    return out
