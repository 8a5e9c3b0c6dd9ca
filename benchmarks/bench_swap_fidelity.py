"""The swap's fidelity to MuJoCo's render, per renderer, finger mode and view, on a finished run's pairs: each
(episode, target) swapped again with the current code (seed 0, the run's swap settings, ``swap.renderer`` set to each
of ``--renderers`` and ``swap.fingers`` to each of ``--fingers``) into a scratch folder and measured by the quality
stage (region PSNR against the simulator's render of the same scene, whose fingers are where the physics replay
closed them on the target; the target's, the plate's and the fingers' pixels apart), with how far the finger joints
the frames show are from the replay's (``replay_error_mm``).  Prints one JSON object and, with ``--out``, writes it
with the commit it was measured at.

    python benchmarks/bench_swap_fidelity.py --run . --pairs ep000/can_1 ep004/jar_3 --renderers mujoco raycast \\
        --out benchmarks/results/swap_fidelity.json
    python benchmarks/bench_swap_fidelity.py --run . --pairs ep000/cup_1 --renderers mujoco \\
        --fingers retarget recorded --out benchmarks/results/fingers.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
from _record import emit, provenance


def summary(rows: dict) -> dict:
    """Over every (pair, view): the mean of the finite region PSNRs, the views whose region is identical to the
    simulator's (inf), the lowest, and the mean CPU seconds of a swap."""
    region = [v for row in rows.values() for v in row["psnr_region_db"].values() if v is not None]
    finite = [v for v in region if np.isfinite(v)]
    return {
        "mean_region_db_finite": round(float(np.mean(finite)), 2) if finite else None,
        "identical_views": len(region) - len(finite),
        "min_region_db": round(float(np.min(region)), 2) if region else None,
        "mean_cpu_s": round(float(np.mean([row["cpu_s"] for row in rows.values()])), 2),
    }


def main(argv=None) -> int:
    from pose6daug.core.settings import QualityParams, SwapParams
    from pose6daug.plan import jobs
    from pose6daug.plan.config import load_config
    from pose6daug.quality.evaluate import evaluate
    from pose6daug.swap.augment import augment_episode

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", default=".", help="a run's working directory (its config.yaml and results/)")
    ap.add_argument("--pairs", nargs="+", help="episode/target (default: the run's hard pairs and swap pairs)")
    ap.add_argument("--renderers", nargs="+", default=["mujoco", "raycast"], choices=("mujoco", "raycast"))
    ap.add_argument("--fingers", nargs="+", default=["retarget"], choices=("retarget", "recorded"))
    ap.add_argument("--scratch", default="/tmp/swap_fidelity", help="a scratch folder for the swaps")
    ap.add_argument("--out", help="write the JSON here")
    args = ap.parse_args(argv)
    run = Path(args.run).resolve()
    cfg = load_config(run / "config.yaml")
    base, quality = SwapParams.from_dict(jobs.swap_params(cfg)), QualityParams.from_dict(jobs.quality_params(cfg))
    res = run / "results"
    pairs = args.pairs
    if not pairs:
        hard = json.loads((res / "hard" / "targets.json").read_text())["pairs"]
        fixed = [f"{e}/{t}" for e in jobs.swap_episodes(cfg) for t in cfg["swap"]["targets"]]
        pairs = list(dict.fromkeys(fixed + [f"{p['episode']}/{p['target']}" for p in hard]))
    out = {"pairs": pairs, "renderers": {}}
    for r, fingers in ((r, f) for r in args.renderers for f in args.fingers):
        swap, rows = dataclasses.replace(base, renderer=r, fingers=fingers), {}
        key = r if args.fingers == ["retarget"] else f"{r}, fingers {fingers}"
        for pair in pairs:
            ep, tgt = pair.split("/")
            d = Path(args.scratch) / r / fingers / ep / tgt
            made = augment_episode(res / "episodes" / ep, res / "poses" / ep, res / "plates" / ep,
                                   res / "objects" / tgt, 0, swap, d)  # fmt: skip
            q = evaluate(d, res / "episodes" / ep, res / "objects" / tgt, "pose6daug", quality)
            rows[pair] = {
                "valid": q["valid"],
                "rejected_by": q.get("rejected_by"),
                "cpu_s": round(made["augment"]["cpu_seconds"], 2),
                "fingers": {k: made["qc"]["fingers"].get(k) for k in ("mode", "note", "opening_held_m",
                                                                      "recorded_opening_held_m", "replay_error_mm")},
                **{k: {c: (None if v.get(k) is None else round(v[k], 2)) for c, v in q.get("fidelity", {}).items()}
                   for k in ("psnr_region_db", "psnr_target_db", "psnr_plate_db", "psnr_fingers_db")},
            }  # fmt: skip
        out["renderers"][key] = {"pairs": rows, **summary(rows)}
    out["run"] = provenance(run)
    emit(out, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
