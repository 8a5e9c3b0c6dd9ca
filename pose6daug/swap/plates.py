"""Background plates (rule ``plates``, DESIGN.md section 4.4): every camera and frame with the source object erased
(its mask, dilated) and the hole filled, computed once per episode.

Fill order, each method only where the previous ones left a hole:

1. ``temporal``: the same pixel of the same (fixed) camera in the nearest frame where it shows the scene, neither
   the object nor the robot; the object moves away, so the counter behind it appears;
2. ``reprojection``: scene pixels (not object, not robot) of other frames and other views, lifted to 3D with their
   depth and the camera poses, projected into this view with a z-buffer; this is what fills the moving wrist camera;
3. ``inpaint``: OpenCV's Telea inpainting of the colour of what is left.  Its depth is never inpainted (image
   inpainting of metres extrapolates, down to negative depths that would show through any target): it is the depth
   at which the pixel's ray meets the support surface under it, else the depth of the nearest scene pixel (neither
   object nor robot) of the same frame (:func:`fill_hole_depth`).

Every plate depth is valid: finite and positive (:func:`check_plate_depth`).

The labels are checked against the object's mesh projected at its recorded pose, frame by frame
(:func:`label_check`): their overlap with the object's visible projection, within a pixel (an object of 20 pixels
in a far view is not judged by its boundary); and in a static camera, the pixels labelled scene that move
(:func:`scene_motion`: the robot labelled fixture).  A visual-only marker in
front of the object (``LABEL_MARKER``; it hides nothing physically) is erased with the object.

Per camera ``{cam}.npz`` holds ``rgb (T,H,W,3)``, ``depth (T,H,W)``, ``seg (T,H,W)`` (filled pixels carry the label of
their source; inpainted ones the fixture label), ``hole (T,H,W)`` and ``method (T,H,W)`` (0 kept,
1 temporal, 2 reprojection, 3 inpaint); ``plates.json`` the share of hole pixels each method filled.

    python -m pose6daug.swap.plates --episode results/episodes/ep000 --out results/plates/ep000
"""

from __future__ import annotations

import os

if __name__ == "__main__":  # a job that steps no controller: robosuite's numba functions need no compiling first
    os.environ.setdefault("NUMBA_DISABLE_JIT", "1")  # (pose6daug.sim.jit), which costs a scene build and a step

import argparse
import logging
import sys
import time

import numpy as np

from pose6daug.core import cli
from pose6daug.core.contract import LABEL_FIXTURE, LABEL_OBJECT, LABEL_ROBOT, load_episode
from pose6daug.core.geometry import inv_T, transform_points, unproject
from pose6daug.core.io_utils import atomic, save_npz, write_json
from pose6daug.core.runtime import configure_gl
from pose6daug.objects.library import load_mesh_file
from pose6daug.swap.labels import label_check, project_object, scene_motion
from pose6daug.swap.mjrender import MODEL_FILE, episode_model_xml, has_model, restore_plate

log = logging.getLogger("pose6daug.swap.plates")
KEPT, TEMPORAL, REPROJECTION, INPAINT = 0, 1, 2, 3
FILL_METHODS = {TEMPORAL: "temporal", REPROJECTION: "reprojection", INPAINT: "inpaint"}


def hole_masks(seg: np.ndarray, dilate_px: int, extra: np.ndarray | None = None) -> np.ndarray:
    """Dilated object masks (T, H, W), without the robot's pixels (the robot stays in the plate); ``extra``
    (T, H, W): more pixels to erase with the object (a visual-only marker in front of it)."""
    import cv2

    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * dilate_px + 1, 2 * dilate_px + 1))
    obj = ((seg == LABEL_OBJECT) | (extra if extra is not None else False)).astype(np.uint8)
    dil = np.stack([cv2.dilate(m, kernel) for m in obj]).astype(bool)
    return dil & (seg != LABEL_ROBOT)


