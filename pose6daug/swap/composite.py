"""Compositing (DESIGN.md section 4, step 6) and the contact sheet that shows it."""

from __future__ import annotations

import numpy as np

from pose6daug.core.contract import LABEL_OBJECT, LABEL_ROBOT

ROBOT_CONTACT_MARGIN_M = 0.002


def composite(plate_rgb, plate_depth, plate_seg, tgt_rgb, tgt_depth, tgt_mask):
    """Back to front: the plate, then the target wherever it is nearer than the plate (robot pixels in the plate keep
    their depth, so the robot stays on top where it is in front of the target).  Fingers in contact sink slightly
    into the object in simulation; within ``ROBOT_CONTACT_MARGIN_M`` the robot wins."""
    margin = np.where(plate_seg == LABEL_ROBOT, ROBOT_CONTACT_MARGIN_M, 0.0)
    show = tgt_mask & (tgt_depth < plate_depth - margin)
    rgb = np.where(show[..., None], tgt_rgb, plate_rgb)
    depth = np.where(show, tgt_depth, plate_depth).astype(np.float32)
    seg = np.where(show, LABEL_OBJECT, plate_seg).astype(np.uint8)
    return rgb, depth, seg


def lost_to_plate(tgt_mask, plate_seg, source_object, nearer) -> tuple[int, int]:
    """``(interior, lost)``: the target's interior pixels (``tgt_mask`` eroded by one pixel) and those of them that
    the plate hides (``nearer``: whether the target is nearer than the plate) in the core of where the source
    object was seen (``source_object`` eroded by one pixel) and the plate is not the robot (which may stand in
    front).  There the plate is what lay behind the source object, so it can hide a target in the source's place
    only when its depth is wrong; the source's boundary pixels (whose depth and label may be either's) and the
    dilated ring around the source are left out, since a fixture in front of the target may show there."""
    from scipy.ndimage import binary_erosion

    inner = binary_erosion(tgt_mask, border_value=0)
    core = binary_erosion(source_object, border_value=0)
    lost = inner & core & (plate_seg != LABEL_ROBOT) & ~nearer
    return int(inner.sum()), int(lost.sum())


def contact_sheet(original: dict, augmented: dict, cameras: list[str], n_times: int = 4):
    """4 time steps x the views, original row above augmented row, per time step."""
    from PIL import Image

    T = original[cameras[0]].shape[0]
    idx = np.linspace(0, T - 1, n_times).round().astype(int)
    rows = []
    for t in idx:
        rows.append(np.concatenate([original[c][t] for c in cameras], 1))
        rows.append(np.concatenate([augmented[c][t] for c in cameras], 1))
    return Image.fromarray(np.concatenate(rows, 0))
