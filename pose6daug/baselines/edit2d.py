"""Per-view 2D editing (baseline; rule ``edit2d`` per source episode, target and seed).

This is a per-view 2D editing baseline standing in for a video-editing model such as VACE (which needs a GPU and
model weights).  Like such a model it sees one view at a time and knows nothing of depth, poses or the other views:
for every camera and frame it gets the frame, the source object's mask, the background plate (the same erased and
filled plates the swap uses) and one 2D reference image of the target.  ``BoxPasteEditor`` pastes the reference
scaled into the mask's bounding box (aspect ratio kept, centred), under the robot's pixels.

The reference image is one render of the target from a canonical view (30 degrees above the horizon, the whole
object in frame), as a video editor is given a reference picture.  The target is the one the swap plans for the
same (episode, target, seed), so both methods aim at the same object at the same pose; ``trajectory.parquet``
records that intended pose and ``object_mesh.glb`` that mesh.  The 2D editor produces no depth: ``depth`` in the
output is the plate's.

A real model plugs in as another :class:`PerViewEditor`.

    python -m pose6daug.baselines.edit2d --episode results/episodes/ep000 --poses results/poses/ep000 \
        --plates results/plates/ep000 --target results/objects/jar_3 --seed 0 --params '{...}' \
        --out results/baselines/edit2d/ep000/jar_3/0
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from typing import Protocol

import numpy as np

from pose6daug.core import cli
from pose6daug.core.contract import LABEL_OBJECT, LABEL_ROBOT, CameraFrames
from pose6daug.core.geometry import T_world_cam_look_at, intrinsics_from_fovy, inv_T
from pose6daug.core.io_utils import atomic, write_job, write_json
from pose6daug.core.settings import SwapParams
from pose6daug.swap.plan import load_plates, plan_target
from pose6daug.swap.raycast import MeshRenderer
from pose6daug.swap.writer import augmented_meta, write_augmented_files

log = logging.getLogger("pose6daug.baselines.edit2d")

REFERENCE_SIZE = 160
REFERENCE_ELEVATION_DEG = 30.0
REFERENCE_FOVY_DEG = 30.0


class PerViewEditor(Protocol):
    """Edits one camera's video independently of every other view."""

    name: str

    def edit(
        self, rgb: np.ndarray, source_mask: np.ndarray, plate: np.ndarray, robot_mask: np.ndarray, reference
    ) -> tuple[np.ndarray, np.ndarray]:
        """``rgb (T, H, W, 3)``, ``source_mask``/``robot_mask (T, H, W)``, ``plate (T, H, W, 3)``, ``reference
        (h, w, 4)`` RGBA -> edited ``rgb (T, H, W, 3)`` and the replaced object's visible mask ``(T, H, W)``."""
        ...


def look_at_cv(eye: np.ndarray, target: np.ndarray) -> np.ndarray:
    """``T_cam_world`` of an OpenCV camera at ``eye`` looking at ``target`` with world z up in the image."""
    return inv_T(T_world_cam_look_at(eye, target))


def reference_image(mesh, size: int = REFERENCE_SIZE) -> np.ndarray:
    """One RGBA render (cropped to the object) of ``mesh`` from the canonical reference view."""
    v = np.asarray(mesh.vertices)
    centre = (v.max(0) + v.min(0)) / 2
    radius = float(np.linalg.norm(v.max(0) - v.min(0)) / 2)
    dist = 1.1 * radius / np.sin(np.deg2rad(REFERENCE_FOVY_DEG) / 2)
    el = np.deg2rad(REFERENCE_ELEVATION_DEG)
    eye = centre + dist * np.array([-np.cos(el), 0.0, np.sin(el)])
    K = intrinsics_from_fovy(REFERENCE_FOVY_DEG, size, size)
    rgb, _, mask = MeshRenderer(mesh).render(K, look_at_cv(eye, centre), np.eye(4), size, size)
    rows, cols = np.flatnonzero(mask.any(1)), np.flatnonzero(mask.any(0))
    crop = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1))
    return np.concatenate([rgb[crop], (mask[crop] * 255).astype(np.uint8)[..., None]], -1)


