"""What the swap's physics check says of a finished run's swaps: every swap episode that passed QC in a working
directory (``results/augmented`` and the ablation's ``results/ablation``), replayed open loop in MuJoCo with its
target in the source's place (``pose6daug.sim.replay``, as the check does). Prints per (method, episode, target)
how many valid swaps the replay carries into the cabinet, and the largest distance between where the target ends in
physics and where the swap put it; ``--out`` writes every row as JSON.

    python benchmarks/physics_check_replay.py --workdir bench_run --out benchmarks/results/bench/physics_check.json
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path


def swap_folders(results: Path):
    """(method, episode, target, seed, folder) of every swap episode with a ``qc.json`` that passed."""
    from pose6daug.core.io_utils import read_json

    roots = [("pose6daug", results / "augmented")]
    roots += [(d.name, d) for d in sorted((results / "ablation").glob("*")) if d.is_dir()]
    for method, root in roots:
        for qc in sorted(root.glob("*/*/*/qc.json")):
            if read_json(qc).get("pass"):
                ep, target, seed = qc.parent.relative_to(root).parts
                yield method, ep, target, int(seed), qc.parent


def main(argv=None) -> int:
    from pose6daug.core.contract import load_episode
    from pose6daug.core.io_utils import write_json
    from pose6daug.quality.simulator import physics_replay, target_env
    from pose6daug.sim.replay import replayable

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workdir", required=True, help="a working directory whose swaps have run")
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    results = Path(args.workdir).resolve() / "results"
    rows, sources = [], {}
    for method, ep, target, seed, folder in swap_folders(results):
        if ep not in sources:
            sources[ep] = replayable(
                results / "episodes" / ep, load_episode(results / "episodes" / ep, frames=False)
            )
        if not sources[ep]:
            continue
        a = load_episode(folder, frames=False)
        t0 = time.process_time()
        with tempfile.TemporaryDirectory() as tmp:
            env, _ = target_env(a, folder, results / "objects" / target, Path(tmp))
            rep = physics_replay(env, a)
            env.close()
        rows.append({"method": method, "episode": ep, "target": target, "seed": seed, **rep,
                     "cpu_seconds": time.process_time() - t0})  # fmt: skip
    by = defaultdict(list)
    for row in rows:
        by[(row["method"], row["episode"], row["target"])].append(row)
    print("| method | source | target | valid swaps | replay success | max final error (mm) |")
    print("|---|---|---|---|---|---|")
    for (method, ep, tgt), v in by.items():
        print(f"| {method} | {ep} | {tgt} | {len(v)} | {sum(x['success'] for x in v)} | "
              f"{1000 * max(x['final_position_error_m'] for x in v):.1f} |")  # fmt: skip
    if args.out:
        write_json(args.out, {"command": " ".join(sys.argv), "workdir": str(Path(args.workdir)), "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
