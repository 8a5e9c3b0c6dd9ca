"""Quality of one augmented episode, for every method (rule ``quality``).

Per augmented episode (rule ``quality``: ``python -m pose6daug.quality ...``), written to one JSON file:

* **fidelity** against the simulator: the scene re-rendered by MuJoCo with the target at the episode's target pose
  (``T_world_obj`` of its trajectory, the mesh of its ``object_mesh.glb``) and the robot at the recorded state (an
  imported episode: in its own model, :mod:`pose6daug.quality.reference`);
  target-mask IoU per view, PSNR and SSIM over the edited region (source object, augmented object and simulated
  object) and over the whole frame.  MimicGen-style episodes are simulator renders: identical by construction.
  The reference's fingers are where the physics replay closed them on the target (the swap's ``qc.json:
  physics.finger_qpos``), the arm at its recorded state; the fingers' PSNR is over the pixels where the robot's
  labels differ between the source, the augmented episode and the reference.
* **cross-view consistency**: the object's centre triangulated from the mask centroids of the two static
  (exocentric) views, reprojected into the moving (wrist) view, against the mask centroid there (pixels); the same
  for the simulator's render gives the floor of the measure (centroids of partly occluded masks are not centres).
* **temporal consistency**: the frame-to-frame change inside the object region, augmented against simulated.
* **physical plausibility**: gripper-object penetration over the trajectory (finger pads against the target mesh)
  and a physics replay: the target inserted at the episode's initial pose, the source actions replayed open loop;
  does the task still succeed?  (True by construction for MimicGen-style episodes, which were executed in physics;
  not made for an imported episode.)
* **cost**: the CPU seconds the method spent on this episode, and whether it is valid (kept for training).

Metrics are computed on every ``frame_stride``-th frame (1: all).  Rule ``quality_report``
(:mod:`pose6daug.quality.report`) turns the per-episode files into ``augmentation_quality.{md,csv}`` by method.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pose6daug.core import cli
from pose6daug.core.contract import LABEL_OBJECT, LABEL_ROBOT, load_episode
from pose6daug.core.io_utils import read_job, read_json, write_json
from pose6daug.core.methods import JOB_FILE, METHODS, get_method
from pose6daug.core.settings import QualityParams
from pose6daug.objects.library import load_mesh_file
from pose6daug.quality.measures import (
    _summary,
    cross_view_errors,
    iou,
    psnr,
    ssim_map,
    static_and_moving,
    temporal_changes,
)
from pose6daug.quality.reference import render_swap_reference
from pose6daug.quality.simulator import physics_replay, simulator_reference, target_env
from pose6daug.swap.grasp import penetration_depths
from pose6daug.swap.poses import gripper_geometry

log = logging.getLogger("pose6daug.quality.evaluate")


def method_cost(aug_dir: Path) -> tuple[bool, float]:
    """(valid, CPU seconds of the method's whole job for this episode or attempt, writing included): ``job.json``,
    which every method writes last."""
    rec = read_job(aug_dir)
    if rec is None:
        raise FileNotFoundError(f"{aug_dir / JOB_FILE}: file not found (every method writes it last)")
    return rec["valid"], float(rec["cpu_seconds"])


def recorded_physics(aug_dir: Path) -> dict | None:
    """The physics check the method ran on this episode (the swap's ``qc.json: physics``), when it ran."""
    qc = read_json(aug_dir / "qc.json") if (aug_dir / "qc.json").exists() else {}
    physics = qc.get("physics") or {}
    return physics if physics.get("run") else None


def evaluate(aug_dir, source_dir, target_dir, method: str, params: QualityParams) -> dict:
    m = get_method(method)
    aug_dir, source_dir, target_dir = Path(aug_dir), Path(source_dir), Path(target_dir)
    t0 = time.process_time()
    valid, cost = method_cost(aug_dir)
    augment = read_json(aug_dir / "augment.json") if (aug_dir / "augment.json").exists() else {}
    renderer, perturbation = augment.get("renderer"), augment.get("perturbation") or {}
    fingers = (perturbation.get("fingers") or {}).get("mode")
    result = {"method": m.name, "episode": str(aug_dir), "valid": valid, "method_cpu_seconds": cost, "renderer": renderer,
              "fingers": fingers,
              "scales": {k: perturbation[k] for k in ("scale_z", "scale_xy") if k in perturbation} or None,
              "rejected_by": sorted({str(r).split(":", 1)[0] for r in read_job(aug_dir)["reasons"]})}  # fmt: skip
    if not valid:
        return result
    ep = load_episode(aug_dir)
    frames = np.arange(0, ep.n_frames, params.frame_stride)
    static, moving = static_and_moving(ep.T_cam_world)
    # an imported episode carries its own model: the reference is rendered there, not in the project's scene
    imported = (source_dir / "source_model.xml").exists()
    with tempfile.TemporaryDirectory() as tmp:
        if imported:
            env, mesh = None, load_mesh_file(aug_dir / "object_mesh.glb")
        else:
            env, mesh = target_env(ep, aug_dir, target_dir, Path(tmp))
        # the replay before any render: its compiled controller must not be compiled once a GL context exists
        if m.simulated:
            replay = {"success": True, "by_construction": True}  # it was executed in physics
        elif imported:
            replay = None  # the target is not inserted into another project's physics
        elif (checked := recorded_physics(aug_dir)) is not None:
            replay = checked  # the swap's own physics check: the same replay, not run twice
        else:
            replay = physics_replay(env, ep) if params.physics_replay else None
        if m.simulated:  # the episode is the simulator's render
            ref = {c: (ep.frames[c].rgb[frames], None, ep.frames[c].seg[frames]) for c in ep.cameras}
        elif imported:
            ref = render_swap_reference(source_dir, ep.matrices("T_world_obj"), mesh, frames)
        else:
            # the fingers where the replay closed them on the target (the arm where it was recorded)
            ref = simulator_reference(env, ep, frames, (replay or {}).get("finger_qpos"))
        pen = None  # a 2D edit has no 3D object
        if m.object_3d:
            pen = penetration_depths(
                gripper_geometry(ep)["pads_world"].astype(np.float64),
                ep.matrices("T_world_obj"),
                np.asarray(mesh.vertices),
                np.asarray(mesh.faces),
                np.arange(ep.n_frames),
            )
        if env is not None:
            env.close()

    per_view = {}
    masks_aug, masks_ref = {}, {}
    for c in ep.cameras:
        rgb = ep.frames[c].rgb[frames]
        m_aug = ep.frames[c].seg[frames] == LABEL_OBJECT
        ref_rgb, _, ref_seg = ref[c]
        m_ref = ref_seg == LABEL_OBJECT
        src_seg = src_rgb = None
        if not m.simulated:
            with np.load(source_dir / "frames" / f"{c}.npz") as z:
                src_seg, src_rgb = z["seg"][frames], z["rgb"][frames]
        region = m_aug | m_ref | (src_seg == LABEL_OBJECT if src_seg is not None else False)
        # the robot's pixels that the fingers move: the robot's that the swap changed, and wherever the source, ours
        # and the reference disagree on the robot
        robot_aug, robot_ref = ep.frames[c].seg[frames] == LABEL_ROBOT, ref_seg == LABEL_ROBOT
        finger_region = robot_aug != robot_ref
        if src_seg is not None:
            robot_src = src_seg == LABEL_ROBOT
            finger_region |= (robot_src != robot_ref) | ((robot_src | robot_aug) & (src_rgb != rgb).any(-1))
        masks_aug[c], masks_ref[c] = m_aug, m_ref
        ious = [iou(a, b) for a, b in zip(m_aug, m_ref, strict=False)]
        if m.simulated:
            view = {
                "iou": 1.0,
                "psnr_frame_db": None,
                "psnr_region_db": None,
                "ssim_frame": 1.0,
                "ssim_region": 1.0,
                "by_construction": True,
            }
        else:
            ssim = [ssim_map(a, b) for a, b in zip(rgb, ref_rgb, strict=False)]
            total_union = np.logical_or(m_aug, m_ref).sum()
            view = {
                "iou": float(np.logical_and(m_aug, m_ref).sum() / total_union) if total_union else None,
                "iou_per_frame": _summary(ious),
                "psnr_frame_db": psnr(rgb, ref_rgb),
                "psnr_region_db": psnr(rgb, ref_rgb, region),
                # the region apart: where both show the target, and where neither does (the plate shows)
                "psnr_target_db": psnr(rgb, ref_rgb, m_aug & m_ref),
                "psnr_plate_db": psnr(rgb, ref_rgb, region & ~m_aug & ~m_ref),
                # the fingers: where the robot's pixels differ between the source, ours and the reference
                "psnr_fingers_db": psnr(rgb, ref_rgb, finger_region) if finger_region.any() else None,
                "fingers_px": int(finger_region.sum()),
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
            "physics_replay": None if replay is None else {k: v for k, v in replay.items() if k != "finger_qpos"},
            "quality_cpu_seconds": time.process_time() - t0,
        }
    )
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episode", required=True, help="augmented episode (or MimicGen-style attempt) folder")
    ap.add_argument("--method", required=True, choices=list(METHODS))
    ap.add_argument("--source", required=True, help="the source episode folder")
    ap.add_argument("--target", required=True, help="the target's library entry")
    ap.add_argument("--shared", nargs="*", default=[], help="poses.json / plates.json of the stages it used")
    ap.add_argument("--params", default="{}")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    params = QualityParams(**json.loads(args.params))
    res = evaluate(args.episode, args.source, args.target, args.method, params)
    res["source_episode"] = str(args.source)
    res["shared_cpu_seconds"] = sum(float(read_json(p).get("cpu_seconds") or 0.0) for p in args.shared)
    write_json(args.out, res)
    log.info("%s: %s", args.out, json.dumps({k: res.get(k) for k in ("valid", "cross_view_px")}))
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
