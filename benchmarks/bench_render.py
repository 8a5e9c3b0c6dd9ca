"""Render benchmark: what the robot's visual meshes cost a render pass, and what low-poly meshes save.

    python benchmarks/bench_render.py [--size 128] [--faces 40000 20000 10000 5000] [--repeat 5] [--frames 10]
        [--no-shadows] [--png /tmp/robot_mesh_compare.png]

Builds the Counter-to-Cabinet scene (default box object) with the robot's full visual meshes and with
``robot_visual: lowpoly`` at each ``--faces`` target (decimated meshes come from the cache of
:mod:`pose6daug.sim.robot_mesh`, made on a miss), and renders the cameras of ``scene.CAMERAS`` through
:class:`MultiCameraRenderer` as episodes do.  ``hidden`` is the full model with the robot's visual geoms moved out of
the rendered geom groups: the cost of everything but the robot.  Prints, per variant, the robot's visual faces
(unique meshes; rendered, a mesh counted per geom using it), the wall milliseconds per camera of an RGB pass and of
RGB + depth + segmentation (two passes), medians over ``--repeat`` rounds of ``--frames`` renders, variants interleaved
in each round so that load on the machine hits them alike; and the IoU of each camera's robot mask (label 1) with
the full robot's.  ``--png`` writes the views side by side (full row above, rows below per target).
"""

from __future__ import annotations

import argparse
import time

import mujoco  # noqa: E402
import numpy as np

from pose6daug.core.contract import LABEL_ROBOT
from pose6daug.core.settings import SceneParams
from pose6daug.sim.render import MultiCameraRenderer, geom_labels  # noqa: E402
from pose6daug.sim.scene import CAMERAS, make_env  # chooses MUJOCO_GL before mujoco is imported


def robot_visual_geoms(model: mujoco.MjModel) -> np.ndarray:
    labels = geom_labels(model)
    return np.flatnonzero((labels == LABEL_ROBOT) & (model.geom_group == 1))


def robot_faces(model: mujoco.MjModel) -> tuple[int, int]:
    """Faces of the robot's visual meshes: (unique meshes, rendered)."""
    g = robot_visual_geoms(model)
    g = g[model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH]
    meshes = model.geom_dataid[g]
    return int(model.mesh_facenum[np.unique(meshes)].sum()), int(model.mesh_facenum[meshes].sum())


def time_render(r: MultiCameraRenderer, data, frames: int, **kw) -> float:
    """Median wall milliseconds per camera over ``frames`` calls of ``r.render``."""
    ts = []
    for _ in range(frames):
        t0 = time.perf_counter()
        r.render(data, **kw)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)) * 1e3 / len(r.cam_ids)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--faces", type=int, nargs="*", default=[40000, 20000, 10000, 5000])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--frames", type=int, default=10)
    ap.add_argument("--shadows", action=argparse.BooleanOptionalAction, default=True)
    ap.add_argument("--png", default=None)
    args = ap.parse_args()

    variants = {"full": SceneParams()}
    variants.update(
        {f"lowpoly {f}": SceneParams(robot_visual="lowpoly", robot_visual_faces=f) for f in args.faces}
    )
    envs, renderers = {}, {}
    state = None
    for name, scene in variants.items():
        t0 = time.perf_counter()
        env = make_env(None, seed=0, scene=scene)
        env.reset()
        if state is None:  # a pose off the home posture, the same for every variant
            rng = np.random.default_rng(0)
            for _ in range(15):
                env.step(rng.uniform(-1, 1, env.action_dim))
            state = env.sim.get_state().flatten()
        env.sim.set_state_from_flattened(state)
        env.sim.forward()
        print(f"built {name}: {time.perf_counter() - t0:.2f} s")
        envs[name] = env
    for name, env in envs.items():
        renderers[name] = MultiCameraRenderer(
            env.sim.model._model, CAMERAS, args.size, args.size, shadows=args.shadows
        )
    full_model = envs["full"].sim.model._model
    hide = robot_visual_geoms(full_model)
    groups = full_model.geom_group[hide].copy()

    def run(name: str, **kw) -> float:
        if name == "hidden":
            full_model.geom_group[hide] = 5  # not among the rendered groups (0, 1, 2 off: 1 and 2 on)
            try:
                return time_render(renderers["full"], envs["full"].sim.data._data, args.frames, **kw)
            finally:
                full_model.geom_group[hide] = groups
        return time_render(renderers[name], envs[name].sim.data._data, args.frames, **kw)

    names = ["full", "hidden", *list(variants)[1:]]
    for name in names:  # warm-up
        run(name)
    rgb = {n: [] for n in names}
    full_pass = {n: [] for n in names}
    for _ in range(args.repeat):
        for n in names:
            rgb[n].append(run(n, segmentation=False, depth=False))
            full_pass[n].append(run(n))

    ref = renderers["full"].render(envs["full"].sim.data._data)
    print(
        f"\n{args.size}x{args.size}, cameras {list(CAMERAS)}, shadows {args.shadows}; "
        f"ms per camera (median of {args.repeat} x {args.frames})"
    )
    print(f"{'variant':<15}{'faces':>8}{'rendered':>10}{'RGB':>8}{'RGB+D+seg':>11}   robot mask IoU per camera")
    rows = []
    for n in names:
        uniq, rendered = robot_faces(envs[n].sim.model._model) if n != "hidden" else (0, 0)
        iou = ""
        if n not in ("full", "hidden"):
            out = renderers[n].render(envs[n].sim.data._data)
            ious = []
            for c in CAMERAS:
                a, b = ref[c][2] == LABEL_ROBOT, out[c][2] == LABEL_ROBOT
                ious.append(f"{c} {(a & b).sum() / max((a | b).sum(), 1):.3f}")
            iou = ", ".join(ious)
            rows.append(np.concatenate([out[c][0] for c in CAMERAS], 1))
        print(f"{n:<15}{uniq:>8}{rendered:>10}{np.median(rgb[n]):>8.1f}{np.median(full_pass[n]):>11.1f}   {iou}")
    if args.png:
        import imageio.v3 as iio

        top = np.concatenate([ref[c][0] for c in CAMERAS], 1)
        iio.imwrite(args.png, np.concatenate([top, *rows], 0))
        print(f"wrote {args.png}: rows full, " + ", ".join(list(variants)[1:]) + f"; columns {list(CAMERAS)}")
    for r in renderers.values():
        r.close()


if __name__ == "__main__":
    main()
