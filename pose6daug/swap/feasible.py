"""Grasp-aware perturbations (``swap.perturbation: feasible``): the poses of a target that pass the grasp checks for
one (episode, target) pair, and a seeded draw among them, in place of a uniform draw that the checks then reject.

The candidates are a grid over the perturbation's ranges (``swap.pose_grid``): yaw cells over ``[-rotation_deg,
rotation_deg]``, the flips ``flip_prob`` allows, and shift cells along the horizontal approach axis over ``[-shift_m,
shift_m]``.  Each candidate is screened, at its cell's centre, by the checks a pose can fail:

- height and width, exactly (:func:`pose6daug.swap.grasp.plan_swap`: they do not depend on the shift, so once per
  yaw and flip);
- penetration: the finger pads' deepest point inside the target's convex hull (what MuJoCo collides) over the whole
  trajectory, as :func:`pose6daug.swap.grasp.penetration_depths` measures it, on the pads' distinct positions in the
  object's frame (rounded to 0.1 mm: the carry, where the object rides in the hand, is a few positions);
- pads: each pad's distance to the hull's planes at grasp onset, a lower bound of its distance to the surface;
- hand: the hand's deepest point inside the hull at the frames it is checked at, on its distinct positions in the
  object's frame (rounded to 1 mm, and the bound widened by as much), where the episode's gripper has a hand.

With retargeted fingers (``swap.fingers: retarget``, :mod:`pose6daug.swap.fingers`) the width is held against the
widest the fingers open; penetration is screened at the frames where the fingers are open as wide as they go (there
they cannot open to clear the target: the arm's path through it), and the pads by the retargeted pads' distance to
the target's surface, against the recorded pads' to the source's, at the frames the full checks hold it at (exactly
as they do): the fingers close on the target wherever the pose puts it.

The screen can only pass what the full checks might fail (at the pads, by its bound), never the other way beyond
its rounding, so every drawn pose is then put through the full grasp checks (:func:`pose6daug.swap.plan.grasp_checks`),
and a cell whose centre fails them is dropped and the draw repeated.  The draw: a flip with probability
``flip_prob`` (the other when none of that kind fits), a feasible cell uniformly, then a pose uniformly within the
cell, kept when it passes, else the same offset a quarter as far from the centre, else the centre.  The same seed,
pair and settings give the same pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

CHECKS = ("height", "width", "penetration", "pads", "hand")
_ROUND_M = 1e-4  # the pads' positions are screened at this resolution
_HAND_ROUND_M = 1e-3  # the hand's
OPEN_M = 1e-3  # retargeted fingers: a frame whose opening is within this of the widest cannot open further


@dataclass
class PoseGrid:
    yaws: np.ndarray  # cell centres (rad)
    flips: list[bool]
    shifts: np.ndarray  # cell centres (m)
    yaw_step: float
    shift_step: float

    @property
    def size(self) -> int:
        return len(self.yaws) * len(self.flips) * len(self.shifts)

    def record(self) -> dict:
        return {"yaw_cells": len(self.yaws), "flips": self.flips, "shift_cells": len(self.shifts),
                "yaw_step_deg": float(np.rad2deg(self.yaw_step)), "shift_step_m": self.shift_step}  # fmt: skip


def pose_grid(params, approach_xy: np.ndarray) -> PoseGrid:
    """The candidate cells of ``params`` (a :class:`SwapParams`; ``pose_grid`` = ``[yaw cells, shift cells]``), the
    unperturbed pose among their centres: yaw centres evenly over the circle from -180 degrees (``rotation_deg``
    180) or from ``-rotation_deg`` to ``rotation_deg``; shift centres from ``-shift_m`` to ``shift_m``."""
    n_yaw, n_shift = params.pose_grid
    rot = np.deg2rad(params.rotation_deg)
    if rot <= 0 or n_yaw == 1:
        yaws, yaw_step = np.zeros(1), 2 * rot
    elif params.rotation_deg >= 180:
        yaw_step = 2 * np.pi / n_yaw
        yaws = -np.pi + np.arange(n_yaw) * yaw_step
    else:
        yaws = np.linspace(-rot, rot, n_yaw + 1 - n_yaw % 2)  # odd: 0 is a centre
        yaw_step = float(yaws[1] - yaws[0])
    flips = [False] if params.flip_prob <= 0 else [True] if params.flip_prob >= 1 else [False, True]
    if params.shift_m > 0 and np.any(approach_xy) and n_shift > 1:
        shifts = np.linspace(-params.shift_m, params.shift_m, n_shift + 1 - n_shift % 2)
        shift_step = float(shifts[1] - shifts[0])
    elif params.shift_m > 0 and np.any(approach_xy):
        shifts, shift_step = np.zeros(1), 2 * params.shift_m
    else:
        shift_step, shifts = 0.0, np.zeros(1)
    return PoseGrid(yaws, flips, shifts, float(yaw_step), float(shift_step))


def distinct(points: np.ndarray, step: float) -> np.ndarray:
    """The distinct positions of ``points (N, 3)`` rounded to ``step`` (one 64-bit key per point: a sort of N
    integers, not of N rows)."""
    q = np.round(np.asarray(points, float).reshape(-1, 3) / step).astype(np.int64)
    if not len(q):
        return np.zeros((0, 3))
    q -= q.min(0)
    span = q.max(0) + 1
    key = (q[:, 0] * span[1] + q[:, 1]) * span[2] + q[:, 2]
    _, first = np.unique(key, return_index=True)
    return np.round(np.asarray(points, float).reshape(-1, 3)[first] / step) * step


def pads_in_object_frame(pads_world: np.ndarray, T_world_obj: np.ndarray) -> np.ndarray:
    """Every frame's pad points ``(T, P, 3)`` in the object's (canonical) frame."""
    T = np.asarray(T_world_obj, float)
    return np.einsum("fji,fpj->fpi", T[:, :3, :3], np.asarray(pads_world, float) - T[:, None, :3, 3])


class _Hull:
    """The target's convex hull, triangulated once; its facet planes for any affine image of the mesh (the
    perturbation and the scales map the hull's triangles onto the image's hull)."""

    def __init__(self, vertices, faces):
        from scipy.spatial import ConvexHull

        self.index = np.unique(faces)
        self.simplices = ConvexHull(np.asarray(vertices, float)[self.index]).simplices

    def planes(self, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Unit outward normals ``(F, 3)`` and offsets ``(F,)`` (``n . p + d <= 0`` inside) of the hull of
        ``vertices``, the mesh's image."""
        v = vertices[self.index]
        a, b, c = (v[self.simplices[:, k]] for k in range(3))
        n = np.cross(b - a, c - a)
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-18)
        n *= np.where(np.einsum("fi,fi->f", n, v.mean(0) - a) > 0, -1.0, 1.0)[:, None]
        return n, -np.einsum("fi,fi->f", n, a)


