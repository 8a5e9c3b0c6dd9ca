"""Quality of augmented episodes, for every method (rules ``quality`` and ``quality_report``).

Per augmented episode (``python -m pose6daug.quality episode ...``), written to one JSON file:

* **fidelity** against the simulator: the scene re-rendered by MuJoCo with the target at the episode's target pose
  (``T_world_obj`` of its trajectory, the mesh of its ``object_mesh.glb``) and the robot at the recorded state;
  target-mask IoU per view, PSNR and SSIM over the edited region (source object, augmented object and simulated
  object) and over the whole frame.  MimicGen-style episodes are simulator renders: identical by construction.
* **cross-view consistency**: the object's centre triangulated from the mask centroids of the two static
  (exocentric) views, reprojected into the moving (wrist) view, against the mask centroid there (pixels); the same
  for the simulator's render gives the floor of the measure (centroids of partly occluded masks are not centres).
* **temporal consistency**: the frame-to-frame change inside the object region, augmented against simulated.
* **physical plausibility**: gripper-object penetration over the trajectory (finger pads against the target mesh)
  and a physics replay: the target inserted at the episode's initial pose, the source actions replayed open loop;
  does the task still succeed?  (True by construction for MimicGen-style episodes, which were executed in physics.)
* **cost**: the CPU seconds the method spent on this episode, and whether it is valid (kept for training).

Metrics are computed on every ``frame_stride``-th frame (1: all).  ``python -m pose6daug.quality report`` turns the
per-episode files into ``augmentation_quality.{md,csv}`` by method.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pose6daug.render import LABEL_OBJECT

log = logging.getLogger("pose6daug.quality")

METHODS = {
    "pose6daug": "Pose6DAug (3D swap)",
    "mimicgen": "MimicGen-style (simulated)",
    "edit2d": "per-view 2D editing (stands in for VACE)",
}


@dataclass
class QualityParams:
    frame_stride: int = 4
    min_mask_px: int = 10
    physics_replay: bool = True


# --- metrics ---------------------------------------------------------------------------------------------------
def iou(a: np.ndarray, b: np.ndarray) -> float | None:
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else None


def psnr(a: np.ndarray, b: np.ndarray, region: np.ndarray | None = None) -> float | None:
    """PSNR (dB) of uint8 images over a pixel region (all pixels when ``None``); ``None`` for an empty region,
    ``inf`` for identical pixels."""
    d = (a.astype(np.float64) - b.astype(np.float64)) ** 2
    if region is not None:
        if not region.any():
            return None
        d = d[region]
    mse = float(d.mean())
    return float("inf") if mse == 0 else float(10 * np.log10(255.0**2 / mse))


def ssim_map(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    from skimage.metrics import structural_similarity

    _, m = structural_similarity(a, b, channel_axis=2, data_range=255, full=True)
    return m.mean(axis=2)


def mask_centroid(mask: np.ndarray, min_px: int) -> np.ndarray | None:
    v, u = np.nonzero(mask)
    return np.array([u.mean(), v.mean()]) if len(u) >= min_px else None


def triangulate(Ps: list[np.ndarray], uvs: list[np.ndarray]) -> np.ndarray:
    """Least-squares (DLT) point from two or more 3x4 projection matrices and pixel observations."""
    rows = []
    for P, (u, v) in zip(Ps, uvs):
        rows += [u * P[2] - P[0], v * P[2] - P[1]]
    _, _, vt = np.linalg.svd(np.asarray(rows))
    X = vt[-1]
    return X[:3] / X[3]


def cross_view_errors(masks: dict, K: dict, T_cw: dict, static: list[str], moving: str, frames, min_px: int):
    """Per frame: pixel distance in ``moving`` between the centre triangulated from ``static`` views' mask
    centroids and the mask centroid in ``moving`` (NaN where a mask is too small)."""
    out = np.full(len(frames), np.nan)
    for i, t in enumerate(frames):
        uvs = [mask_centroid(masks[c][i], min_px) for c in static]
        uv_m = mask_centroid(masks[moving][i], min_px)
        if uv_m is None or any(u is None for u in uvs):
            continue
        Ps = [K[c] @ T_cw[c][t][:3] for c in static]
        X = triangulate(Ps, uvs)
        p = K[moving] @ (T_cw[moving][t][:3, :3] @ X + T_cw[moving][t][:3, 3])
        if p[2] <= 0:
            continue
        out[i] = float(np.linalg.norm(p[:2] / p[2] - uv_m))
    return out


def static_and_moving(T_cw: dict) -> tuple[list[str], str | None]:
    static = [c for c, T in T_cw.items() if np.allclose(T, T[0], atol=1e-9)]
    moving = [c for c in T_cw if c not in static]
    return static, (moving[0] if moving else None)


def temporal_changes(rgb_a, rgb_b, mask_a, mask_b) -> tuple[np.ndarray, np.ndarray]:
    """Mean absolute change (grey levels) between consecutive sampled frames inside the object region (union of
    both methods' masks at both times), for ``a`` and ``b``."""
    ca, cb = [], []
    for i in range(len(rgb_a) - 1):
        region = mask_a[i] | mask_a[i + 1] | mask_b[i] | mask_b[i + 1]
        if not region.any():
            continue
        ca.append(np.abs(rgb_a[i + 1].astype(float) - rgb_a[i].astype(float))[region].mean())
        cb.append(np.abs(rgb_b[i + 1].astype(float) - rgb_b[i].astype(float))[region].mean())
    return np.asarray(ca), np.asarray(cb)


# --- simulator reference and replay ----------------------------------------------------------------------------
def target_env(ep, ep_dir: Path, target_dir: Path, workdir: Path):
    """A Counter-to-Cabinet env (the episode's scene) whose object is the episode's ``object_mesh.glb`` (the
    target as rendered)."""
    from pose6daug.objects import load_object
    from pose6daug.objects.library import entry_from_mesh, load_mesh_file
    from pose6daug.scene import SceneParams, make_env

    mesh = load_mesh_file(ep_dir / "object_mesh.glb")
    base = load_object(target_dir)
    entry_from_mesh(mesh, base, "quality_target", workdir / "target")
    env = make_env(workdir / "target", seed=0, horizon=10**6, scene=SceneParams.from_config(ep.meta.get("scene")))
    env.reset()
    return env, mesh


def simulator_reference(env, ep, frames):
    """MuJoCo renders (rgb, depth, seg per camera) of the episode's recorded states with the target moved to the
    episode's ``T_world_obj`` at each of ``frames``."""
    from pose6daug.render import MultiCameraRenderer
    from pose6daug.scene import CAMERAS

    states = ep.vectors("sim_state")
    T_obj = ep.matrices("T_world_obj")
    H, W = ep.meta["image_size"]
    model, data = env.sim.model._model, env.sim.data._data
    cams = {c: ep.meta.get("mujoco_cameras", CAMERAS)[c] for c in ep.cameras}
    out = {c: ([], [], []) for c in cams}
    with MultiCameraRenderer(model, cams, W, H) as r:
        for t in frames:
            env.sim.set_state_from_flattened(states[t])
            env.set_object_pose(T_obj[t])
            res = r.render(data)
            for c in cams:
                for lst, arr in zip(out[c], res[c]):
                    lst.append(arr)
    return {c: tuple(np.stack(x) for x in out[c]) for c in cams}


def physics_replay(env, ep) -> dict:
    """Insert the target at the episode's initial pose, replay the recorded actions open loop."""
    states = ep.vectors("sim_state")
    actions = ep.vectors("action")
    T_obj = ep.matrices("T_world_obj")
    env.sim.set_state_from_flattened(states[0])
    env.set_object_pose(T_obj[0])
    for a in actions:
        env.step(a)
    final = env.T_world_obj()
    return {
        "success": bool(env._check_success()),
        "object_in_cabinet": bool(env.object_in_cabinet()),
        "final_position_error_m": float(np.linalg.norm(final[:3, 3] - T_obj[-1][:3, 3])),
    }


def _summary(x) -> dict:
    x = np.asarray([v for v in np.ravel(x) if v is not None and np.isfinite(v)], float)
    if len(x) == 0:
        return {"mean": None, "median": None, "n": 0}
    return {"mean": float(x.mean()), "median": float(np.median(x)), "n": int(len(x))}


def _method_cost(aug_dir: Path, method: str) -> tuple[bool, float]:
    """(valid, CPU seconds the method spent on this episode or attempt)."""
    from pose6daug.io_utils import read_json

    if method == "mimicgen":
        rec = read_json(aug_dir / "attempt.json")
        return bool(rec["valid"]), float(rec["cpu_seconds"]["total"])
    qc = read_json(aug_dir / "qc.json")
    rec = read_json(aug_dir / "augment.json")
    return bool(qc["pass"]), float(rec["cpu_seconds"])


def evaluate(aug_dir, source_dir, target_dir, method: str, params: QualityParams) -> dict:
    from pose6daug.augment import pad_points, penetration_depths
    from pose6daug.episode_io import load_episode

    if method not in METHODS:
        raise ValueError(f"method must be one of {sorted(METHODS)}. Got {method!r}")
    aug_dir, source_dir, target_dir = Path(aug_dir), Path(source_dir), Path(target_dir)
    t0 = time.process_time()
    valid, cost = _method_cost(aug_dir, method)
    result = {"method": method, "episode": str(aug_dir), "valid": valid, "method_cpu_seconds": cost}
    if not valid:
        return result
    ep = load_episode(aug_dir)
    frames = np.arange(0, ep.n_frames, params.frame_stride)
    static, moving = static_and_moving(ep.T_cam_world)
    with tempfile.TemporaryDirectory() as tmp:
        env, mesh = target_env(ep, aug_dir, target_dir, Path(tmp))
        if method == "mimicgen":
            ref = {c: (ep.frames[c].rgb[frames], None, ep.frames[c].seg[frames]) for c in ep.cameras}
        else:
            ref = simulator_reference(env, ep, frames)
        if method == "edit2d":
            pen = None  # no 3D object
        else:
            pen = penetration_depths(
                pad_points(env, ep.vectors("sim_state")),
                ep.matrices("T_world_obj"),
                np.asarray(mesh.vertices),
                np.asarray(mesh.faces),
                np.arange(ep.n_frames),
            )
        if method == "mimicgen" or not params.physics_replay:
            replay = {"success": True, "by_construction": True} if method == "mimicgen" else None
        else:
            replay = physics_replay(env, ep)
        env.close()

    per_view = {}
    masks_aug, masks_ref = {}, {}
    for c in ep.cameras:
        rgb = ep.frames[c].rgb[frames]
        m_aug = ep.frames[c].seg[frames] == LABEL_OBJECT
        ref_rgb, _, ref_seg = ref[c]
        m_ref = ref_seg == LABEL_OBJECT
        src_seg = None
        if method != "mimicgen":
            with np.load(source_dir / "frames" / f"{c}.npz") as z:
                src_seg = z["seg"][frames]
        region = m_aug | m_ref | (src_seg == LABEL_OBJECT if src_seg is not None else False)
        masks_aug[c], masks_ref[c] = m_aug, m_ref
        ious = [iou(a, b) for a, b in zip(m_aug, m_ref)]
        if method == "mimicgen":
            view = {
                "iou": 1.0,
                "psnr_frame_db": None,
                "psnr_region_db": None,
                "ssim_frame": 1.0,
                "ssim_region": 1.0,
                "by_construction": True,
            }
        else:
            ssim = [ssim_map(a, b) for a, b in zip(rgb, ref_rgb)]
            total_union = np.logical_or(m_aug, m_ref).sum()
            view = {
                "iou": float(np.logical_and(m_aug, m_ref).sum() / total_union) if total_union else None,
                "iou_per_frame": _summary(ious),
                "psnr_frame_db": psnr(rgb, ref_rgb),
                "psnr_region_db": psnr(rgb, ref_rgb, region),
                "ssim_frame": float(np.mean(ssim)),
                "ssim_region": float(np.mean(np.stack(ssim)[region])) if region.any() else None,
            }
        ca, cb = temporal_changes(rgb, ref_rgb, m_aug, m_ref)
        view["temporal_change"] = {
            "augmented": float(ca.mean()) if len(ca) else None,
            "simulator": float(cb.mean()) if len(cb) else None,
            "abs_error": float(np.abs(ca - cb).mean()) if len(ca) else None,
        }
        per_view[c] = view
    cross = {}
    if moving is not None and len(static) >= 2:
        for name, masks in (("augmented", masks_aug), ("simulator", masks_ref)):
            e = cross_view_errors(masks, ep.K, ep.T_cam_world, static[:2], moving, frames, params.min_mask_px)
            cross[name] = _summary(e)
        cross["views"] = {"static": static[:2], "moving": moving}
    result.update(
        {
            "frame_stride": params.frame_stride,
            "n_frames_evaluated": int(len(frames)),
            "fidelity": per_view,
            "cross_view_px": cross,
            "penetration_m": None if pen is None else {"max": float(pen.max()), "mean": float(pen.mean())},
            "physics_replay": replay,
            "quality_cpu_seconds": time.process_time() - t0,
        }
    )
    return result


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


def aggregate(rows: list[dict]) -> list[dict]:
    shared = _shared_cpu(rows)
    table = []
    for m in METHODS:
        rs = [r for r in rows if r["method"] == m]
        if not rs:
            continue
        ok = [r for r in rs if r["valid"]]
        cpu = sum(r["method_cpu_seconds"] for r in rs)
        views = [v for r in ok for v in r["fidelity"].values()]
        replays = [r["physics_replay"] for r in ok if r.get("physics_replay")]
        table.append(
            {
                "method": m,
                "description": METHODS[m],
                "attempted": len(rs),
                "valid": len(ok),
                "yield": len(ok) / len(rs),
                "cpu_s_per_valid": cpu / len(ok) if ok else None,
                "cpu_s_per_valid_incl_shared": (cpu + shared.get(m, 0.0)) / len(ok) if ok else None,
                "mask_iou": _mean([v["iou"] for v in views]),
                "psnr_region_db": _mean([v["psnr_region_db"] for v in views]),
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
                "by_construction": m == "mimicgen",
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
    import pandas as pd

    from pose6daug.io_utils import atomic_write_text

    table = aggregate(rows)
    df = pd.DataFrame(table)
    atomic_write_text(out_prefix.with_suffix(".csv"), df.to_csv(index=False))
    cols = [
        ("description", "method"),
        ("valid", "valid"),
        ("attempted", "attempted"),
        ("yield", "yield"),
        ("cpu_s_per_valid", "CPU s / valid"),
        ("cpu_s_per_valid_incl_shared", "CPU s / valid (incl. shared)"),
        ("mask_iou", "mask IoU"),
        ("psnr_region_db", "PSNR region dB"),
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
            elif r["by_construction"] and r["valid"] and k in ("psnr_region_db", "psnr_frame_db"):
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
        f"The per-view 2D editing baseline stands in for VACE (a GPU video-editing model); {len(rows)} episodes.",
    ]
    atomic_write_text(out_prefix.with_suffix(".md"), "\n".join(lines) + "\n")
    return table


def main(argv=None) -> int:
    from pose6daug.io_utils import read_json, write_json

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("episode", help="quality of one augmented episode")
    e.add_argument("--episode", required=True, help="augmented episode (or MimicGen-style attempt) folder")
    e.add_argument("--method", required=True, choices=sorted(METHODS))
    e.add_argument("--source", required=True, help="the source episode folder")
    e.add_argument("--target", required=True, help="the target's library entry")
    e.add_argument("--shared", nargs="*", default=[], help="poses.json / plates.json of the stages it used")
    e.add_argument("--params", default="{}")
    e.add_argument("--out", required=True)
    r = sub.add_parser("report", help="aggregate per-episode quality files into a table")
    r.add_argument("--inputs", nargs="+", required=True)
    r.add_argument("--out-prefix", required=True, help="writes <prefix>.md and <prefix>.csv")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    if args.cmd == "episode":
        params = QualityParams(**json.loads(args.params))
        res = evaluate(args.episode, args.source, args.target, args.method, params)
        res["source_episode"] = str(args.source)
        res["shared_cpu_seconds"] = sum(float(read_json(p).get("cpu_seconds") or 0.0) for p in args.shared)
        write_json(args.out, res)
        log.info("%s: %s", args.out, json.dumps({k: res.get(k) for k in ("valid", "cross_view_px")}))
    else:
        rows = [read_json(p) for p in args.inputs]
        table = write_report(rows, Path(args.out_prefix))
        for row in table:
            log.info("%s", row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
