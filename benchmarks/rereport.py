"""The report of a committed run, written again by the current report code from the run's own rows: every rollout
of ``benchmarks/results/<preset>/rollouts.csv`` goes back into a rollout table per (policy, training seed, object,
job seed), and ``python -m pose6daug.report`` runs on them with the preset's policies, primary comparisons and
ablation and the run's ``targets.json``, as rule ``report`` does.  No rollout is re-run: what changes is only what
the report computes from them (e.g. the placement-level tests), and ``rereport.json`` records the commit and tree
it was written from.

    python benchmarks/rereport.py --preset bench_hard --out benchmarks/results/bench_hard/rereport
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import pandas as pd

from pose6daug.core.io_utils import write_json
from pose6daug.plan import jobs
from pose6daug.plan.config import workflow_config

REPO = Path(__file__).resolve().parents[1]
KEEP = ["policies.md", "comparisons.csv", "table1_failure_episodes.csv", "table2_hard_objects.csv",
        "ablation.md", "ablation.csv"]  # fmt: skip


def _git(*args: str) -> str:
    return subprocess.run(["git", "-C", str(REPO), *args], capture_output=True, text=True, check=True).stdout


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--preset", required=True, help="a preset whose run is committed under benchmarks/results")
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    run = REPO / "benchmarks" / "results" / args.preset
    commit, dirty = _git("rev-parse", "HEAD").strip(), bool(_git("status", "--porcelain").strip())
    cfg = workflow_config({"preset": args.preset}, REPO, REPO / "workflow" / "presets")
    ev = cfg["evaluation"]
    df = pd.read_csv(run / "rollouts.csv")
    with tempfile.TemporaryDirectory() as tmp:
        paths = []
        for (pol, ts, obj, seed), g in df.groupby(["policy", "train_seed", "object_id", "seed"]):
            (p := Path(tmp) / "rollouts" / pol / str(ts) / obj / f"{seed}.parquet").parent.mkdir(
                parents=True, exist_ok=True
            )
            g.to_parquet(p, index=False)
            paths.append(str(p))
        cmd = [sys.executable, "-m", "pose6daug.report", "--rollouts", "-", "--base", ev["base_policy"],
               "--policies", json.dumps(jobs.policy_meta(cfg)), "--hard", str(run / "targets.json"),
               "--hard-threshold", str(ev["hard_threshold"]), "--primary", json.dumps(ev["primary_comparisons"]),
               "--ablation", json.dumps(ev["ablation"]), "--seen-controls", json.dumps(ev["seen_controls"]),
               "--out-dir", str(Path(tmp) / "report")]  # fmt: skip
        subprocess.run(cmd, input="\n".join(paths), text=True, check=True, capture_output=True)
        args.out.mkdir(parents=True, exist_ok=True)
        for name in KEEP:
            (args.out / name).write_text((Path(tmp) / "report" / name).read_text())
    write_json(
        args.out / "rereport.json",
        {"command": f"python benchmarks/rereport.py --preset {args.preset} --out {args.out}", "commit": commit,
         "dirty": dirty, "rollouts": len(df), "from": f"benchmarks/results/{args.preset}/rollouts.csv, targets.json",
         "files": KEEP},
    )  # fmt: skip
    print(f"{args.out}: {len(df)} rollouts re-reported at {commit[:7]}{' (dirty)' if dirty else ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
