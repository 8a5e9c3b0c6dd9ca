"""Swap benchmark: the CPU seconds of one whole swap job (one augmented episode, writing included) and where they go.

    taskset -c 0 python benchmarks/bench_swap.py [--episode results/episodes/ep000] [--target results/objects/jar_3]
        [--seed 0] [--repeat 3] [--plates] [--params '{"renderer": "raycast"}']

(``taskset`` pins it to one core: open3d casts rays on every core, and ``time.process_time`` counts them all.)

Needs an episode with its poses and plates (a default run: ``results/poses/{ep}``, ``results/plates/{ep}`` beside
the episode).  Runs ``augment_episode`` ``--repeat`` times into a temporary folder and prints, per run, the CPU
seconds of every stage of the path the swap takes: the plan and the grasp checks (before anything is built), the
physics check (its environment, its replay), the frames and plates loaded, the renderer built, the render with its
relighting and compositing, and the writing; the whole call, the job's own figure (``job.json``), and valid
episodes per core-hour.  The first run of a process pays for what the process loads once (numba's compiled
controller from its cache, MuJoCo's GL context): a job pays it too, so run 0 is a job's figure and the later runs
a batch job's.  ``--plates`` adds the plate cost per episode (shared by every target and seed of the episode).
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")

# (module, attribute, label): each is timed, CPU seconds, wherever it is called from; indented labels are parts of
# the one above.
TIMED = [
    ("pose6daug.swap.augment", "plan_target", "load episode, plan"),
    ("pose6daug.swap.augment", "grasp_checks", "grasp checks"),
    ("pose6daug.swap.augment", "physics_check", "physics check"),
    ("pose6daug.swap.augment", "target_env", "  build its environment"),
    ("pose6daug.swap.augment", "physics_replay", "  replay"),
    ("pose6daug.swap.augment", "load_frames", "load frames"),
    ("pose6daug.swap.augment", "load_plates", "load plates"),
    ("pose6daug.swap.mjrender", "ModelRenderer.__init__", "build the model (MuJoCo)"),
    ("pose6daug.swap.augment", "render_composite_mujoco", "render (MuJoCo)"),
    ("pose6daug.swap.mjrender", "repaint_robot", "  robot re-drawn (retargeted fingers)"),
    ("pose6daug.swap.mjrender", "render_target", "  target and scene passes"),
    ("pose6daug.swap.mjrender", "relight", "  relight"),
    ("pose6daug.swap.mjrender", "composite", "  composite"),
    ("pose6daug.swap.augment", "render_composite", "render (ray caster)"),
    ("pose6daug.swap.raycast", "MeshRenderer.render", "  ray cast + shading"),
    ("pose6daug.swap.augment", "composite", "  composite"),
    ("pose6daug.swap.augment", "write_augmented_files", "write"),
    ("pose6daug.core.contract", "save_npz", "  frames (.npz)"),
    ("pose6daug.core.contract", "write_preview", "  preview.mp4"),
]


def _timed(acc: dict, label: str, f):
    @functools.wraps(f)
    def run(*a, **k):
        t0 = time.process_time()
        try:
            return f(*a, **k)
        finally:
            acc[label] = acc.get(label, 0.0) + time.process_time() - t0

    return run


def instrument(acc: dict) -> None:
    import importlib

    for module, attr, label in TIMED:
        owner = importlib.import_module(module)
        *path, name = attr.split(".")
        for p in path:
            owner = getattr(owner, p)
        if hasattr(owner, name):
            setattr(owner, name, _timed(acc, label, getattr(owner, name)))


def main() -> None:
    import pose6daug  # before mujoco
    from pose6daug.core.settings import SwapParams
    from pose6daug.swap.augment import augment_episode

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episode", default="results/episodes/ep000")
    ap.add_argument("--target", default="results/objects/jar_3")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--plates", action="store_true", help="also time the plates of the episode")
    ap.add_argument("--params", default="{}", help="swap parameters over the defaults, as JSON")
    args = ap.parse_args()
    params = SwapParams.from_dict(json.loads(args.params))
    ep_dir = Path(args.episode)
    results = ep_dir.parent.parent
    poses, plates = results / "poses" / ep_dir.name, results / "plates" / ep_dir.name
    print(f"{ep_dir} -> {Path(args.target).name}, seed {args.seed}; {len(os.sched_getaffinity(0))} core(s)")
    print(f"(pose6daug from {Path(pose6daug.__file__).parent})")
    import trimesh  # noqa: F401  (imports are the process's cost, not the episode's)

    from pose6daug.sim import replay  # noqa: F401

    acc: dict = {}
    instrument(acc)
    for run in range(args.repeat):
        acc.clear()
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.process_time()
            res = augment_episode(ep_dir, poses, plates, args.target, args.seed, params, Path(tmp) / "out")
            total = time.process_time() - t0
            job = Path(tmp) / "out" / "job.json"
            job_s = f"{json.loads(job.read_text())['cpu_seconds']:.2f} s" if job.exists() else "-"
        top = sum(v for k, v in acc.items() if not k.startswith(" "))
        print(f"run {run}: whole call {total:.2f} CPU s (job.json {job_s}), valid {res['qc']['pass']}")
        for k, v in acc.items():
            print(f"    {k:24s} {v:5.2f}")
        print(f"    {'other (QC, meta, JSON)':24s} {total - top:5.2f}")
        if res["qc"]["pass"]:
            print(f"    -> {3600 / total:.0f} valid episodes per core-hour")
    if args.plates:
        from pose6daug.core.contract import load_episode
        from pose6daug.swap.plates import compute_plates

        ep = load_episode(ep_dir)
        t0 = time.process_time()
        compute_plates(ep)
        print(f"plates: {time.process_time() - t0:.1f} CPU s per episode (shared by its targets and seeds)")


if __name__ == "__main__":
    main()
