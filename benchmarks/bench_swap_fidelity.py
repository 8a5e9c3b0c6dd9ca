"""The swap's fidelity to MuJoCo's render, per view, on a finished run's pairs: each (episode, target) swapped again
with the current code (seed 0, the run's swap settings) into a scratch folder and measured by the quality stage
(region PSNR against the simulator's render of the same scene).  Prints one JSON object: pair -> view -> dB.

    python benchmarks/bench_swap_fidelity.py --run . --pairs ep000/can_1 ep001/can_1 ep004/jar_3 --out /tmp/fid
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path


def main(argv=None) -> int:
    from pose6daug.core.settings import QualityParams, SwapParams
    from pose6daug.plan import jobs
    from pose6daug.plan.config import load_config
    from pose6daug.quality.evaluate import evaluate
    from pose6daug.swap.augment import augment_episode

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", default=".", help="a run's working directory (its config.yaml and results/)")
    ap.add_argument("--pairs", nargs="+", required=True, help="episode/target")
    ap.add_argument("--out", required=True, help="a scratch folder for the swaps")
    ap.add_argument("--renderer", choices=("mujoco", "raycast"), help="default: the run's swap.renderer")
    ap.add_argument("--no-shadows", action="store_true", help="mujoco: without differential shadows")
    args = ap.parse_args(argv)
    run = Path(args.run)
    cfg = load_config(run / "config.yaml")
    swap, quality = SwapParams.from_dict(jobs.swap_params(cfg)), QualityParams.from_dict(jobs.quality_params(cfg))
    if args.renderer:
        swap = dataclasses.replace(swap, renderer=args.renderer)
    if args.no_shadows:
        swap = dataclasses.replace(swap, shadows=False)
    res = run / "results"
    out = {}
    for pair in args.pairs:
        ep, tgt = pair.split("/")
        d = Path(args.out) / ep / tgt
        augment_episode(res / "episodes" / ep, res / "poses" / ep, res / "plates" / ep, res / "objects" / tgt, 0,
                        swap, d)  # fmt: skip
        r = evaluate(d, res / "episodes" / ep, res / "objects" / tgt, "pose6daug", quality)
        out[pair] = {c: round(v["psnr_region_db"], 2) for c, v in r["fidelity"].items()}
        out[pair]["cpu_s"] = round(json.loads((d / "augment.json").read_text())["cpu_seconds"], 2)
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