def _deepest(points: np.ndarray, n: np.ndarray, d: np.ndarray, offset: np.ndarray) -> float:
    """The deepest of ``points - offset`` inside the hull ``(n, d)`` (m, 0 when none is): its facets' subset first,
    which leaves out most points outside."""
    p = points - offset
    sub = slice(None, None, max(1, len(n) // 64))
    p = p[(p @ n[sub].T + d[sub]).max(1) <= 0]
    if not len(p):
        return 0.0
    return max(0.0, -float((p @ n.T + d).max(1).min()))


def screen(pair, params, grid: PoseGrid, source_penetration_m: float) -> list[dict]:
    """Every candidate of ``grid`` for ``pair`` (:class:`pose6daug.swap.plan.PairInputs`), screened: ``yaw_rad``,
    ``flip``, ``shift_m``, ``feasible`` and the checks it fails (``rejected_by``)."""
    from pose6daug.swap.grasp import plan_swap, rejected_by

    a = np.array([*pair.grasp.approach_xy, 0.0])
    pads = pads_in_object_frame(pair.pads_world, pair.T_world_obj)
    onset = pads[pair.onset]
    if pair.retarget:  # only where the fingers are open as wide as they go do retargeted pads keep their place
        opening = pair.ep.trajectory["gripper_opening_m"].to_numpy()
        pads = pads[opening >= pair.grasp.widest_m - OPEN_M]
    points = distinct(pads, _ROUND_M)
    half = len(onset) // 2
    pen_bound = params.max_penetration_m + source_penetration_m
    hand_points = np.zeros((0, 3))
    if pair.hand is not None:
        points_w, frames, hand_src = pair.hand
        hand_bound = params.max_hand_penetration_m + hand_src + _HAND_ROUND_M  # no rejection by its rounding
        hand_points = distinct(pads_in_object_frame(points_w, pair.T_world_obj[frames]), _HAND_ROUND_M)
    hull = _Hull(pair.tgt_vertices, pair.tgt_faces)
    if pair.retarget:  # the retargeted pads' contact at the frames the full checks hold it at
        from pose6daug.swap import fingers

        held = np.array(list(pair.source_gaps()))
        src_delta, src_gaps = pair.source_contact()[held], np.array([pair.source_gaps()[int(t)] for t in held])
    out = []
    for flip in grid.flips:
        for yaw in grid.yaws:
            v, rec = plan_swap(pair.tgt_vertices, pair.tgt_faces, pair.grasp, params, pose=(float(yaw), flip, 0.0),
                               retarget=pair.retarget)  # fmt: skip
            fails = rejected_by(rec["reasons"])
            if fails:
                out += [_candidate(yaw, flip, s, fails) for s in grid.shifts]
                continue
            n, d = hull.planes(v)
            reach = np.abs(grid.shifts).max() * np.abs(a)
            near = points[np.all((points >= v.min(0) - reach) & (points <= v.max(0) + reach), axis=1)]
            near_hand = hand_points[
                np.all((hand_points >= v.min(0) - reach) & (hand_points <= v.max(0) + reach), axis=1)
            ]
            for s in grid.shifts:
                pen = _deepest(near, n, d, s * a)
                gap = np.maximum(0.0, ((onset - s * a) @ n.T + d).max(1))
                fails = []
                if pen > pen_bound:
                    fails.append("penetration")
                if pair.retarget:  # the fingers close on the target wherever it sits: do they touch its surface?
                    T = pair.T_world_obj[held].copy()
                    T[:, :3, 3] += T[:, :3, :3] @ (s * a)
                    if fingers.contact_excess(pair.pads_world[held], T, v, pair.tgt_faces, src_delta,
                                              src_gaps) > params.max_finger_gap_m:  # fmt: skip
                        fails.append("pads")
                elif max(gap[:half].min(), gap[half:].min()) > params.max_pad_gap_m:
                    fails.append("pads")
                if len(near_hand) and _deepest(near_hand, n, d, s * a) > hand_bound:
                    fails.append("hand")
                out.append(_candidate(yaw, flip, s, fails))
    return out


def _candidate(yaw, flip, shift, fails) -> dict:
    return {"yaw_rad": float(yaw), "flip": bool(flip), "shift_m": float(shift), "feasible": not fails,
            "rejected_by": sorted(fails)}  # fmt: skip


def summary(grid: PoseGrid, candidates: list[dict]) -> dict:
    """What a pair's feasible set is: the grid, how many candidates pass, and how many each check rejects."""
    return {
        "grid": grid.record(),
        "candidates": len(candidates),
        "feasible": sum(c["feasible"] for c in candidates),
        "rejected_by": {k: sum(k in c["rejected_by"] for c in candidates) for k in CHECKS},
    }


def draw(rng: np.random.Generator, params, grid: PoseGrid, pool: list[dict]) -> tuple[int, list[tuple]]:
    """A seeded draw from the feasible candidates ``pool`` (non-empty): the index of its cell in ``pool`` and the
    poses ``(yaw_rad, flip, shift_m)`` to try in order: one drawn within the cell, one within a quarter of it around
    the centre (a narrow feasible region), the centre."""
    want_flip = bool(rng.uniform() < params.flip_prob)
    of_kind = [i for i, c in enumerate(pool) if c["flip"] == want_flip] or list(range(len(pool)))
    k = of_kind[int(rng.integers(len(of_kind)))]
    c = pool[k]
    u_yaw, u_shift = rng.uniform(-0.5, 0.5, 2)
    rot = np.deg2rad(params.rotation_deg)
    tries = []
    for f in (1.0, 0.25, 0.0):
        yaw = c["yaw_rad"] + f * u_yaw * grid.yaw_step
        yaw = yaw if params.rotation_deg >= 180 else float(np.clip(yaw, -rot, rot))
        shift = float(np.clip(c["shift_m"] + f * u_shift * grid.shift_step, -params.shift_m, params.shift_m))
        tries.append((float(yaw), c["flip"], shift))
    return k, tries
