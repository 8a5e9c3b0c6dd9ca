"""Which library targets fit which episode's grasp (rule ``compat``): every target planned against the episode
(``pose6daug.swap.plan``) and put through the swap's grasp checks (height, width, penetration, pads at grasp
onset, pose), with no rendering, for each perturbation seed.  A target *fits* when some seed passes them all; the
report says which scales it would need, and why each seed fails.  With grasp-aware perturbations
(``swap.perturbation: feasible``, the default), each seed's pose is drawn among the pair's feasible poses, which
the report records per pair (``feasible``, ``feasible_poses``); a pair with none is reported as such.

It costs a fraction of a second per (target, seed), so a user learns before any plate or swap runs that a library
is too wide for a gripper that closed to 4 cm, and the failure-driven pairing (``pose6daug.report.hard_objects``)
pairs a hard object only with episodes it fits.

    python -m pose6daug.swap.compat --episode results/episodes/ep000 --poses results/poses/ep000 \\
        --objects results/objects --targets '["can_1", ...]' --seeds '[0]' --params '{...}' \\
        --out results/compat/ep000.json
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

import numpy as np

from pose6daug.core import cli
from pose6daug.core.io_utils import atomic_write_text
from pose6daug.core.settings import SwapParams
from pose6daug.swap import feasible
from pose6daug.swap.grasp import rejected_by
from pose6daug.swap.plan import grasp_checks, load_pair, plan_target

log = logging.getLogger("pose6daug.swap.compat")


def target_fit(ep_dir, poses_dir, target_dir, seeds: list[int], params: SwapParams) -> dict:
    """One target against one episode: per seed the pose the swap would draw, the scales it would apply and the
    reasons it would reject, and whether any seed fits; with ``swap.perturbation: feasible``, the pair's feasible
    set (``feasible_poses``: the screened candidate cells that pass, ``[yaw_deg, flip, shift_m]``)."""
    pair = load_pair(ep_dir, poses_dir, target_dir, params, frames=False)
    per_seed = []
    for seed in seeds:
        plan = plan_target(ep_dir, poses_dir, target_dir, seed, params, pair=pair)
        reasons, checks = grasp_checks(plan, params)
        rec = plan.record
        per_seed.append(
            {
                "seed": int(seed),
                "fits": not reasons,
                "pose": {k: rec[k] for k in ("yaw_rad", "flip", "shift_m")},
                "scale_z": rec["scale_z"],
                "scale_xy": rec["scale_xy"],
                "target_width_m": rec["target_width_m"],
                "source_width_m": rec["source_width_m"],
                "penetration_max_m": float(checks["penetration"].max()),
                "pad_gap_max_m": max(checks["pad_gaps"]),
                "hand_penetration_max_m": checks["hand"]["max"] if checks["hand"] else None,
                "rejected_by": rejected_by(reasons),
                "reasons": reasons,
            }
        )
    out = {"fits": any(s["fits"] for s in per_seed), "seeds": per_seed}
    if pair.screened is not None:
        grid, candidates, _ = pair.screened
        out["feasible"] = feasible.summary(grid, candidates)
        out["feasible_poses"] = [
            [round(float(np.rad2deg(c["yaw_rad"])), 2), c["flip"], round(c["shift_m"], 4)]
            for c in candidates
            if c["feasible"]
        ]
    return out


def compat_report(ep_dir, poses_dir, objects_root, targets: list[str], seeds: list[int], params: SwapParams):
    ep_dir = Path(ep_dir)
    out = {t: target_fit(ep_dir, poses_dir, Path(objects_root) / t, seeds, params) for t in targets}
    return {
        "episode": ep_dir.name,
        "seeds": [int(s) for s in seeds],
        "fitting": sorted(t for t, r in out.items() if r["fits"]),
        "targets": out,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episode", required=True)
    ap.add_argument("--poses", required=True)
    ap.add_argument("--objects", required=True, help="the object library's folder")
    ap.add_argument("--targets", required=True, help="JSON list of library ids")
    ap.add_argument("--seeds", default="[0]", help="JSON list of perturbation seeds")
    ap.add_argument("--params", default="{}", help="swap parameters as JSON (config section swap)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    params = SwapParams.from_dict(json.loads(args.params))
    report = compat_report(
        args.episode, args.poses, args.objects, json.loads(args.targets), json.loads(args.seeds), params
    )
    atomic_write_text(Path(args.out), json.dumps(report, indent=1, sort_keys=True) + "\n")
    n = len(report["targets"])
    log.info("%s: %d of %d targets fit: %s", args.episode, len(report["fitting"]), n, report["fitting"])
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
