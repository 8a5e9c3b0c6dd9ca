"""The augmentation-quality table by method (rule ``quality_report``): quality, yield and cost.

    python -m pose6daug.quality.report --inputs results/quality/*/*/*/*.json \
        --out-prefix results/report/augmentation_quality
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from pose6daug.core import cli
from pose6daug.core.io_utils import atomic_write_text, read_json
from pose6daug.core.methods import METHODS

log = logging.getLogger("pose6daug.quality.report")


# --- aggregate table -------------------------------------------------------------------------------------------
def _shared_cpu(rows: list[dict]) -> dict:
    """Per method: CPU seconds of the per-episode stages it depends on (poses; plates for the image methods),
    counted once per source episode."""
    once = {(r["method"], r["source_episode"]): r.get("shared_cpu_seconds") or 0.0 for r in rows}
    per_method: dict[str, float] = {}
    for (m, _), v in once.items():
        per_method[m] = per_method.get(m, 0.0) + v
    return per_method


def _mean(vals):
    vals = [v for v in vals if v is not None and np.isfinite(v)]
    return float(np.mean(vals)) if vals else None


def _view_psnr(camera: str, vals: list) -> str | None:
    """One camera's region PSNR for the by-view column: the mean of its finite values; "identical" where every
    frame measured is pixel for pixel the simulator's (infinite PSNR, which the means leave out)."""
    vals = [v for v in vals if v is not None]
    if not vals:
        return None
    mean = _mean(vals)
    return f"{camera} {_fmt(mean, 1)}" if mean is not None else f"{camera} identical"


def aggregate(rows: list[dict]) -> list[dict]:
    shared = _shared_cpu(rows)
    table = []
    groups = dict.fromkeys((r["method"], r.get("renderer"), r.get("fingers")) for r in rows)
    for m, renderer, fingers in sorted(groups, key=lambda g: (list(METHODS).index(g[0]), str(g[1]), str(g[2]))):
        rs = [r for r in rows if (r["method"], r.get("renderer"), r.get("fingers")) == (m, renderer, fingers)]
        ok = [r for r in rs if r["valid"]]
        by_view: dict[str, list] = {}
        finger_view: dict[str, list] = {}
        for r in ok:
            for c, v in r["fidelity"].items():
                by_view.setdefault(c, []).append(v.get("psnr_region_db"))
                finger_view.setdefault(c, []).append(v.get("psnr_fingers_db"))
        cpu = sum(r["method_cpu_seconds"] for r in rs)
        views = [v for r in ok for v in r["fidelity"].values()]
        replays = [r["physics_replay"] for r in ok if r.get("physics_replay")]
        rejected: dict[str, int] = {}
        for r in rs:
            for check in r.get("rejected_by") or []:
                rejected[check] = rejected.get(check, 0) + 1
        table.append(
            {
                "method": m,
                "description": METHODS[m].label,
                # the swap's renderer (mujoco, raycast); a baseline's frames are its own
                "renderer": renderer or ("simulator" if METHODS[m].simulated else "2D edit"),
                "fingers": fingers or "n/a",
                "attempted": len(rs),
                "valid": len(ok),
                "yield": len(ok) / len(rs),
                "rejected_by": ", ".join(f"{k} {v}" for k, v in sorted(rejected.items())) or "none",
                "cpu_s_per_valid": cpu / len(ok) if ok else None,
                "cpu_s_per_valid_incl_shared": (cpu + shared.get(m, 0.0)) / len(ok) if ok else None,
                "mask_iou": _mean([v["iou"] for v in views]),
                "psnr_region_db": _mean([v["psnr_region_db"] for v in views]),
                "psnr_region_db_by_view": ", ".join(filter(None, (_view_psnr(c, v) for c, v in by_view.items())))
                or None,
                "psnr_target_db": _mean([v.get("psnr_target_db") for v in views]),
                "psnr_fingers_db_by_view": ", ".join(
                    filter(None, (_view_psnr(c, v) for c, v in finger_view.items()))
                )
                or None,
                "psnr_plate_db": _mean([v.get("psnr_plate_db") for v in views]),
                "psnr_frame_db": _mean([v["psnr_frame_db"] for v in views]),
                "ssim_region": _mean([v["ssim_region"] for v in views]),
                "ssim_frame": _mean([v["ssim_frame"] for v in views]),
                "cross_view_px": _mean([r["cross_view_px"].get("augmented", {}).get("mean") for r in ok]),
                "cross_view_px_simulator": _mean(
                    [r["cross_view_px"].get("simulator", {}).get("mean") for r in ok]
                ),
                "temporal_abs_error": _mean([v["temporal_change"]["abs_error"] for v in views]),
                "penetration_max_mm": _mean(
                    [1000 * r["penetration_m"]["max"] for r in ok if r.get("penetration_m")]
                ),
                "replay_success": _mean([float(p["success"]) for p in replays]),
                "by_construction": METHODS[m].simulated,
            }
        )
    return table


def _fmt(v, nd=2):
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.{nd}f}"
    return str(v)


