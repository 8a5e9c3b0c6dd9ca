"""What each method's ``job.json`` leaves out of its CPU time, on real clocks: per method, the CPU seconds of the
whole call (``time.process_time`` around it, in this process, imports done), the seconds ``job.json`` records, and
the difference (closing the simulator after ``job.json``, and the like).  A process's start and imports are not in
either figure; the quality table adds the shared stages (poses, plates) to each method.

    python benchmarks/bench_job_cost.py --workdir <a working directory where the test preset ran>
    python benchmarks/bench_job_cost.py            # runs the test preset in a temporary directory first
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def timed(f, *args) -> tuple[object, float]:
    t0 = time.process_time()
    res = f(*args)
    return res, time.process_time() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--workdir", help="a working directory where `--config preset=test` ran up to the plates")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    tmp = None
    if args.workdir is None:
        tmp = tempfile.mkdtemp(prefix="bench_job_cost-")
        args.workdir = tmp
        targets = ["results/plates/t000", "results/objects/rs_can", "results/objects/box_0"]
        cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", tmp, "--cores", "2",
               "--config", "preset=test", "--quiet", *targets]  # fmt: skip
        subprocess.run(cmd, check=True)
    from pose6daug.baselines.edit2d import edit_episode
    from pose6daug.baselines.mimicgen import run_attempt
    from pose6daug.core.settings import MimicGenParams, SwapParams
    from pose6daug.swap.augment import augment_episode

    wd = Path(args.workdir) / "results"
    ep, poses, plates = wd / "episodes" / "t000", wd / "poses" / "t000", wd / "plates" / "t000"
    out = Path(tempfile.mkdtemp(prefix="bench_job_cost-out-"))
    calls = {
        "pose6daug": lambda k: augment_episode(
            ep, poses, plates, wd / "objects" / "rs_can", 0, SwapParams(), out / f"swap{k}"
        ),  # fmt: skip
        "edit2d": lambda k: edit_episode(
            ep, poses, plates, wd / "objects" / "rs_can", 0, SwapParams(), out / f"edit{k}"
        ),  # fmt: skip
        "mimicgen": lambda k: run_attempt(
            ep,
            poses,
            wd / "objects" / "box_0",
            0,
            MimicGenParams(action_noise=0.0, rotation_deg=0.0, shift_m=0.0, flip_prob=0.0),
            out / f"mg{k}",
        ),  # fmt: skip
    }
    folder = {"pose6daug": "swap", "edit2d": "edit", "mimicgen": "mg"}
    print(f"{'method':10s} {'call CPU s':>11s} {'job.json s':>11s} {'left out s':>11s}")
    for method, call in calls.items():
        for k in range(args.repeats):
            _, cpu = timed(call, k)
            job = json.loads((out / f"{folder[method]}{k}" / "job.json").read_text())
            print(f"{method:10s} {cpu:11.3f} {job['cpu_seconds']:11.3f} {cpu - job['cpu_seconds']:11.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
