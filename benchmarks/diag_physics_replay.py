"""Diagnostic: do the bench's swaps for its hard pairs hold up in physics?

For each (source episode, target, seed) pair of the bench preset's failure-driven choice (its hard objects can_1,
cup_1, can_3, jar_3 with the source episode of their category) and two seen-object controls, the swap is made with
the bench's settings, then the source's actions are replayed open loop in MuJoCo with the swapped (rescaled)
target inserted at its initial pose (``pose6daug.quality.simulator.physics_replay``).  Prints, per pair, how many
swaps pass the swap's checks, how many replays succeed (the task's success rule), and the largest distance between
where the target ends in physics and where the swap put it.

    python benchmarks/diag_physics_replay.py --workdir diag --seeds 8 --out benchmarks/results/bench_earlier/physics_replay.json

The episodes, poses, plates and objects come from ``snakemake --config preset=bench`` in ``--workdir``.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PAIRS = [("ep000", "can_1"), ("ep003", "cup_1"), ("ep000", "can_3"), ("ep004", "jar_3"), ("ep000", "rs_can"),
         ("ep003", "cup_0")]  # fmt: skip


def main(argv=None) -> int:
    from pose6daug.core.contract import load_episode
    from pose6daug.core.io_utils import read_json, write_json
    from pose6daug.core.settings import SwapParams
    from pose6daug.plan import jobs
    from pose6daug.plan.config import workflow_config
    from pose6daug.quality.simulator import physics_replay, target_env
    from pose6daug.swap.augment import augment_episode

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    wd = Path(args.workdir).resolve()
    wd.mkdir(parents=True, exist_ok=True)
    targets = [f"results/{s}/{e}" for e in sorted({e for e, _ in PAIRS}) for s in ("poses", "plates")]
    targets += sorted({f"results/objects/{t}" for _, t in PAIRS})
    cmd = ["snakemake", "-s", str(REPO / "Snakefile"), "--directory", str(wd), "--cores", "2", "--config",
           "preset=bench", "--", *targets]  # fmt: skip
    subprocess.run(cmd, check=True, capture_output=True)
    cfg = workflow_config({"preset": "bench"}, wd, REPO / "workflow" / "presets")
    params = SwapParams.from_dict(jobs.swap_params(cfg))
    r, rows = wd / "results", []
    for ep, tgt in PAIRS:
        for seed in range(args.seeds):
            out = r / "diag" / ep / tgt / str(seed)
            if not (out / "qc.json").exists():
                augment_episode(r / "episodes" / ep, r / "poses" / ep, r / "plates" / ep, r / "objects" / tgt, seed,
                                params, out)  # fmt: skip
            qc, aug = read_json(out / "qc.json"), read_json(out / "augment.json")
            a = load_episode(out, frames=False)
            with tempfile.TemporaryDirectory() as tmp:
                env, _ = target_env(a, out, r / "objects" / tgt, Path(tmp))
                rep = physics_replay(env, a)
                env.close()
            p = aug["perturbation"]
            rows.append({"episode": ep, "target": tgt, "seed": seed, "pass": qc["pass"], "replay": rep["success"],
                         "final_error_m": rep["final_position_error_m"], "scale_z": p["scale_z"],
                         "scale_xy": p["scale_xy"]})  # fmt: skip
    by = defaultdict(list)
    for row in rows:
        by[(row["episode"], row["target"])].append(row)
    print("| source | target | swaps | pass | replay success | max final error (mm) | scale z | scale xy |")
    print("|---|---|---|---|---|---|---|---|")
    for (ep, tgt), v in by.items():
        print(f"| {ep} | {tgt} | {len(v)} | {sum(x['pass'] for x in v)} | {sum(x['replay'] for x in v)} | "
              f"{1000 * max(x['final_error_m'] for x in v):.1f} | {v[0]['scale_z']:.2f} | {v[0]['scale_xy']:.2f} |")  # fmt: skip
    if args.out:
        write_json(args.out, {"command": " ".join(sys.argv), "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