class BoxPasteEditor:
    """Paste the reference into the source mask's bounding box: scaled to fit (aspect ratio kept), centred, under
    the robot.  Frames where the source object is not visible are left as the plate."""

    name = "box_paste"

    def edit(self, rgb, source_mask, plate, robot_mask, reference):
        import cv2

        out = plate.copy()
        obj = np.zeros(source_mask.shape, bool)
        rh, rw = reference.shape[:2]
        for t in range(len(rgb)):
            rows, cols = np.flatnonzero(source_mask[t].any(1)), np.flatnonzero(source_mask[t].any(0))
            if len(rows) == 0:
                continue
            bh, bw = rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1
            s = min(bh / rh, bw / rw)
            h, w = max(1, round(rh * s)), max(1, round(rw * s))
            ref = cv2.resize(reference, (w, h), interpolation=cv2.INTER_AREA if s < 1 else cv2.INTER_LINEAR)
            r0 = rows[0] + (bh - h) // 2
            c0 = cols[0] + (bw - w) // 2
            alpha = ref[..., 3] >= 128
            region = (slice(r0, r0 + h), slice(c0, c0 + w))
            show = alpha & ~robot_mask[t][region]
            out[t][region][show] = ref[..., :3][show]
            obj[t][region] = show
        return out, obj


def edit_episode(
    ep_dir,
    poses_dir,
    plates_dir,
    target_dir,
    seed: int,
    params,
    out_dir,
    editor: PerViewEditor | None = None,
) -> dict:
    import trimesh
    from PIL import Image

    editor = editor or BoxPasteEditor()
    t0 = time.process_time()
    plan = plan_target(ep_dir, poses_dir, target_dir, seed, params)
    ep = plan.ep
    plates = load_plates(plates_dir, ep)
    tgt_tm = trimesh.Trimesh(plan.vertices, plan.faces, visual=plan.visual, process=False)
    reference = reference_image(tgt_tm)
    frames = {}
    for c in ep.cameras:
        src = ep.frames[c]
        rgb, obj = editor.edit(
            src.rgb, src.seg == LABEL_OBJECT, plates[c]["rgb"], plates[c]["seg"] == LABEL_ROBOT, reference
        )
        seg = np.where(obj, LABEL_OBJECT, plates[c]["seg"]).astype(np.uint8)
        frames[c] = CameraFrames(rgb, plates[c]["depth"].astype(np.float32), seg)
    traj = ep.trajectory.copy()
    traj["T_world_obj"] = list(plan.T_world_tgt)
    meta = augmented_meta(ep, plan.target, plan.vertices, seed, "edit2d")
    meta["depth_describes"] = "the background plate (a 2D editor produces no depth)"
    record = {
        "method": "edit2d",
        "description": "per-view 2D editing baseline standing in for VACE: each view edited on its own from one "
        "2D reference image; no depth, no pose, no other views",
        "editor": editor.name,
        "seed": seed,
        "target": plan.target.id,
        "reference_view": {"elevation_deg": REFERENCE_ELEVATION_DEG, "fovy_deg": REFERENCE_FOVY_DEG},
        "intended_target": plan.record,
        "cpu_seconds": time.process_time() - t0,  # before writing; job.json's figure includes it
    }
    with atomic(out_dir, folder=True) as tmp:
        write_augmented_files(tmp, ep, meta, frames, traj, tgt_tm, preview=params.preview)
        Image.fromarray(reference).save(tmp / "reference.png")
        write_json(tmp / "augment.json", record)
        write_json(tmp / "qc.json", {"pass": True, "reasons": [], "note": "a 2D editor makes no 3D checks"})
        record["job"] = write_job(tmp, "edit2d", True, t0)
    return record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for name in ("episode", "poses", "plates", "target", "out"):
        ap.add_argument(f"--{name}", required=True)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--params", default="{}", help="swap parameters as JSON (the target is planned as the swap's)")
    args = ap.parse_args(argv)
    params = SwapParams.from_dict(json.loads(args.params))
    rec = edit_episode(args.episode, args.poses, args.plates, args.target, args.seed, params, args.out)
    log.info("%s: edited in %.1f s CPU, writing included", args.out, rec["job"]["cpu_seconds"])
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
