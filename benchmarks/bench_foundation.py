"""Foundation benchmark: scripted-expert success per category, simulation and rendering speed, cost per episode.

    python benchmarks/bench_foundation.py [--seeds 3] [--skip-success] [--out results/benchmarks/foundation.json]

Prints tables; numbers depend on the machine (2 CPU cores, Mesa's software rasteriser here).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

import pose6daug
from pose6daug.core import runtime
from pose6daug.objects.library import build_object, library_specs
from pose6daug.plan.config import load_config
from pose6daug.sim import jit


def build_library(cfg: dict, root: Path) -> dict[str, Path]:
    dirs = {}
    for obj_id, spec in library_specs(cfg["objects"]).items():
        d = Path("results/objects") / obj_id
        if not (d / "info.json").exists():
            d = root / obj_id
            build_object(spec, d)
        dirs[obj_id] = d
    return dirs


def expert_success(dirs: dict[str, Path], seeds: int) -> dict:
    from pose6daug.objects import load_object
    from pose6daug.sim.episode import attempt_seed, simulate
    from pose6daug.sim.expert import ScriptedExpert
    from pose6daug.sim.scene import make_env

    per_obj = {}
    for obj_id, d in dirs.items():
        info = load_object(d)
        env = make_env(d, seed=0)
        ok = 0
        for s in range(seeds):
            env.reseed_placement(attempt_seed(1000 + s, 0))
            env.reset()
            expert = ScriptedExpert()
            expert.reset(env)
            _, success = simulate(env, expert, horizon=600)
            ok += success
        env.close()
        per_obj[obj_id] = {"category": info.category, "split": info.split, "success": ok, "trials": seeds}
        print(f"  {obj_id:12s} {info.category:7s} {info.split:3s} {ok}/{seeds}", flush=True)
    return per_obj


def sim_speed(obj_dir: Path, steps: int = 300) -> float:
    from pose6daug.sim.scene import make_env

    env = make_env(obj_dir, seed=0)
    env.reset()
    env.step(np.zeros(env.action_dim))
    t = time.perf_counter()
    for _ in range(steps):
        env.step(np.zeros(env.action_dim))
    return steps / (time.perf_counter() - t)


def direct_render_speed(obj_dir: Path, size: int, frames: int = 30, shadows: bool = True) -> float:
    """Environment steps per second, each followed by 3 cameras of RGB + depth + segmentation (pose6daug.sim.render)."""
    from pose6daug.sim.render import MultiCameraRenderer
    from pose6daug.sim.scene import CAMERAS, make_env

    env = make_env(obj_dir, seed=0)
    env.reset()
    jit.ensure_jit_warm()
    with MultiCameraRenderer(env.sim.model._model, CAMERAS, size, size, shadows=shadows) as r:
        r.render(env.sim.data._data)
        t = time.perf_counter()
        for _ in range(frames):
            env.step(np.zeros(env.action_dim))
            r.render(env.sim.data._data)
        return frames / (time.perf_counter() - t)


def robosuite_render_speed(obj_dir: Path, size: int, frames: int = 30) -> float:
    """The same through robosuite's own camera observations (RGB + depth + class segmentation)."""
    import robosuite
    from robosuite.controllers import load_composite_controller_config

    from pose6daug.sim.scene import CAMERAS

    env = robosuite.make(
        "CounterToCabinet",
        robots="Panda",
        object_dir=str(obj_dir),
        controller_configs=load_composite_controller_config(controller="BASIC", robot="Panda"),
        has_renderer=False,
        has_offscreen_renderer=True,
        use_camera_obs=True,
        camera_names=list(CAMERAS.values()),
        camera_heights=size,
        camera_widths=size,
        camera_depths=True,
        camera_segmentations="class",
        ignore_done=True,
        hard_reset=False,
    )
    env.reset()
    env.step(np.zeros(env.action_dim))
    t = time.perf_counter()
    for _ in range(frames):
        env.step(np.zeros(env.action_dim))
    rate = frames / (time.perf_counter() - t)
    env.close()
    return rate


def episode_cost(cfg: dict, dirs: dict[str, Path], n: int) -> list[dict]:
    from pose6daug.sources.expert import record_episode

    out = []
    for ep_id, ep in list(cfg["episodes"].items())[:n]:
        spec = {
            "episode": ep_id,
            "object": ep["object"],
            "seed": ep["seed"],
            "fps": cfg["scene"]["fps"],
            "horizon": cfg["scene"]["horizon"],
            "max_attempts": cfg["scene"]["max_attempts"],
            "scene": cfg["scene"]["geometry"],
            "render": cfg["render"],
        }
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            meta = record_episode(spec, str(dirs[ep["object"]]), str(Path(tmp) / ep_id))
            wall = time.perf_counter() - t
        out.append({"episode": ep_id, "frames": meta["n_frames"], "wall_s": wall, **meta["cpu_seconds"]})
        print(
            f"  {ep_id}: {meta['n_frames']} frames, {wall:.1f} s wall (simulate {meta['cpu_seconds']['simulate']:.1f}"
            f" s, render {meta['cpu_seconds']['render']:.1f} s CPU)",
            flush=True,
        )
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="config.yaml")
    ap.add_argument("--seeds", type=int, default=3, help="expert trials per object")
    ap.add_argument("--episodes", type=int, default=2, help="episodes recorded for the cost measurement")
    ap.add_argument("--skip-success", action="store_true")
    ap.add_argument("--out", default="results/benchmarks/foundation.json")
    args = ap.parse_args()
    cfg = load_config(args.config)
    results: dict = {"gl_backend": runtime.configure_gl(), "version": pose6daug.__version__}
    with tempfile.TemporaryDirectory() as tmp:
        dirs = build_library(cfg, Path(tmp))
        probe = dirs.get("box_0", next(iter(dirs.values())))

        print("== Simulation and rendering speed (environment steps per second, 3 cameras)")
        results["sim_only_steps_per_s"] = sim_speed(probe)
        print(f"  no camera                          {results['sim_only_steps_per_s']:7.1f}")
        for size in (128, 256):
            for shadows in (True, False):
                key = f"direct_{size}{'' if shadows else '_noshadow'}"
                results[key] = direct_render_speed(probe, size, shadows=shadows)
                print(
                    f"  mujoco direct {size}x{size} rgb+depth+seg {'shadows' if shadows else 'no shadows':10s} "
                    f"{results[key]:7.1f}",
                    flush=True,
                )
            results[f"robosuite_{size}"] = robosuite_render_speed(probe, size)
            print(
                f"  robosuite path {size}x{size} rgb+depth+seg         {results[f'robosuite_{size}']:7.1f}",
                flush=True,
            )

        print("== Seconds per recorded episode (default config)")
        results["episodes"] = episode_cost(cfg, dirs, args.episodes)

        if not args.skip_success:
            print(f"== Scripted-expert success ({args.seeds} seeds per object)")
            per_obj = expert_success(dirs, args.seeds)
            results["expert"] = per_obj
            table = defaultdict(lambda: [0, 0])
            for r in per_obj.values():
                for key in (f"{r['category']}", f"split:{r['split']}"):
                    table[key][0] += r["success"]
                    table[key][1] += r["trials"]
            print("  category/split   success")
            for key, (ok, n) in sorted(table.items()):
                print(f"  {key:15s} {ok:3d}/{n:<3d} {100 * ok / n:5.1f}%")
            results["expert_by_group"] = {k: v[0] / v[1] for k, v in table.items()}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=2, default=float))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
