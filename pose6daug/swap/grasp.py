"""Grasp compatibility (DESIGN.md section 4, step 3): the source grasp at onset, the target's width across the
fingers at fingertip height, the vertical and horizontal rescale or the reasons for rejection, and gripper-object
penetration along the trajectory."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pose6daug.core.geometry import inv_T
from pose6daug.core.settings import SwapParams
from pose6daug.swap.perturb import approach_xy, draw_perturbation, perturbation_rotation, reseat


def width_at_height(vertices: np.ndarray, faces: np.ndarray, z: float, axis_xy: np.ndarray) -> float:
    """Extent (m) of the mesh's horizontal cross-section at height ``z`` along the horizontal unit ``axis_xy``."""
    import trimesh

    section = trimesh.Trimesh(vertices, faces, process=False).section(
        plane_origin=[0, 0, z], plane_normal=[0, 0, 1]
    )
    if section is None:
        return 0.0
    proj = section.vertices[:, :2] @ axis_xy
    return float(proj.max() - proj.min())


def out_of_bounds(s: float, bounds) -> str:
    """``s`` against the interval it falls outside, in digits that tell them apart (0.698 is below 0.7, where
    two decimals would print 0.70)."""
    lo, hi = bounds
    digits = 2
    while digits < 6 and round(s, digits) in (round(lo, digits), round(hi, digits)):
        digits += 1
    side = f"below the lower bound {lo:g}" if s < lo else f"above the upper bound {hi:g}"
    return f"a scale of {s:.{digits}f}, {side} of {list(bounds)}"


@dataclass
class GraspGeometry:
    """The source grasp at onset, in the source's canonical frame."""

    fingertip_canon: np.ndarray  # (3,) eef site position
    closing_axis_canon: np.ndarray  # (3,) unit, finger-closing direction
    approach_xy: np.ndarray  # (2,) unit horizontal part of the approach axis (zeros when vertical)
    source_width_m: float
    opening_m: float
    widest_m: float = float("inf")  # the widest the fingers open in the recording (their stroke is at least that)


def grasp_geometry(
    T_obj_onset, T_eef_onset, closing_axis_eef, src_vertices, src_faces, opening_m, widest_m=float("inf")
) -> GraspGeometry:
    T_canon_eef = inv_T(T_obj_onset) @ T_eef_onset
    tip = T_canon_eef[:3, 3]
    closing = T_canon_eef[:3, :3] @ closing_axis_eef
    a_xy = approach_xy(T_canon_eef)
    c_xy = closing[:2] / max(np.linalg.norm(closing[:2]), 1e-9)
    w = width_at_height(
        src_vertices, src_faces, float(np.clip(tip[2], 1e-4, src_vertices[:, 2].max() - 1e-4)), c_xy
    )
    return GraspGeometry(tip, closing, a_xy, w, float(opening_m), float(widest_m))


