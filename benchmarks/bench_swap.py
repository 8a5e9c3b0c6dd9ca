"""Swap benchmark: composited view-frames per second per core, and where the time goes.

    taskset -c 0 python benchmarks/bench_swap.py [--episode results/episodes/ep000] [--target results/objects/jar_3]

(``taskset`` pins it to one core: open3d's ray casting is multi-threaded.)

Needs a finished default run (episode, poses, plates).  Times on one core: ray casting (open3d), shading (texture
lookup and lighting), compositing, and the plate cost per episode.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("OMP_NUM_THREADS", "1")


def main() -> None:
    import trimesh

    from pose6daug.core.contract import load_episode
    from pose6daug.swap.composite import composite
    from pose6daug.swap.plates import compute_plates
    from pose6daug.swap.poses import load_poses
    from pose6daug.swap.raycast import MeshRenderer

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episode", default="results/episodes/ep000")
    ap.add_argument("--target", default="results/objects/jar_3")
    args = ap.parse_args()
    ep_dir = Path(args.episode)
    ep = load_episode(ep_dir)
    name = ep_dir.name
    T_obj, _ = load_poses(ep_dir.parent.parent / "poses" / name)
    plates = {c: dict(np.load(ep_dir.parent.parent / "plates" / name / f"{c}.npz")) for c in ep.cameras}
    mesh = trimesh.load(Path(args.target) / "mesh.glb", force="mesh", process=False)
    r = MeshRenderer(mesh)
    H, W = ep.meta["image_size"]
    n = 0
    t_cast = t_comp = 0.0
    t0 = time.perf_counter()
    for c in ep.cameras:
        for t in range(ep.n_frames):
            a = time.perf_counter()
            rgb, depth, mask = r.render(ep.K[c], ep.T_cam_world[c][t], T_obj[t], H, W)
            b = time.perf_counter()
            composite(plates[c]["rgb"][t], plates[c]["depth"][t], plates[c]["seg"][t], rgb, depth, mask)
            t_comp += time.perf_counter() - b
            t_cast += b - a
            n += 1
    total = time.perf_counter() - t0
    # Ray casting alone (the same rays, no shading) to split the render time.
    import open3d as o3d

    from pose6daug.core.geometry import inv_T

    v, u = np.mgrid[0:H, 0:W]
    t_ray = 0.0
    for t in range(0, ep.n_frames, 4):
        d_cam = np.stack([u, v, np.ones_like(u)], -1).reshape(-1, 3) @ np.linalg.inv(ep.K["left"]).T
        T_oc = inv_T(ep.T_cam_world["left"][t] @ T_obj[t])
        rays = np.concatenate([np.broadcast_to(T_oc[:3, 3], d_cam.shape), d_cam @ T_oc[:3, :3].T], 1)
        a = time.perf_counter()
        r.scene.cast_rays(o3d.core.Tensor(rays.astype(np.float32)))
        t_ray += time.perf_counter() - a
    t_ray /= len(range(0, ep.n_frames, 4))
    # Writing: compressed frames of all views and the side-by-side preview.
    import tempfile

    from pose6daug.core.video import write_preview

    with tempfile.TemporaryDirectory() as tmp:
        a = time.perf_counter()
        for c in ep.cameras:
            f = ep.frames[c]
            np.savez_compressed(Path(tmp) / f"{c}.npz", rgb=f.rgb, depth=f.depth_m, seg=f.seg)
        t_npz = time.perf_counter() - a
        a = time.perf_counter()
        write_preview(Path(tmp) / "p.mp4", [ep.frames[c].rgb for c in ep.cameras] * 2, ep.meta["fps"])
        t_mp4 = time.perf_counter() - a
    t1 = time.perf_counter()
    compute_plates(ep)
    t_plates = time.perf_counter() - t1
    print(f"{n} view-frames at {W}x{H}, {len(os.sched_getaffinity(0))} core(s) available")
    print(
        f"  render (ray cast + shading): {t_cast / n * 1000:6.2f} ms per view-frame, of which the open3d ray cast "
        f"{t_ray * 1000:.2f} ms"
    )
    print(f"  composite:                   {t_comp / n * 1000:6.2f} ms per view-frame")
    print(f"  swap, plates excluded:       {n / total:7.1f} view-frames/s")
    print(f"  writing one augmented episode: frames {t_npz:.1f} s (compressed npz), preview {t_mp4:.1f} s")
    print(
        f"  plates: {t_plates:.1f} s per episode; swap with plates amortised over 1 target: "
        f"{n / (total + t_plates):7.1f} view-frames/s, over 10 targets: {n / (total + t_plates / 10):7.1f}"
    )


if __name__ == "__main__":
    main()
