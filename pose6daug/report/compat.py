"""The compatibility table (rule ``compat_report``): every library target against every episode's grasp, from the
episodes' reports (``pose6daug.swap.compat``): whether it fits, the scales it would need, and the checks that
reject it.

    python -m pose6daug.report.compat --inputs results/compat/*.json --out-prefix results/report/compatibility
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import pandas as pd

from pose6daug.core import cli
from pose6daug.core.io_utils import atomic_write_text, read_json

log = logging.getLogger("pose6daug.report.compat")


def compat_rows(reports: list[dict]) -> pd.DataFrame:
    """One row per (episode, target, seed)."""
    rows = []
    for rep in reports:
        for target, r in rep["targets"].items():
            for s in r["seeds"]:
                rows.append(
                    {
                        "episode": rep["episode"],
                        "target": target,
                        "seed": s["seed"],
                        "fits": s["fits"],
                        "scale_z": s["scale_z"],
                        "scale_xy": s["scale_xy"],
                        "target_width_cm": 100 * s["target_width_m"],
                        "source_width_cm": 100 * s["source_width_m"],
                        "rejected_by": ", ".join(s["rejected_by"]) or "",
                    }
                )
    return pd.DataFrame(rows)


def write_report(reports: list[dict], out_prefix: Path) -> pd.DataFrame:
    df = compat_rows(reports)
    atomic_write_text(out_prefix.with_suffix(".csv"), df.to_csv(index=False))
    lines = ["# Which library targets fit which episode's grasp", ""]
    if df.empty:
        lines.append("No episode.")
    else:
        fit = df.groupby(["episode", "target"])["fits"].any().unstack("target")
        by_target = fit.sum(0)
        lines += [
            f"{int(fit.values.sum())} of {fit.size} (episode, target) pairs fit (a pair fits when some seed passes "
            "the swap's grasp checks: height, width, penetration, pads at grasp onset, pose; no rendering).",
            "",
            "| episode | source width cm | fitting targets | rejected (check: targets) |",
            "|---|---|---|---|",
        ]
        for ep, g in df.groupby("episode", sort=True):
            fits = sorted(t for t, ok in g.groupby("target")["fits"].any().items() if ok)
            rejected: dict[str, int] = {}
            for _, r in g[~g["fits"]].drop_duplicates("target").iterrows():
                for check in filter(None, r["rejected_by"].split(", ")):
                    rejected[check] = rejected.get(check, 0) + 1
            lines.append(
                f"| {ep} | {g['source_width_cm'].iloc[0]:.1f} | {len(fits)}: {', '.join(fits) or '-'} | "
                f"{', '.join(f'{k} {v}' for k, v in sorted(rejected.items())) or '-'} |"
            )
        lines += [
            "",
            "Targets that fit no episode: " + (", ".join(sorted(by_target[by_target == 0].index)) or "none"),
        ]
        lines += ["", "Scales per (episode, target, seed) are in the CSV beside this file."]
    atomic_write_text(out_prefix.with_suffix(".md"), "\n".join(lines) + "\n")
    return df


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--inputs", nargs="+", required=True, help="per-episode compatibility reports")
    ap.add_argument("--out-prefix", required=True, help="writes <prefix>.md and <prefix>.csv")
    args = ap.parse_args(argv)
    df = write_report([read_json(p) for p in args.inputs], Path(args.out_prefix))
    log.info("%d rows, %d fit", len(df), int(df["fits"].sum()) if len(df) else 0)
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
