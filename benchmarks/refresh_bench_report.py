"""Rewrite the committed bench report (benchmarks/results/bench_earlier/) with the current report code, from the counts its
tables hold: the rollouts themselves are not committed.

What the current code computes differently from the code that wrote the tables, and how it is recomputed here:

* ``average_ci_lo`` / ``average_ci_hi`` (appendix and Table 1): the interval of the mean of the ID and OOD rates
  (:func:`pose6daug.report.stats.stratified_wilson`), from each split's pooled successes and rollouts, which the
  appendix holds exactly (``id_mean * id_n`` successes: every seed has as many rollouts per object);
* ``failure_episodes`` (Table 1): the total over training seeds, which ``failure_success_n`` holds.

Every other number is the committed one; ``policies.md`` and the plots are written again from the tables, and
``run.json`` records the refresh.

    python benchmarks/refresh_bench_report.py [--dir benchmarks/results/bench_earlier]
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd

from pose6daug.plan import jobs
from pose6daug.plan.config import workflow_config
from pose6daug.report.__main__ import write_report
from pose6daug.report.stats import stratified_wilson

REPO = Path(__file__).resolve().parents[1]


def split_counts(row: pd.Series, split: str) -> tuple[int, int]:
    """(successes, rollouts) of one split from a table row's pooled rate and count."""
    n = int(row[f"{split}_n"])
    k = float(row[f"{split}_mean"]) * n
    if abs(k - round(k)) > 1e-6:
        raise ValueError(f"{split}: {row[f'{split}_mean']} x {n} rollouts is not a count of successes")
    return round(k), n


def average_intervals(appendix: pd.DataFrame) -> dict[str, tuple[float, float]]:
    out = {}
    for _, r in appendix.iterrows():
        (ki, ni), (ko, no) = split_counts(r, "id"), split_counts(r, "ood")
        out[r["policy"]] = stratified_wilson([ki, ko], [ni, no])
    return out


def hard_reasons(md: str, objects: list[str]) -> dict[str, str]:
    """Each hard object's reasons, from the sentence of Table 2 that lists them."""
    m = re.search(r"Objects `\w+` finds hard \((.*?)\); success of", md, re.S)
    if m is None:
        raise ValueError("policies.md: no list of the hard objects in Table 2")
    text, out = m.group(1), {}
    for i, o in enumerate(objects):
        end = text.find(f"; {objects[i + 1]}: ") if i + 1 < len(objects) else len(text)
        out[o] = text[text.index(f"{o}: ") + len(o) + 2 : end]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", type=Path, default=REPO / "benchmarks" / "results" / "bench_earlier")
    args = ap.parse_args(argv)
    d = args.dir
    run = json.loads((d / "run.json").read_text())
    cfg = workflow_config({"preset": "bench"}, REPO, REPO / "workflow" / "presets")
    base = cfg["evaluation"]["base_policy"]
    read = lambda name: pd.read_csv(d / name)  # noqa: E731
    appendix, t1, t2 = (
        read("appendix_all_episodes.csv"),
        read("table1_failure_episodes.csv"),
        read("table2_hard_objects.csv"),
    )
    progress, cmp = read("progress_all_episodes.csv"), read("comparisons.csv")
    ci = average_intervals(appendix)
    for table in (appendix, t1):
        table["average_ci_lo"] = [ci[p][0] for p in table["policy"]]
        table["average_ci_hi"] = [ci[p][1] for p in table["policy"]]
    t1["failure_episodes"] = t1["failure_success_n"]
    hard = [o for o in t2["object_id"] if not o.startswith("all ")]
    why = hard_reasons((d / "policies.md").read_text(), hard)
    n_rollouts = int(appendix["rollouts"].sum())
    write_report(d, n_rollouts, base, jobs.policy_meta(cfg), t1, t2, cmp, why, appendix, progress)
    git = ["git", "-C", str(REPO)]
    commit = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = bool(subprocess.run([*git, "status", "--porcelain", "--", "pose6daug", "benchmarks", ":!benchmarks/results"],
                                capture_output=True, text=True).stdout.strip())  # fmt: skip
    run["report_refreshed"] = {
        "by": "benchmarks/refresh_bench_report.py",
        "commit": commit,
        "dirty": dirty,
        "what": "average_ci_* (appendix, Table 1) as the interval of the mean of the ID and OOD rates (its effective "
        "number of rollouts at most the rollouts behind it), and Table 1's failure_episodes as the total over "
        "training seeds, from the committed counts; policies.md and the plots rewritten; every other number as the "
        "run wrote it",
    }
    (d / "run.json").write_text(json.dumps(run, indent=1) + "\n")
    for p, (lo, hi) in ci.items():
        mean = float(appendix.loc[appendix["policy"] == p, "average_mean"].iloc[0])
        print(f"{p:10s} average {mean:.3f} [{lo:.3f}, {hi:.3f}]")
        assert lo <= mean <= hi or np.isnan(lo)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
