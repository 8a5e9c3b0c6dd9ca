"""Everything the swap decides before rendering, from the episode, its poses and the target: shared with the per-view
2D editing baseline."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pose6daug.core.contract import load_episode
from pose6daug.core.geometry import T_obj_canon_at_rest, inv_T
from pose6daug.core.io_utils import load_npz
from pose6daug.core.settings import SwapParams
from pose6daug.objects import load_object
from pose6daug.objects.library import load_mesh_file
from pose6daug.sim.gripper import pad_gaps
from pose6daug.swap.grasp import GraspGeometry, grasp_geometry, penetration_depths, plan_swap
from pose6daug.swap.perturb import perturbation_rng
from pose6daug.swap.pose_files import load_gripper, load_optional, load_poses


@dataclass
class SwapPlan:
    """Everything the swap decides before rendering (shared with the per-view 2D editing baseline)."""

    ep: object  # pose6daug.core.contract.Episode
    target: object  # pose6daug.objects.ObjectInfo
    T_world_tgt: np.ndarray  # (T, 4, 4) pose of the baked target mesh: the source's canonical frame
    onset: int
    release: int
    grasp: GraspGeometry
    vertices: np.ndarray  # baked target mesh (perturbed and scaled)
    faces: np.ndarray
    visual: object  # the target's trimesh visual (texture), valid for ``vertices``
    record: dict
    src_mesh: object  # the source's mesh in its canonical frame (pose ``T_world_tgt``)
    pads_world: np.ndarray  # (T, P, 3) points on the finger pads


def plan_target(ep_dir, poses_dir, target_dir, seed: int, params: SwapParams, frames: bool = True):
    """Load a source episode and plan the target for ``seed`` (no simulator: the gripper geometry comes from
    ``results/poses``; ``frames=False``: without the episode's images, for checks before rendering)."""

    ep = load_episode(ep_dir, frames=frames)
    target = load_object(target_dir)
    T_world_obj, (onset, release) = load_poses(poses_dir, params.pose_source)
    pose = pose_check(poses_dir, params)
    if pose["used"] != params.pose_source:
        T_world_obj, _ = load_poses(poses_dir, pose["used"])
    if len(T_world_obj) != ep.n_frames:
        raise ValueError(f"{poses_dir}/poses.npz: {len(T_world_obj)} poses for an episode of {ep.n_frames} frames")
    pads, closing_axis = load_gripper(poses_dir, ep.n_frames)
    src_mesh = load_mesh_file(Path(ep_dir) / "object_mesh.glb")
    # the source in its canonical frame at rest (base at the origin, z up), whatever its mesh's origin: the
    # target's canonical mesh takes the source's canonical pose
    T_obj_canon = load_optional(poses_dir, "T_obj_canon")  # the poses stage's; else from the first pose
    if T_obj_canon is None:
        T_obj_canon = T_obj_canon_at_rest(np.asarray(src_mesh.vertices), T_world_obj[0])
    src_mesh.apply_transform(inv_T(T_obj_canon))
    T_world_obj = T_world_obj @ T_obj_canon
    tgt_mesh = target.load_mesh()
    grasp = grasp_geometry(
        T_world_obj[onset],
        ep.matrices("T_world_eef")[onset],
        closing_axis,
        np.asarray(src_mesh.vertices),
        np.asarray(src_mesh.faces),
        ep.trajectory["gripper_opening_m"].iloc[onset],
    )
    rng = perturbation_rng(seed, ep.meta["episode"], target.id)
    vertices, record = plan_swap(np.asarray(tgt_mesh.vertices), np.asarray(tgt_mesh.faces), grasp, params, rng)
    record["pose"] = pose
    if pose["reason"]:
        record["reasons"].append(pose["reason"])
    plan = SwapPlan(
        ep,
        target,
        T_world_obj,
        onset,
        release,
        grasp,
        vertices,
        np.asarray(tgt_mesh.faces),
        tgt_mesh.visual,
        record,
        src_mesh,
        pads,
    )
    return plan


def grasp_checks(plan: SwapPlan, params: SwapParams) -> tuple[list[str], dict]:
    """The grasp's QC of a planned target, before any rendering: ``(reasons, measures)``.  The reasons are the
    plan's (height, width, pose) and: ``penetration``, the finger pads deeper inside the target than inside the
    source over the whole trajectory (descending around a too-wide target is caught as well as squeezing it), and
    ``pads``, either pad farther than ``max_pad_gap_m`` from the target at grasp onset (a target too narrow for
    the grasp)."""
    frames = np.arange(len(plan.T_world_tgt))
    pen = penetration_depths(plan.pads_world, plan.T_world_tgt, plan.vertices, plan.faces, frames)
    src_v, src_f = np.asarray(plan.src_mesh.vertices), np.asarray(plan.src_mesh.faces)
    pen_src = penetration_depths(
        plan.pads_world, plan.T_world_tgt, src_v, src_f, frames[:: max(1, len(frames) // 30)]
    )
    gaps = pad_gaps(plan.pads_world[plan.onset], plan.T_world_tgt[plan.onset], plan.vertices, plan.faces)
    reasons = list(plan.record["reasons"])
    if pen.max() > params.max_penetration_m + pen_src.max():
        reasons.append(
            f"penetration: finger pads {pen.max() * 1000:.1f} mm inside the target (source object: "
            f"{pen_src.max() * 1000:.1f} mm)"
        )
    if max(gaps) > params.max_pad_gap_m:
        reasons.append(
            f"pads: at grasp onset (frame {plan.onset}) the finger pads are {gaps[0] * 1000:.1f} and "
            f"{gaps[1] * 1000:.1f} mm from the target (bound {params.max_pad_gap_m * 1000:g} mm)"
        )
    return reasons, {"penetration": pen, "penetration_source": pen_src, "pad_gaps": gaps}


def pose_check(poses_dir, params: SwapParams) -> dict:
    """The kinematic trajectory against the recorded (simulated) one: its largest error (mm) over the episode, the
    bound (``max_pose_error_mm``), the source used and why.  Beyond the bound the kinematic pose is wrong (an object
    let go onto something else, a wrong object body): the swap follows the recorded pose instead
    (``on_pose_error: sim``) or is rejected with the reason (``reject``)."""
    error_mm = load_optional(poses_dir, "error_mm")
    err = float(error_mm.max()) if error_mm is not None else 0.0
    frame = int(error_mm.argmax()) if error_mm is not None else 0
    out = {"max_error_mm": err, "frame_of_max": frame, "bound_mm": params.max_pose_error_mm,
           "used": params.pose_source, "reason": None}  # fmt: skip
    if params.pose_source != "kinematic" or err <= params.max_pose_error_mm:
        return out
    what = f"the kinematic pose is {err:.0f} mm from the recorded one at frame {frame} (bound {params.max_pose_error_mm:g} mm)"
    if params.on_pose_error == "sim":
        out["used"] = "sim"
        out["note"] = what + "; the recorded pose is used"
    else:
        out["reason"] = "pose: " + what
    return out


def load_plates(plates_dir, ep) -> dict:
    plates = {}
    for c in ep.cameras:
        path = Path(plates_dir) / f"{c}.npz"
        if not path.exists():
            raise FileNotFoundError(f"{path}: no plate for camera {c!r}")
        plates[c] = load_npz(path, ("rgb", "depth", "seg", "hole"))
        H, W = ep.meta["image_size"]
        if plates[c]["rgb"].shape != (ep.n_frames, H, W, 3):
            raise ValueError(
                f"{path}: rgb of shape {plates[c]['rgb'].shape}; the episode has {ep.n_frames} frames of {H}x{W}"
            )
    return plates