def nearest_clean_frame(clean: np.ndarray) -> np.ndarray:
    """For every (t, pixel), the index of the nearest frame in time where the pixel is clean, or -1 (T, H, W)."""
    T = clean.shape[0]
    idx = np.arange(T)[:, None, None]
    prev = np.where(clean, idx, -1)
    prev = np.maximum.accumulate(prev, axis=0)
    nxt = np.where(clean, idx, T + T)
    nxt = np.minimum.accumulate(nxt[::-1], axis=0)[::-1]
    d_prev = np.where(prev >= 0, idx - prev, np.iinfo(np.int64).max)
    d_next = np.where(nxt < T, nxt - idx, np.iinfo(np.int64).max)
    out = np.where(d_prev <= d_next, prev, nxt)
    return np.where((prev < 0) & (nxt >= T), -1, out)


def fill_temporal(rgb, depth, hole, clean):
    """Fill holes of a fixed camera from the nearest clean frame of the same pixel; returns the filled mask."""
    src = nearest_clean_frame(clean)
    t, y, x = np.nonzero(hole & (src >= 0))
    s = src[t, y, x]
    rgb[t, y, x] = rgb[s, y, x]
    depth[t, y, x] = depth[s, y, x]
    filled = np.zeros_like(hole)
    filled[t, y, x] = True
    return filled


