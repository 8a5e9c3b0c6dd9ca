"""The ablation table (``evaluation.ablation``): in Table 2's setting (the same base checkpoints, placements and
rollouts), each arm's success on the hard objects and on the seen controls, and its paired difference from the
control arm (the base fine-tuned as long on its own episodes) with a two-way cluster bootstrap interval (placements
and training seeds), a t-interval over training seeds and the sign-flip test over placements (the pooled McNemar p
beside it in the CSV).  One table says which of rescaling, appearance and trajectory limits
the swap."""

from __future__ import annotations

import numpy as np
import pandas as pd

from pose6daug.report.stats import compare, wilson

ABLATION_COLUMNS = ["arm", "data", "scope", "success", "ci_lo", "ci_hi", "n", "seed_std", "diff_vs_control",
                    "diff_ci_lo", "diff_ci_hi", "seed_ci_lo", "seed_ci_hi", "p_placement", "p_mcnemar"]  # fmt: skip


def ablation_table(
    df: pd.DataFrame, arms: list[str], control: str, hard: list[str], seen: list[str], policies: dict
) -> pd.DataFrame:
    """Rows per (arm, scope) for scopes ``hard objects`` and ``seen controls``; arms without rollouts are left out."""
    present = set(df["policy"])
    rows = []
    for scope, objects in (("hard objects", hard), ("seen controls", seen)):
        where = pd.DataFrame({"object_id": list(objects)})
        sub = df[df["object_id"].isin(objects)]
        for arm in [a for a in arms if a in present]:
            d = sub[sub["policy"] == arm]
            k, n = int(d["success"].sum()), len(d)
            lo, hi = wilson(k, n) if n else (np.nan, np.nan)
            per_seed = d.groupby("train_seed")["success"].mean()
            c = compare(df, arm, control, where) if arm != control and control in present else {}
            rows.append({
                "arm": arm, "data": " + ".join(policies.get(arm, {}).get("sources") or []) or "-",
                "scope": scope, "success": k / n if n else np.nan, "ci_lo": lo, "ci_hi": hi, "n": n,
                "seed_std": float(per_seed.std()) if len(per_seed) > 1 else np.nan,
                "diff_vs_control": c.get("diff", np.nan), "diff_ci_lo": c.get("cluster_ci_lo", np.nan),
                "diff_ci_hi": c.get("cluster_ci_hi", np.nan), "seed_ci_lo": c.get("seed_ci_lo", np.nan),
                "seed_ci_hi": c.get("seed_ci_hi", np.nan), "p_placement": c.get("p_placement", np.nan),
                "p_mcnemar": c.get("p_mcnemar", np.nan),
            })  # fmt: skip
    return pd.DataFrame(rows, columns=ABLATION_COLUMNS)


def _p(r) -> str:
    return "n/a" if r is None or pd.isna(r["p_placement"]) else f"{r['p_placement']:.3g}"


def ablation_markdown(table: pd.DataFrame, control: str, labels: dict[str, str]) -> str:
    """The table as markdown: one row per arm, the hard objects' and the seen controls' columns side by side."""

    def cell(r, key="success", lo="ci_lo", hi="ci_hi"):
        if pd.isna(r[key]):
            return "n/a"
        return f"{r[key]:+.2f} [{r[lo]:+.2f}, {r[hi]:+.2f}]" if key.startswith("diff") else (
            f"{r[key]:.2f} [{r[lo]:.2f}, {r[hi]:.2f}] (n {int(r['n'])})"
        )  # fmt: skip

    lines = [
        "# Ablation: what limits the swap",
        "",
        f"Table 2's setting: every arm is the base policy fine-tuned as `{control}` is (same steps and rate), on "
        "its own episodes; success [Wilson 95%] on the hard objects and on the seen controls at the evaluation's "
        f"placements, and the paired difference from `{control}` [two-way cluster bootstrap 95% over placements and "
        "training seeds; t over training seeds], p: the sign-flip test over placements.",
        "",
        "| arm | what | hard objects | − control | seeds t | p | seen controls | − control | p |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    by = {(r["arm"], r["scope"]): r for _, r in table.iterrows()}
    for arm in dict.fromkeys(table["arm"]):
        h, s = by.get((arm, "hard objects")), by.get((arm, "seen controls"))
        seeds = (
            "n/a" if h is None or pd.isna(h["seed_ci_lo"]) else f"[{h['seed_ci_lo']:+.2f}, {h['seed_ci_hi']:+.2f}]"
        )
        lines.append(
            f"| {arm} | {labels.get(arm, '')} | {cell(h) if h is not None else 'n/a'} | "
            f"{cell(h, 'diff_vs_control', 'diff_ci_lo', 'diff_ci_hi') if h is not None else 'n/a'} | {seeds} | {_p(h)} | "
            f"{cell(s) if s is not None else 'n/a'} | "
            f"{cell(s, 'diff_vs_control', 'diff_ci_lo', 'diff_ci_hi') if s is not None else 'n/a'} | {_p(s)} |"
        )
    return "\n".join(lines) + "\n"
