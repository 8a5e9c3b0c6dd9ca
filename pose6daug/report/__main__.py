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

from pose6daug.core import cli
from pose6daug.core.io_utils import atomic_write_text
from pose6daug.report.ablation import ABLATION_COLUMNS, ablation_markdown, ablation_table
from pose6daug.report.plots import plot_hard, plot_success
from pose6daug.report.rollouts import add_rollouts_argument, load_rollouts, rollout_paths
from pose6daug.report.tables import (
    COMPARISON_COLUMNS,
    appendix_table,
    comparisons,
    first_primary,
    objects_table,
    per_object,
    progress_table,
    table1,
    table2,
)

log = logging.getLogger("pose6daug.report")


COUNTS = ("failure_episodes", "rollouts", "train_seeds", "n_pairs", "a_only", "b_only")
PARTS = ("_mean", "_std", "_ci_lo", "_ci_hi")


def _cell(v, count: bool = False, p: bool = False) -> str:
    if isinstance(v, float) and np.isfinite(v):
        return f"{v:g}" if count else f"{v:.3g}" if p else f"{v:.2f}"
    return "n/a" if isinstance(v, float) else str(v)


def _md(df: pd.DataFrame) -> str:
    """A markdown table.  ``<x>_mean``, ``<x>_std``, ``<x>_ci_lo`` and ``<x>_ci_hi`` merge into one ``x`` column,
    ``mean ± std [lo, hi]`` (a plain ``x`` with ``x_ci_lo`` / ``x_ci_hi``: ``x [lo, hi]``); a ``<x>_n`` column is
    headed ``n``; counts print as integers and p-values (``p_mcnemar``, ``<x>_p``) with 3 significant digits."""
    cols: list[str] = []
    for c in df.columns:
        strip = next((c[: -len(s)] for s in PARTS if c.endswith(s)), None)
        base = strip if strip is not None and (strip in df.columns or f"{strip}_mean" in df.columns) else c
        if base not in cols:
            cols.append(base)
    is_n = {c: c.endswith("_n") and f"{c[:-2]}_mean" in df.columns for c in cols}
    lines = ["| " + " | ".join("n" if is_n[c] else c for c in cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        cells = []
        for c in cols:
            if f"{c}_mean" in df.columns:
                m, sd = float(r[f"{c}_mean"]), float(r[f"{c}_std"])
                cell = _cell(m) + (f" ± {sd:.2f}" if np.isfinite(sd) else "")
            else:
                cell = _cell(r[c], c in COUNTS or is_n[c], c.startswith(("p_", "fo_p_")) or c.endswith("_p"))
            if f"{c}_ci_lo" in df.columns and np.isfinite(lo := float(r[f"{c}_ci_lo"])):
                cell += f" [{lo:.2f}, {float(r[f'{c}_ci_hi']):.2f}]"
            cells.append(cell)
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


CI_NOTE = (
    "Each rate reads mean ± std over training seeds, then [the Wilson 95% interval] of the successes pooled over "
    "the rollouts of all training seeds behind the cell; the `n` after it counts those rollouts (for ID / OOD: "
    "the rollouts of the split's objects). The average is the mean of the ID and OOD rates: its interval is that "
    "mean's (a Wilson interval at the effective number of rollouts), its `n` both splits' rollouts."
)


SPLIT_NOTE = (
    "ID and OOD are the object library's shape families (`split`): ID a family of the seen instances' kind, OOD "
    "another family of a seen category. They do not say what the policy was trained on: `training` in the table "
    "of the evaluated objects does (seen object, unseen object of a trained category, unseen category), and "
    "a hard object, which a method's data may hold, counts in its split here."
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_rollouts_argument(ap)
    ap.add_argument("--base", required=True, help="the base policy's name")
    ap.add_argument("--policies", required=True, help="JSON: policy -> {dataset, sources, init}")
    ap.add_argument(
        "--hard", default="", help="targets.json of the failure-driven choice (else: base <= threshold)"
    )
    ap.add_argument("--hard-threshold", type=float, default=0.3)
    ap.add_argument(
        "--primary",
        default="[]",
        help="JSON: the primary comparisons [{a, b, scope}] (evaluation.primary_comparisons)",
    )
    ap.add_argument("--ablation", default="{}", help="JSON {control, arms: {policy: what}} (evaluation.ablation)")
    ap.add_argument("--seen-controls", default="[]", help="JSON list: the seen objects the ablation reports")
    ap.add_argument("--out-dir", required=True)
    args = ap.parse_args(argv)
    policies, base = json.loads(args.policies), args.base
    paths = rollout_paths(args.rollouts)
    df = load_rollouts(paths)
    if unknown := sorted(set(df["policy"]) - set(policies)):
        raise ValueError(f"--rollouts: tables of policies {unknown} that --policies does not list")
    log.info("%d rollout tables, %d rollouts", len(paths), len(df))
    t1 = t2 = pd.DataFrame()
    hard: list[str] = []
    cmp, why, info = pd.DataFrame(columns=COMPARISON_COLUMNS), None, None
    if base in policies:
        never = []
        if args.hard:
            info = json.loads(Path(args.hard).read_text())
            hard, why = info["hard"], {o: "; ".join(info["objects"][o]["reasons"]) for o in info["hard"]}
            never = info.get("never_solved") or []
        else:
            rates = per_object(df[df["policy"] == base]).groupby("object_id")["success"].mean()
            hard = list(rates[rates <= args.hard_threshold].index)
            why = {o: f"success {rates[o]:.0%} <= {args.hard_threshold:.0%}" for o in hard}
        t1 = table1(df, base, policies, never)
        t2 = table2(df, base, hard, policies) if hard else pd.DataFrame()
        cmp = comparisons(df, base, hard, policies, json.loads(args.primary), never)
    tables = {"appendix": appendix_table(df), "progress": progress_table(df), "objects": objects_table(df, info)}
    md = write_report(Path(args.out_dir), len(df), base, policies, t1, t2, cmp, why, tables)
    write_ablation(
        Path(args.out_dir), df, json.loads(args.ablation), json.loads(args.seen_controls), hard, policies
    )
    # every rollout's row: any table or test can be recomputed from it
    keep = [c for c in ROLLOUT_COLUMNS if c in df.columns]
    atomic_write_text(Path(args.out_dir) / "rollouts.csv", df[keep].to_csv(index=False))
    log.info("\n%s", md)
    return 0


def write_ablation(out: Path, df, ablation: dict, seen: list[str], hard: list[str], policies: dict) -> None:
    """ablation.csv and ablation.md (a note when no ablation is configured)."""
    arms, control = dict(ablation.get("arms") or {}), ablation.get("control") or ""
    table = (
        ablation_table(df, list(arms), control, hard, seen, policies)
        if arms
        else pd.DataFrame(columns=ABLATION_COLUMNS)
    )
    atomic_write_text(out / "ablation.csv", table.to_csv(index=False))
    md = ablation_markdown(table, control, arms) if arms else "# Ablation\n\n(no evaluation.ablation configured)\n"
    atomic_write_text(out / "ablation.md", md)


ROLLOUT_COLUMNS = ["policy", "train_seed", "object_id", "object_category", "object_split", "seed", "rollout",
                   "placement_seed", "success", "grasped", "lifted", "reached_cabinet", "max_lift_m", "steps", "stop",
                   "object_in_cabinet"]  # fmt: skip


def write_report(
    out: Path,
    n_rollouts: int,
    base: str,
    policies: dict,
    t1: pd.DataFrame,
    t2: pd.DataFrame,
    cmp: pd.DataFrame,
    why: dict | None,
    tables: dict[str, pd.DataFrame],
) -> str:
    """The report's files from its tables (:mod:`pose6daug.report.tables`): the CSVs, ``policies.md`` and the
    plots; ``why``: each hard object's reasons (None: no base policy, no Table 1 or 2); ``tables``: the appendix,
    task progress and objects tables.  Returns the markdown."""
    appendix, progress = tables["appendix"], tables["progress"]
    md = [
        "# Policy success in Counter-to-Cabinet rollouts",
        "",
        f"{n_rollouts} rollouts; mean ± std over training seeds [95% interval].",
        "",
    ]
    if why is not None:
        primary = first_primary(policies, t1["policy"])
        diff = f"{primary} − policy"
        cols = {"diff_vs_primary": diff, "diff_ci_lo": f"{diff}_ci_lo", "diff_ci_hi": f"{diff}_ci_hi"}
        t1_md = (
            t1.rename(columns=cols)
            if primary
            else t1.drop(columns=[*cols, "p_placement", "p_mcnemar"], errors="ignore")
        )
        md += [
            "## Table 1: failure episodes, by method",
            "",
            f"Policies trained on the listed data (the base policy's, plus a method's), from scratch or continued "
            f"from `{base}` (`init`). "
            + (
                "`failure_objects_success`: success on the objects the base policy never solved in the selection "
                "rollouts (the paper's failure set), over their evaluation rollouts at fresh placements; "
                "`fo_<diff>` compares the primary policy with each row there. "
                if "failure_objects_success_mean" in t1.columns
                else ""
            )
            + "`failure_success`: success on the "
            f"{int(t1['failure_episodes'].max()) if len(t1) else 0} rollouts of all training seeds (same placements) "
            f"on which `{base}` failed; `average`: mean of the ID and OOD success rates (its interval: of that "
            f"mean, its `n`: all rollouts); `turnover`: share of the objects `{base}` never succeeded on that now succeed at "
            f"least once (its interval and `n` are over those objects, per training seed). {CI_NOTE}"
            + (
                f" `{diff}`: the success of `{primary}` (the first such policy trained on Pose6DAug data) "
                f"minus the row's, on the paired failure episodes, [two-way cluster bootstrap 95% interval over "
                f"placements and training seeds], `p_placement` the sign-flip test over placements (the unit: the "
                f"seeds share them) and `p_mcnemar` the exact McNemar test over rollouts pooled as if independent."
                if primary
                else ""
            ),
            "",
            _md(t1_md),
            "",
            "## Table 2: hard objects",
            "",
            f"Objects `{base}` finds hard ({'; '.join(f'{o}: {w}' for o, w in why.items()) or 'none'}); success "
            f"of `{base}`"
            + (
                ", of the scripted expert (the ceiling: an object it cannot do is hard for physics)"
                if any(policies[p].get("kind") == "expert" and f"{p}_mean" in t2.columns for p in policies)
                else ""
            )
            + f" and of each policy continued from another; `recovery_<policy>`: its success minus "
            f"`{base}`'s, [two-way cluster bootstrap 95% interval over placements and training seeds], "
            f"`recovery_<policy>_p` the sign-flip test over placements, and its `n` the paired rollouts. {CI_NOTE}",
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
    atomic_write_text(out / "comparisons.csv", cmp.to_csv(index=False))
    plot_hard(t2, out / "hard_objects.png")
    md += [
        "## Paired comparisons",
        "",
        "Each policy trained on Pose6DAug data (`a`) against the base policy and the other policies of its regime "
        "(`b`), on the same placements: `n_pairs` paired rollouts (same training seed, object, job seed and rollout "
        "index); `diff` = `rate_a` - `rate_b` [hierarchical-bootstrap 95% interval: training seeds, then placements, "
        "resampled]; "
        + (
            "`seed_ci_lo` / `seed_ci_hi`: the 95% t-interval of `diff` over the `train_seeds` (each seed's paired "
            "mean one observation, so the seeds' spread counts; empty with one seed); "
            if "seed_ci_lo" in cmp.columns
            else ""
        )
        + "`a_only` / `b_only`: pairs only `a` / only `b` succeeded on; `p_mcnemar`: exact McNemar test over the "
        "pairs as if independent. The placements are shared across training seeds, so the unit of the tests that "
        "count is the placement: `placements` of them, `cluster_ci_lo` / `cluster_ci_hi` the two-way cluster "
        "bootstrap 95% interval (placements and training seeds resampled), `p_placement` the sign-flip test over "
        "the placements' mean differences (exact up to 16 non-zero placements)."
        + (
            " `primary`: a comparison declared before the run (evaluation.primary_comparisons); `p_holm`: the primary "
            "comparisons' `p_placement` Holm-adjusted as one family. Every other row is exploratory."
            if "p_holm" in cmp.columns
            else ""
        ),
        "",
        _md(cmp.rename(columns={"ci_lo": "diff_ci_lo", "ci_hi": "diff_ci_hi"}))
        if len(cmp)
        else "(no comparisons)",
        "",
    ]
    md += ["## Appendix: all episodes, ID / OOD", "", SPLIT_NOTE + " " + CI_NOTE, "", _md(appendix), ""]
    md += ["## The evaluated objects", "", SPLIT_NOTE, "", _md(tables["objects"]), ""]
    md += [
        "## Task progress: how far rollouts get",
        "",
        "Share of all rollouts that ever grasped the object (both fingers on it, pad or body), lifted it "
        f"(grasped, 5 cm above its start), brought it inside the cabinet, and succeeded. {CI_NOTE}",
        "",
        _md(progress),
        "",
    ]
    atomic_write_text(out / "policies.md", "\n".join(md))
    plot_success(appendix, out / "policies_success.png")
    return "\n".join(md)


if __name__ == "__main__":
    sys.exit(cli.run(main))
