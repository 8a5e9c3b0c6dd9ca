"""The surfaces an episode's object rests on: listed by the episode (``meta.json: supports``, its scene's), or
estimated from its depth images where it lists none (a foreign simulator, a real rig).

The estimate, at the first and the last frame: the depth pixels of every camera that show neither the robot nor the
object, unprojected to the world, in a ring around the object's footprint and near its lowest point; the support is
the median height of those points, over a square around the footprint.
"""

from __future__ import annotations

import logging

import numpy as np

from pose6daug.core.contract import LABEL_OBJECT, LABEL_ROBOT
from pose6daug.core.geometry import transform_points, unproject

log = logging.getLogger("pose6daug.swap.support")

RING_M = 0.05  # the ring around the footprint whose depth points estimate the support
BAND_M = 0.03  # kept only within this height of the object's lowest point
MIN_POINTS = 20


def support_from_depth(ep, frame: int, p_world_obj: np.ndarray) -> dict | None:
    """The support under the object whose mesh points are ``p_world_obj`` (world) at ``frame``, from the depth of
    every camera (:mod:`module doc <pose6daug.swap.support>`); None when too few depth points qualify."""
    centre = p_world_obj[:, :2].mean(0)
    radius = float(np.linalg.norm(p_world_obj[:, :2] - centre, axis=1).max())
    lowest = float(p_world_obj[:, 2].min())
    points = []
    for c in ep.cameras:
        f = ep.frames[c]
        mask = (f.depth_m[frame] > 0) & np.isfinite(f.depth_m[frame])
        mask &= ~np.isin(f.seg[frame], (LABEL_ROBOT, LABEL_OBJECT))
        p = unproject(f.depth_m[frame], ep.K[c], ep.T_cam_world[c][frame], mask)
        d = np.linalg.norm(p[:, :2] - centre, axis=1)
        points.append(p[(d >= radius) & (d <= radius + RING_M) & (np.abs(p[:, 2] - lowest) <= BAND_M)])
    points = np.concatenate(points)
    if len(points) < MIN_POINTS:
        return None
    half = radius + RING_M
    return {
        "x": [float(centre[0] - half), float(centre[0] + half)],
        "y": [float(centre[1] - half), float(centre[1] + half)],
        "z": float(np.median(points[:, 2])),
        "from": f"depth, frame {frame}, {len(points)} points",
    }


def episode_supports(ep, vertices_obj: np.ndarray, T_world_obj: np.ndarray, frames=None) -> list[dict]:
    """The episode's supports: its ``meta.json`` list where it has one, else :func:`support_from_depth` under the
    object (mesh ``vertices_obj`` at poses ``T_world_obj (T, 4, 4)``) at ``frames`` (default: the first and the
    last).  Needs the episode's frames for the estimate."""
    if listed := ep.meta.get("supports"):
        return list(listed)
    frames = [0, ep.n_frames - 1] if frames is None else frames
    out = []
    for t in frames:
        s = support_from_depth(ep, t, transform_points(T_world_obj[t], vertices_obj))
        if s is not None:
            out.append(s)
    if not out:
        log.warning("%s: lists no supports and its depth shows none under the object", ep.dir)
    return out
