"""Rule ``report``: the paper's tables and plots from the rollouts (see :mod:`pose6daug.report.tables`).

    python -m pose6daug.report --rollouts results/rollouts/base/0/rs_can/0.parquet ... --base base \\
        --policies '{"base": {...}}' --hard results/hard/targets.json --out-dir results/report

Only the rollout tables given are read (``-``: their paths, one per line, from stdin), every one of a policy in
``--policies``: rule ``report`` passes exactly the current config's, so stale tables in ``results/rollouts`` never
enter.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from pose6daug.core.io_utils import atomic_write_text
from pose6daug.report.plots import plot_hard, plot_success
from pose6daug.report.tables import (
    add_rollouts_argument,
    appendix_table,
    load_rollouts,
    per_object,
    progress_table,
    rollout_paths,
    table1,
    table2,
)

log = logging.getLogger("pose6daug.report")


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
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_rollouts_argument(ap)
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
    paths = rollout_paths(args.rollouts)
    df = load_rollouts(paths)
    if unknown := sorted(set(df["policy"]) - set(policies)):
        raise ValueError(f"--rollouts: tables of policies {unknown} that --policies does not list")
    log.info("%d rollout tables, %d rollouts", len(paths), len(df))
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