def plan_swap(
    tgt_vertices, tgt_faces, grasp: GraspGeometry, params: SwapParams, rng=None, pose=None, retarget=False
) -> tuple[np.ndarray, dict]:
    """Perturb and scale the target (canonical frame); returns its vertices and the record of what was done.  The
    perturbation is ``pose`` (``(yaw_rad, flip, shift_m)``), or drawn uniformly from ``rng``.  ``retarget``: the
    fingers will close on the target at its own width (:mod:`pose6daug.swap.fingers`), so its width is only held
    against the widest the fingers open, and it is not rescaled across them."""
    yaw, flip, shift = pose if pose is not None else draw_perturbation(rng, params, grasp.approach_xy)
    v = reseat(tgt_vertices @ perturbation_rotation(yaw, flip).T)
    v[:, :2] -= (v[:, :2].max(0) + v[:, :2].min(0)) / 2  # footprint centred on the canonical origin
    v[:, :2] += shift * grasp.approach_xy
    record = {
        "yaw_rad": yaw,
        "flip": flip,
        "shift_m": shift,
        "approach_xy": grasp.approach_xy.tolist(),
        "scale_z": 1.0,
        "scale_xy": 1.0,
        "reasons": [],
    }
    gh = float(grasp.fingertip_canon[2])
    height = float(v[:, 2].max())
    lo, hi = params.grasp_band_m
    paper = params.rescale_mode == "paper"
    # fit: into the band above the fingertips, both ways; paper: up only, when too short for the grasp
    out_of_band = height < gh + lo if paper else not (gh + lo <= height <= gh + hi)
    if params.rescale and out_of_band:
        s = (gh + lo) / height if height < gh + lo else (gh + hi) / height
        if params.vertical_scale_bounds[0] <= s <= params.vertical_scale_bounds[1]:
            v[:, 2] *= s
            record["scale_z"] = s
        else:
            record["reasons"].append(
                f"height: the target would need vertical {out_of_bounds(s, params.vertical_scale_bounds)}"
            )
    c_xy = grasp.closing_axis_canon[:2] / max(np.linalg.norm(grasp.closing_axis_canon[:2]), 1e-9)
    z_tip = float(np.clip(gh, 1e-4, v[:, 2].max() - 1e-4))
    w = width_at_height(v, tgt_faces, z_tip, c_xy)
    record["target_width_m"] = w
    record["source_width_m"] = grasp.source_width_m
    if w <= 0:
        record["reasons"].append("width: the target has no cross-section at fingertip height")
    elif retarget:
        if w > grasp.widest_m:
            record["reasons"].append(
                f"width: {w * 100:.1f} cm across the fingers, wider than the {grasp.widest_m * 100:.1f} cm they open "
                "to in the recording (the fingers retargeted to the target)"
            )
    elif paper or not params.rescale:
        # its true width: wider than the gap the fingers closed to, they would be inside it; narrower, the pads'
        # gap at grasp onset decides (pose6daug.swap.plan.grasp_checks)
        if w - grasp.source_width_m > params.width_tolerance_m:
            record["reasons"].append(
                f"width: {w * 100:.1f} cm across the fingers against the {grasp.source_width_m * 100:.1f} cm they "
                f"closed to: the closed fingers would be {(w - grasp.source_width_m) * 500:.1f} mm inside it each "
                f"({'kept at its true width, swap.rescale_mode: paper' if paper else 'rescaling disabled'})"
            )
    elif abs(w - grasp.source_width_m) > params.width_tolerance_m:
        s = grasp.source_width_m / w
        if params.width_scale_bounds[0] <= s <= params.width_scale_bounds[1]:
            centre = np.array([0.0, 0.0]) + shift * grasp.approach_xy
            v[:, :2] = (v[:, :2] - centre) * s + centre
            record["scale_xy"] = s
            record["target_width_m"] = w * s
        else:
            record["reasons"].append(
                f"width: {w * 100:.1f} cm across the fingers against the {grasp.source_width_m * 100:.1f}"
                f" cm they closed to; it would need {out_of_bounds(s, params.width_scale_bounds)}"
            )
    return v, record


def rejected_by(reasons: list[str]) -> list[str]:
    """The QC checks that the reasons name (height, width, penetration, pads, hand, pose, physics, plate, labels,
    depth): each reason begins with its check, ``"<check>: ..."``."""
    return sorted({r.split(":", 1)[0] for r in reasons})


def penetration_depths(pads_world: np.ndarray, T_world_tgt, vertices, faces, frames) -> np.ndarray:
    """Deepest finger-pad point (``pads_world (T, P, 3)``, from :func:`pad_points`) inside the mesh's convex hull at
    ``T_world_tgt`` (m, 0 when none) at each of ``frames``.

    The hull is what MuJoCo collides a mesh geom with (the library's ``object.xml``), so this is the penetration the
    simulator would resolve.  It is defined for any mesh: a signed distance to the surface itself needs a closed
    one, and an open mesh (a cup without a lid, a scan with holes) gets its inside wrong.  A pad in a concave
    region (a cup's opening, between a mug's handle and its body) is inside, as it is in the simulator.
    """
    from scipy.spatial import ConvexHull

    hull = ConvexHull(np.asarray(vertices, float)[np.unique(faces)])
    normals, offsets = hull.equations[:, :3], hull.equations[:, 3]  # unit outward normals: n . p + d <= 0 inside
    frames = np.asarray(frames)
    T = np.asarray(T_world_tgt, float)[frames]
    # every frame's pad points in the target's frame at once: p_tgt = R^T (p_world - t)
    p_tgt = np.einsum("fji,fpj->fpi", T[:, :3, :3], np.asarray(pads_world, float)[frames] - T[:, None, :3, 3])
    points = p_tgt.reshape(-1, 3)
    depth = np.zeros(len(points))
    box_lo, box_hi = hull.min_bound, hull.max_bound
    near = np.flatnonzero(np.all((points >= box_lo) & (points <= box_hi), axis=1))  # only these can be inside
    for chunk in np.array_split(near, max(1, len(near) // 4096)):
        # inside a convex polytope, a point's depth is its distance to the nearest facet plane
        depth[chunk] = np.maximum(0.0, -(points[chunk] @ normals.T + offsets).max(1))
    return depth.reshape(len(frames), -1).max(1)
