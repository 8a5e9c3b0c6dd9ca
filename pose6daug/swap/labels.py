"""An episode's labels against its geometry, measured by the plates stage (``plates.json``) for the swap's
``labels`` check: the object's labels against its mesh projected at its recorded pose (:func:`label_check`), and,
in a static camera, the pixels labelled scene that move (:func:`scene_motion`)."""

from __future__ import annotations

import numpy as np

from pose6daug.core.contract import LABEL_BACKGROUND, LABEL_FIXTURE, LABEL_MARKER, LABEL_OBJECT, LABEL_ROBOT
from pose6daug.core.geometry import pixel_box


def project_object(renderer, K, T_cam_world, T_world_obj, h: int, w: int) -> np.ndarray:
    """The object's depth (T, H, W), inf off it: its mesh (``renderer``: a
    :class:`~pose6daug.swap.raycast.MeshRenderer`) cast into every frame at its recorded pose, rays only inside
    its projected bounding box."""
    v = renderer.vertices
    corners = np.array(np.meshgrid(*zip(v.min(0), v.max(0), strict=False))).reshape(3, -1).T
    out = np.full((len(T_world_obj), h, w), np.inf, np.float32)
    for t in range(len(T_world_obj)):
        box = pixel_box(K, T_cam_world[t] @ T_world_obj[t], corners, h, w)
        if box is None:
            continue
        v0, v1, u0, u1 = box
        K_box = K.copy()
        K_box[:2, 2] -= (u0, v0)
        out[t, v0:v1, u0:u1] = renderer.depth(K_box, T_cam_world[t], T_world_obj[t], v1 - v0, u1 - u0)
    return out


def label_check(seg, depth, obj_depth, tol_m: float = 0.003, min_px: int = 10) -> tuple[dict, np.ndarray]:
    """The object's labels against its projection (``obj_depth`` (T, H, W): :func:`project_object`), frame by
    frame: ``(record, marker_on_object (T, H, W))``.  The visible projection is where the mesh is not behind what
    the frame shows (within ``tol_m``), or behind a visual-only marker (which hides nothing physically; those
    marker pixels count as the object's), and not the robot's (a finger on the object is within ``tol_m`` of its
    surface).  The record holds, over the frames where either has ``min_px`` pixels, the per-frame IoU of labels
    and visible projection (its minimum, the frame of it, its median) and their agreement: the Dice overlap with
    one pixel of tolerance, each mask's pixels that lie within one pixel of the other (an object of 20 pixels,
    labelled one pixel off, has an IoU of 0.3 and an agreement of 1; labels that miss it have both near 0)."""
    from scipy.ndimage import binary_dilation

    proj = np.isfinite(obj_depth)
    marker_on_object = proj & (seg == LABEL_MARKER)
    visible = proj & ((obj_depth <= depth + tol_m) | marker_on_object) & (seg != LABEL_ROBOT)
    labelled = (seg == LABEL_OBJECT) | marker_on_object
    inter = (visible & labelled).sum(axis=(1, 2))
    union = (visible | labelled).sum(axis=(1, 2))
    n_vis, n_lab = visible.sum(axis=(1, 2)), labelled.sum(axis=(1, 2))
    checked = (n_vis >= min_px) | (n_lab >= min_px)
    iou = np.where(checked, inter / np.maximum(union, 1), 1.0)
    near = np.ones((1, 3, 3), bool)  # one pixel, within each frame
    near_vis, near_lab = binary_dilation(visible, near), binary_dilation(labelled, near)
    agree = ((labelled & near_vis).sum(axis=(1, 2)) + (visible & near_lab).sum(axis=(1, 2))) / np.maximum(
        n_vis + n_lab, 1
    )
    agree = np.where(checked, agree, 1.0)
    record = {
        "min_iou": float(iou.min()),
        "frame_of_min": int(iou.argmin()),
        "median_iou": float(np.median(iou[checked])) if checked.any() else None,
        "min_agreement": float(agree.min()),
        "frame_of_min_agreement": int(agree.argmin()),
        "frames_checked": int(checked.sum()),
        "marker_pixels_on_object": int(marker_on_object.sum()),
    }
    return record, marker_on_object


def scene_motion(seg, depth, fixed: bool, tol_m: float = 0.02) -> dict:
    """In a static camera, the pixels labelled background or fixture whose depth changes by more than ``tol_m``
    over the frames they are so labelled (one pixel away from the object, the robot and markers, so a mask's edge
    is no motion): the scene does not move, so they are mislabelled (the robot labelled fixture).  ``{"static",
    "moving_pixels", "max_change_m"}``; a moving camera: no count."""
    if not fixed:
        return {"static": False, "moving_pixels": None, "max_change_m": None}
    from scipy.ndimage import binary_dilation

    other = binary_dilation(
        (seg == LABEL_OBJECT) | (seg == LABEL_ROBOT) | (seg == LABEL_MARKER), np.ones((1, 3, 3), bool)
    )
    scene = ((seg == LABEL_BACKGROUND) | (seg == LABEL_FIXTURE)) & ~other & np.isfinite(depth) & (depth > 0)
    change = np.where(
        scene.sum(0) >= 2, np.where(scene, depth, -np.inf).max(0) - np.where(scene, depth, np.inf).min(0), 0.0
    )
    moving = change > tol_m
    return {"static": True, "moving_pixels": int(moving.sum()), "max_change_m": float(change.max(initial=0.0))}