def write_report(rows: list[dict], out_prefix: Path) -> list[dict]:
    table = aggregate(rows)
    df = pd.DataFrame(table)
    atomic_write_text(out_prefix.with_suffix(".csv"), df.to_csv(index=False))
    cols = [
        ("description", "method"),
        ("renderer", "renderer"),
        ("fingers", "fingers"),
        ("valid", "valid"),
        ("attempted", "attempted"),
        ("yield", "yield"),
        ("rejected_by", "rejected by (check: episodes)"),
        ("cpu_s_per_valid", "CPU s / valid"),
        ("cpu_s_per_valid_incl_shared", "CPU s / valid (incl. shared)"),
        ("mask_iou", "mask IoU"),
        ("psnr_region_db", "PSNR region dB"),
        ("psnr_region_db_by_view", "PSNR region dB by view"),
        ("psnr_target_db", "PSNR target dB"),
        ("psnr_fingers_db_by_view", "PSNR fingers dB by view"),
        ("psnr_plate_db", "PSNR plate dB"),
        ("psnr_frame_db", "PSNR frame dB"),
        ("ssim_region", "SSIM region"),
        ("ssim_frame", "SSIM frame"),
        ("cross_view_px", "cross-view px"),
        ("cross_view_px_simulator", "cross-view px (simulator)"),
        ("temporal_abs_error", "temporal error"),
        ("penetration_max_mm", "penetration mm"),
        ("replay_success", "replay success"),
    ]
    lines = [
        "# Augmentation quality by method",
        "",
        "| " + " | ".join(h for _, h in cols) + " |",
        "|" + "---|" * len(cols),
    ]
    for r in table:
        cells = []
        for k, _ in cols:
            v = r[k]
            if (
                r["by_construction"]
                and r["valid"]
                and k in ("mask_iou", "ssim_region", "ssim_frame", "replay_success")
            ):
                cells.append(f"{_fmt(v)} (by construction)")
            elif r["by_construction"] and r["valid"] and k.startswith("psnr_"):
                cells.append("inf (by construction)")
            else:
                cells.append(_fmt(v))
        lines.append("| " + " | ".join(cells) + " |")
    lines += [
        "",
        "Fidelity (mask IoU, PSNR, SSIM) is measured against MuJoCo's render of the same scene with the target at",
        "the episode's target pose and the robot at the recorded state; MimicGen-style episodes *are* such renders",
        "(identical by construction) and were executed in physics (replay success by construction).  Cross-view:",
        "reprojection error (px) in the wrist view of the object centre triangulated from the two exocentric masks;",
        "the simulator column is the floor of the measure.  Temporal error: mean |change_augmented - change_sim| of",
        "frame-to-frame change inside the object region (grey levels).  Penetration: deepest finger-pad point inside",
        "the target mesh (a 2D edit has no 3D object: n/a).  CPU s / valid: the method's own jobs over valid",
        "episodes; incl. shared adds the per-episode stages it needs (poses; plates for the image methods).",
        "Rejected by: how many episodes each QC check rejected (an episode may fail several): the swap's height and",
        "width (grasp compatibility), penetration, pads (a pad far from the target at grasp onset), pose (kinematic",
        "against recorded pose), plate (target pixels hidden by the plate), labels (the source's labels against its",
        "projection, per frame) and depth (invalid written depth); physics (a swap whose recorded actions, replayed",
        "with the target, leave it out of the cabinet; a MimicGen-style attempt that fails in physics).  The region is",
        "the source object's, the augmented and the simulated target's pixels; PSNR target: where both show the",
        "target; PSNR plate: where neither does (the plate shows); by view: the region's PSNR per camera.  A PSNR's",
        "mean leaves out pixel-identical measurements (infinite PSNR); by view, a camera identical in every one reads",
        "\"identical\".  Renderer: what drew the swap's target (mujoco: MuJoCo in the episode's model; raycast:",
        "open3d's ray caster).",
        f"The per-view 2D editing baseline stands in for VACE (a GPU video-editing model); {len(rows)} episodes.",
    ]
    lines += scales_table(rows)
    atomic_write_text(out_prefix.with_suffix(".md"), "\n".join(lines) + "\n")
    return table


def _span(values) -> str:
    return f"{min(values):.2f}-{max(values):.2f}" if values else "n/a"


def scales_table(rows: list[dict]) -> list[str]:
    """The scales each (method, source episode, target) pair's episodes were given (``augment.json``): the
    reshaping a policy sees, and how many passed."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        if r.get("scales"):
            target = Path(r["episode"]).parent.name
            groups.setdefault((r["method"], Path(str(r.get("source_episode", ""))).name, target), []).append(r)
    if not groups:
        return []
    out = ["", "## Scales per pair", "", "| method | episode | target | episodes | valid | vertical scale | width scale |",
           "|---|---|---|---|---|---|---|"]  # fmt: skip
    for (m, ep, tgt), rs in sorted(groups.items()):
        z = [r["scales"]["scale_z"] for r in rs if "scale_z" in r["scales"]]
        xy = [r["scales"]["scale_xy"] for r in rs if "scale_xy" in r["scales"]]
        out.append(
            f"| {m} | {ep} | {tgt} | {len(rs)} | {sum(r['valid'] for r in rs)} | {_span(z)} | {_span(xy)} |"
        )
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--inputs", nargs="+", required=True, help="per-episode quality files")
    ap.add_argument("--out-prefix", required=True, help="writes <prefix>.md and <prefix>.csv")
    args = ap.parse_args(argv)
    for row in write_report([read_json(p) for p in args.inputs], Path(args.out_prefix)):
        log.info("%s", row)
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