def densify(cbuf: np.ndarray, zbuf: np.ndarray, iterations: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Close the gaps between splatted points: an empty pixel takes the nearest (smallest-depth) of its 8
    neighbours, ``iterations`` times (points from a farther view are sparser than this view's pixels)."""
    h, w = zbuf.shape
    for _ in range(iterations):
        empty = ~np.isfinite(zbuf)
        if not empty.any():
            break
        zp = np.pad(zbuf, 1, constant_values=np.inf)
        cp = np.pad(cbuf, ((1, 1), (1, 1), (0, 0)))
        best_z = zbuf.copy()
        best_c = cbuf.copy()
        for dy in (0, 1, 2):
            for dx in (0, 1, 2):
                if dy == 1 and dx == 1:
                    continue
                cand = zp[dy : dy + h, dx : dx + w]
                better = empty & (cand < best_z)
                best_z[better] = cand[better]
                best_c[better] = cp[dy : dy + h, dx : dx + w][better]
        zbuf, cbuf = best_z, best_c
    return cbuf, zbuf


def splat(points_world, colours, K, T_cam_world, h, w, densify_iterations: int = 2, box=None):
    """Z-buffered projection of world points with ``C`` uint8 channels each (colour, label) into one view:
    ``(channels (H, W, C), depth (H, W), hit (H, W))``; gaps are closed inside ``box`` (y0, y1, x0, x1) only."""
    p = transform_points(T_cam_world, points_world)
    front = p[:, 2] > 1e-3
    p, colours = p[front], colours[front]
    u = np.rint(p[:, 0] / p[:, 2] * K[0, 0] + K[0, 2]).astype(np.int64)
    v = np.rint(p[:, 1] / p[:, 2] * K[1, 1] + K[1, 2]).astype(np.int64)
    ok = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    u, v, z, colours = u[ok], v[ok], p[ok, 2], colours[ok]
    order = np.argsort(-z)  # far first, so nearer points overwrite
    flat = v[order] * w + u[order]
    zbuf = np.full(h * w, np.inf, np.float32)
    C = colours.shape[1]
    cbuf = np.zeros((h * w, C), np.uint8)
    zbuf[flat] = z[order]
    cbuf[flat] = colours[order]
    cbuf, zbuf = cbuf.reshape(h, w, C), zbuf.reshape(h, w)
    y0, y1, x0, x1 = box if box is not None else (0, h, 0, w)  # densify only where the result is wanted
    cbuf[y0:y1, x0:x1], zbuf[y0:y1, x0:x1] = densify(cbuf[y0:y1, x0:x1], zbuf[y0:y1, x0:x1], densify_iterations)
    return cbuf, zbuf, np.isfinite(zbuf)


def support_depth_limit(K, T_cam_world, supports: list[dict], h: int, w: int) -> np.ndarray:
    """Per pixel, the camera-frame depth at which its ray meets the first support surface (inf if none).

    Nothing behind a support can be seen through it: a splat farther than this comes from a surface that the
    support hides (the floor under the counter), whose occluder merely left no splat of its own here.
    """
    v, u = np.mgrid[0:h, 0:w]
    d_cam = np.stack([(u - K[0, 2]) / K[0, 0], (v - K[1, 2]) / K[1, 1], np.ones((h, w))], -1)
    T_world_cam = inv_T(T_cam_world)
    d = d_cam @ T_world_cam[:3, :3].T  # world direction per unit camera depth (a direction: no translation)
    o = T_world_cam[:3, 3]
    limit = np.full((h, w), np.inf)
    for s in supports:
        with np.errstate(divide="ignore", invalid="ignore"):
            z = (s["z"] - o[2]) / d[..., 2]
        p = o + d * z[..., None]
        inside = (z > 0) & (p[..., 0] >= s["x"][0]) & (p[..., 0] <= s["x"][1])
        inside &= (p[..., 1] >= s["y"][0]) & (p[..., 1] <= s["y"][1])
        limit = np.where(inside, np.minimum(limit, z), limit)
    return limit


def fill_hole_depth(depth: np.ndarray, hole: np.ndarray, scene: np.ndarray, support_m: np.ndarray) -> np.ndarray:
    """Depth (H, W) of the ``hole`` pixels from the geometry behind them: where the pixel's ray meets a support
    (``support_m``, finite there: :func:`support_depth_limit`), that depth; elsewhere the depth of the nearest
    ``scene`` pixel (valid depth, neither object nor robot; the robot stands in front of the background).  A frame
    with no scene pixel at all takes the farthest depth it has."""
    from scipy.ndimage import distance_transform_edt

    out = depth.copy()
    on_support = hole & np.isfinite(support_m) & (support_m > 0)
    out[on_support] = support_m[on_support]
    rest = hole & ~on_support
    if not rest.any():
        return out
    valid = scene & ~hole & np.isfinite(depth) & (depth > 0)
    if valid.any():
        _, (iy, ix) = distance_transform_edt(~valid, return_indices=True)
        out[rest] = depth[iy[rest], ix[rest]]
    else:
        good = depth[np.isfinite(depth) & (depth > 0)]
        out[rest] = good.max() if good.size else support_m[np.isfinite(support_m)].max(initial=1.0)
    return out


def check_plate_depth(depth: np.ndarray, where: str) -> None:
    """A plate's depth is finite and positive everywhere; anything else would show through the target."""
    bad = ~(np.isfinite(depth) & (depth > 0))
    if bad.any():
        t = np.flatnonzero(bad.any(axis=(1, 2)))
        raise ValueError(f"{where}: {int(bad.sum())} plate pixels of invalid depth in frames {t[:5].tolist()}...")


def reprojection_sources(t: int, T: int, cams: list[str], cam: str, per_view: int) -> list[tuple[str, int]]:
    """Source (camera, frame) pairs for filling frame ``t`` of ``cam``: the same frame of the other views, and frames
    far from ``t`` (where the object was elsewhere) of every view."""
    far = np.unique(np.linspace(0, T - 1, per_view).round().astype(int))
    far = sorted(far, key=lambda s: -abs(s - t))[:per_view]
    out = [(c, t) for c in cams if c != cam]
    out += [(c, int(s)) for c in cams for s in far if s != t]
    return out


def compute_plates(
    ep, dilate_px: int = 3, reprojection_frames: int = 4, max_depth_m: float = 10.0, mesh=None
) -> dict:
    """Plates of every camera of an episode (``pose6daug.core.contract.Episode`` with frames); ``mesh``: the
    object's (trimesh, in the frame ``T_world_obj`` refers to), for the label check and the markers in front of
    it (:func:`label_check`; none without it)."""
    import cv2

    renderer = None
    if mesh is not None:
        from pose6daug.swap.raycast import MeshRenderer

        renderer = MeshRenderer(mesh)
        T_world_obj = ep.matrices("T_world_obj")

    cams = ep.cameras
    T = ep.n_frames
    H, W = ep.meta["image_size"]
    out, stats, labels, motion = {}, {}, {}, {}
    markers = {c: None for c in cams}
    for c in cams if renderer is not None else []:
        f = ep.frames[c]
        obj_depth = project_object(renderer, ep.K[c], ep.T_cam_world[c], T_world_obj, H, W)
        labels[c], markers[c] = label_check(f.seg, f.depth_m, obj_depth)
    clean = {
        c: (ep.frames[c].seg != LABEL_OBJECT)
        & (ep.frames[c].seg != LABEL_ROBOT)
        & (ep.frames[c].depth_m < max_depth_m)
        for c in cams
    }
    far_points: dict = {}
    for c in cams:
        f = ep.frames[c]
        # Colour and label travel together (4 channels), so filled pixels take their source's label.
        rgbl = np.concatenate([f.rgb, f.seg[..., None].astype(np.uint8)], -1)
        depth = f.depth_m.copy()
        hole = hole_masks(f.seg, dilate_px, markers[c])
        clean_c = clean[c] & ~hole
        method = np.zeros((T, H, W), np.uint8)
        fixed = np.allclose(ep.T_cam_world[c], ep.T_cam_world[c][0], atol=1e-9)
        motion[c] = scene_motion(f.seg, f.depth_m, fixed)
        todo = hole.copy()
        if fixed:
            filled = fill_temporal(rgbl, depth, todo, clean_c)
            method[filled] = TEMPORAL
            todo &= ~filled
        supports = ep.meta.get("supports", [])
        for t in np.flatnonzero(todo.any(axis=(1, 2))):
            limit = support_depth_limit(ep.K[c], ep.T_cam_world[c][t], supports, H, W) + 0.01
            ys, xs = np.nonzero(todo[t])
            box = (max(ys.min() - 3, 0), min(ys.max() + 4, H), max(xs.min() - 3, 0), min(xs.max() + 4, W))
            for sc, st in reprojection_sources(int(t), T, cams, c, reprojection_frames):
                if (sc, st) in far_points:
                    pts, col = far_points[(sc, st)]
                else:
                    src_mask = clean[sc][st] & ~hole_masks(ep.frames[sc].seg[st : st + 1], dilate_px)[0]
                    pts = unproject(ep.frames[sc].depth_m[st], ep.K[sc], ep.T_cam_world[sc][st], src_mask)
                    col = np.concatenate([ep.frames[sc].rgb[st], ep.frames[sc].seg[st][..., None]], -1)[src_mask]
                    if st != t:  # far-apart frames serve many targets: keep their points
                        far_points[(sc, st)] = pts, col
                c_img, z_img, hit = splat(pts, col, ep.K[c], ep.T_cam_world[c][t], H, W, box=box)
                take = todo[t] & hit & (z_img <= limit)
                rgbl[t][take] = c_img[take]
                depth[t][take] = z_img[take]
                method[t][take] = REPROJECTION
                todo[t] &= ~take
                if not todo[t].any():
                    break
        for t in np.flatnonzero(todo.any(axis=(1, 2))):
            m = todo[t].astype(np.uint8)
            rgbl[t, ..., :3] = cv2.inpaint(np.ascontiguousarray(rgbl[t, ..., :3]), m, 3, cv2.INPAINT_TELEA)
            rgbl[t, ..., 3][todo[t]] = LABEL_FIXTURE  # what is left is mostly counter and cabinet
            scene = (rgbl[t, ..., 3] != LABEL_OBJECT) & (rgbl[t, ..., 3] != LABEL_ROBOT)
            support_m = support_depth_limit(ep.K[c], ep.T_cam_world[c][t], supports, H, W)
            depth[t] = fill_hole_depth(depth[t], todo[t], scene, support_m)
            method[t][todo[t]] = INPAINT
        check_plate_depth(depth, f"{ep.dir}: plate of camera {c!r}")
        n = max(int(hole.sum()), 1)
        stats[c] = {
            "hole_pixels": int(hole.sum()),
            **{name: float((method == k).sum() / n) for k, name in FILL_METHODS.items()},
        }
        out[c] = {
            "rgb": rgbl[..., :3].copy(),
            "depth": depth,
            "seg": rgbl[..., 3].copy(),
            "hole": hole,
            "method": method,
        }
    return {"plates": out, "stats": stats, "labels": labels, "scene_motion": motion}


def write_plates(out_dir, result: dict, episode: str, params: dict, cpu_seconds: float | None = None) -> None:
    with atomic(out_dir, folder=True) as tmp:
        for c, arrays in result["plates"].items():
            save_npz(tmp / f"{c}.npz", **arrays)
        if result.get("model_xml"):
            (tmp / MODEL_FILE).write_text(result["model_xml"])
        write_json(
            tmp / "plates.json",
            {
                "episode": episode,
                "params": params,
                "fill_share": result["stats"],
                "labels": result.get("labels", {}),
                "scene_motion": result.get("scene_motion", {}),
                "model_render": result.get("model_render"),
                "cpu_seconds": cpu_seconds,
            },
        )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episode", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--dilate-px", type=int, default=3)
    ap.add_argument("--reprojection-frames", type=int, default=4)
    ap.add_argument("--model-render", action=argparse.BooleanOptionalAction, default=True,
                    help="with the episode's model: restore the robot the source hid, and take out its shadow")  # fmt: skip
    args = ap.parse_args(argv)
    configure_gl()  # before anything imports mujoco: the model's renders
    t0 = time.process_time()
    ep = load_episode(args.episode)
    params = {"dilate_px": args.dilate_px, "reprojection_frames": args.reprojection_frames}
    mesh = load_mesh_file(ep.dir / "object_mesh.glb")
    result = compute_plates(ep, **params, mesh=mesh)
    if args.model_render and has_model(ep):  # the robot where the source hid it; the source's shadow out
        result["model_xml"] = episode_model_xml(ep, mesh)
        result["model_render"] = restore_plate(ep, result["plates"], result["model_xml"])
        for c, s in result["model_render"].items():
            log.info("%s %s: %d robot pixels restored, %d relit", args.episode, c, *s.values())
    params["model_render"] = bool(args.model_render and has_model(ep))
    write_plates(args.out, result, ep.meta["episode"], params, time.process_time() - t0)
    for c, lab in result["labels"].items():
        if lab["min_agreement"] < 0.5:
            log.warning(
                "%s %s: the object's labels miss its projection at frame %d (agreement %.2f): a swap of this "
                "episode is rejected (swap.min_label_iou)", args.episode, c, lab["frame_of_min_agreement"],
                lab["min_agreement"],
            )  # fmt: skip
        log.info(
            "%s %s: object labels against its projection: IoU min %.2f (frame %d), median %.2f over %d frames; "
            "agreement within a pixel min %.2f", args.episode, c, lab["min_iou"], lab["frame_of_min"],
            lab["median_iou"] or 1.0, lab["frames_checked"], lab["min_agreement"],
        )  # fmt: skip
    for c, m in result["scene_motion"].items():
        if m["moving_pixels"]:
            log.warning("%s %s: %d pixels labelled background or fixture change depth by up to %.2f m in a static "
                        "camera", args.episode, c, m["moving_pixels"], m["max_change_m"])  # fmt: skip
    for c, s in result["stats"].items():
        log.info(
            "%s %s: %d hole pixels; temporal %.1f%%, reprojection %.1f%%, inpaint %.1f%%",
            args.episode,
            c,
            s["hole_pixels"],
            100 * s["temporal"],
            100 * s["reprojection"],
            100 * s["inpaint"],
        )
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
