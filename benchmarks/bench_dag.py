"""How long Snakemake takes to plan augmentation runs of 10k, 100k and 1M augmented episodes, by job granularity.

Each size is a synthetic config of this workflow's shape (episodes, their poses and plates, a library of target
meshes, the swap of every episode x target x seed, one aggregate dataset; no baselines, quality or training),
dry-run in an empty working directory.  Printed per (size, ``swap.per_job``): jobs planned, dry-run wall time and
the peak memory of the Snakemake process.  Granularities: 1 (one job per episode, target and seed), the number of
seeds (one job per episode and target), and targets x seeds (one job per episode).  The 1M / per-seed case would
take about 30 minutes and 24 GB (1.7 ms and 24 KB per job measured at 100k): it is left out unless ``--all``.

    python benchmarks/bench_dag.py            # 10k, 100k, 1M at the feasible granularities
    python benchmarks/bench_dag.py --sizes 10k --all
"""

from __future__ import annotations

import argparse
import math
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parent.parent
SIZES = {"10k": (100, 10, 10), "100k": (1000, 10, 10), "1M": (1000, 100, 10)}  # episodes, targets, seeds
CATEGORIES = ["bottle", "can", "box", "jar", "cup", "fruit"]


def synthetic_config(n_eps: int, n_targets: int, n_seeds: int, per_job: int) -> dict:
    per_cat = math.ceil(n_targets / len(CATEGORIES)) + 1
    objects = [f"{c}_{k}" for k in range(per_cat) for c in CATEGORIES]
    return {
        "objects": {
            "robosuite_assets": [],
            "procedural": {"seed": 0, "categories": CATEGORIES, "per_category": per_cat, "ood_per_category": 0},
        },
        "swap": {"targets": objects[:n_targets], "seeds": list(range(n_seeds)), "per_job": per_job},
        "baselines": {"methods": []},
        "quality": {"enabled": False},
        "datasets": {"swap": ["pose6daug"]},
        "training": {"policies": {}},
        "episodes": {f"e{i:06d}": {"object": objects[i % len(objects)], "seed": i} for i in range(n_eps)},
    }


def dry_run(cfg: dict) -> tuple[int, float, float]:
    """(jobs, wall seconds, peak MB) of ``snakemake -n`` on ``cfg`` in a fresh folder."""
    with tempfile.TemporaryDirectory() as d:
        (Path(d) / "config.yaml").write_text(yaml.safe_dump(cfg))
        cmd = [sys.executable, "-c", PEAK, sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "-n",
               "--quiet", "rules", "--directory", d]  # fmt: skip
        t0 = time.perf_counter()
        out = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if out.returncode != 0:
            raise RuntimeError(f"dry run failed:\n{out.stderr[-3000:]}")
        text = out.stdout + out.stderr
        m = re.search(r"^total\s+(\d+)$", text, re.M)
        peak_kb = int(re.findall(r"^PEAK_KB (\d+)$", text, re.M)[-1])
        return (int(m.group(1)) if m else -1), wall, peak_kb / 1024


# A wrapper process per dry run, so that each run's peak memory (its child's ru_maxrss) is its own.
PEAK = (
    "import resource, subprocess, sys; r = subprocess.run(sys.argv[1:]).returncode; "
    "print('PEAK_KB', resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss); sys.exit(r)"
)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", nargs="+", default=list(SIZES), choices=list(SIZES))
    ap.add_argument("--all", action="store_true", help="also the 1M per-seed case (15 min, 20 GB)")
    args = ap.parse_args()
    print(f"{'augmented':>10} {'per_job':>8} {'granularity':>22} {'jobs':>8} {'dry run s':>10} {'peak MB':>8}")
    for size in args.sizes:
        n_eps, n_t, n_s = SIZES[size]
        for per_job, label in ((1, "episode x target x seed"), (n_s, "episode x target"), (n_t * n_s, "episode")):
            if size == "1M" and per_job == 1 and not args.all:
                print(f"{size:>10} {per_job:>8} {label:>22} {'skipped: ~30 min, ~24 GB (--all)':>28}")
                continue
            jobs, wall, peak = dry_run(synthetic_config(n_eps, n_t, n_s, per_job))
            print(f"{size:>10} {per_job:>8} {label:>22} {jobs:>8} {wall:>10.1f} {peak:>8.0f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
