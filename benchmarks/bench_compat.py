"""Coverage of the swap's grasp checks: how many (episode, library target) pairs of a finished run fit, under each
``swap.fingers`` mode (retargeted fingers and the recorded ones), with the run's other swap settings and seed 0 (a
feasible draw fits at every seed or at none), and what rejects the rest.  Each pair goes through the compatibility
check the rule ``compat`` runs (``pose6daug.swap.compat.compat_report``).  Prints one JSON object and, with
``--out``, writes it with the commit it was measured at.

    taskset -c 0 python benchmarks/bench_compat.py --run . --fingers retarget recorded \\
        --out benchmarks/results/default/compat_fingers.json
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import sys
import time
from pathlib import Path

from _record import emit, provenance


def coverage(reports: list[dict]) -> dict:
    """The pairs that fit, what rejects the others (a pair counts once for each check its seed-0 plan fails), and
    per target the episodes it fits."""
    per_target = collections.Counter()
    rejected = collections.Counter()
    pairs = 0
    for rep in reports:
        for target, r in rep["targets"].items():
            pairs += 1
            per_target[target] += r["fits"]
            if not r["fits"]:
                rejected.update(r["seeds"][0]["rejected_by"])
    return {
        "fit": sum(per_target.values()),
        "pairs": pairs,
        "rejected_by": dict(sorted(rejected.items())),
        "targets_fitting_no_episode": sorted(t for t, n in per_target.items() if not n),
        "episodes_per_target": dict(sorted(per_target.items())),
    }


def main(argv=None) -> int:
    from pose6daug.core.settings import SwapParams
    from pose6daug.plan import jobs
    from pose6daug.plan.config import load_config
    from pose6daug.swap.compat import compat_report

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", default=".", help="a run's working directory (its config.yaml and results/)")
    ap.add_argument("--fingers", nargs="+", default=["retarget", "recorded"], choices=("retarget", "recorded"))
    ap.add_argument("--out", help="write the JSON here")
    args = ap.parse_args(argv)
    run = Path(args.run).resolve()
    res = run / "results"
    base = SwapParams.from_dict(jobs.swap_params(load_config(run / "config.yaml")))
    episodes = sorted(p.name for p in (res / "poses").iterdir() if (res / "episodes" / p.name).is_dir())
    targets = sorted(json.loads((res / "objects" / "library.json").read_text()))
    out = {"episodes": len(episodes), "targets": len(targets), "modes": {}}
    for mode in args.fingers:
        params, t0 = dataclasses.replace(base, fingers=mode), time.process_time()
        reports = [compat_report(res / "episodes" / e, res / "poses" / e, res / "objects", targets, [0], params)
                   for e in episodes]  # fmt: skip
        out["modes"][mode] = coverage(reports) | {"cpu_s_per_pair": (time.process_time() - t0) / (
            len(episodes) * len(targets))}  # fmt: skip
    out["run"] = provenance(run)
    emit(out, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
