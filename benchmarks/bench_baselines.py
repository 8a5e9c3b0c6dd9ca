"""Cost, yield and quality of the swap against the baselines on the same (episode, target) pairs.

Runs (or reuses) the workflow up to ``results/report/augmentation_quality.md`` and prints, per method: attempts,
valid episodes, yield, seconds per valid episode (measured two ways: the CPU time each job records in its
``job.json``, all threads, from the start of the episode's work to its last file, so writing is included; and each
job's wall time from Snakemake's benchmark files, process start and imports included; Snakemake's sampled
``cpu_time`` misses the end of short jobs, so it is not used), the swap's valid episodes per core-hour, its
advantage over the MimicGen-style baseline per valid episode (target: at least 5x cheaper), and the quality table.

    python benchmarks/bench_baselines.py                    # the default config (config.yaml)
    python benchmarks/bench_baselines.py --configfile my.yaml --cores 8
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import pandas as pd

REPO = Path(__file__).resolve().parent.parent
RULE_OF = {"pose6daug": "augment", "mimicgen": "mimicgen", "edit2d": "edit2d"}
FOLDER_OF = {"pose6daug": "augmented", "mimicgen": "baselines/mimicgen", "edit2d": "baselines/edit2d"}


def job_wall(results: Path, method: str, ep: str, target: str, seed: str) -> float | None:
    tsv = results / "benchmarks" / RULE_OF[method] / ep / target / f"{seed}.tsv"
    if not tsv.exists():
        return None
    return float(pd.read_csv(tsv, sep="\t")["s"].iloc[-1])


def shared_cpu(results: Path, method: str, ep: str) -> float:
    """CPU seconds of the per-episode stages a method needs (poses; plates for the image methods)."""
    files = [results / "poses" / ep / "poses.json"] + (
        [] if method == "mimicgen" else [results / "plates" / ep / "plates.json"]
    )
    return sum(float(json.loads(f.read_text()).get("cpu_seconds") or 0.0) for f in files if f.exists())


def shared_wall(results: Path, method: str, ep: str) -> float:
    rules = ["poses"] + ([] if method == "mimicgen" else ["plates"])
    total = 0.0
    for r in rules:
        tsv = results / "benchmarks" / r / f"{ep}.tsv"
        if tsv.exists():
            total += float(pd.read_csv(tsv, sep="\t")["s"].iloc[-1])
    return total


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--configfile", default=None)
    ap.add_argument("--cores", default="2")
    ap.add_argument("--no-run", action="store_true", help="only read the existing results/")
    ap.add_argument("--workdir", default=str(REPO), help="the workflow's working directory (holds results/)")
    args = ap.parse_args(argv)
    if not args.no_run:
        cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"), "--cores", args.cores]
        cmd += ["results/report/augmentation_quality.md"]
        if args.configfile:
            cmd += ["--configfile", args.configfile]
        subprocess.run(cmd, cwd=args.workdir, check=True)
    results = Path(args.workdir) / "results"
    rows = []
    for method, folder in FOLDER_OF.items():
        for path in sorted((results / folder).glob("*/*/*/job.json")):
            job = json.loads(path.read_text())
            ep, target, seed = path.parent.relative_to(results / folder).parts
            rows.append(
                {
                    "method": method,
                    "episode": ep,
                    "target": target,
                    "seed": seed,
                    "valid": bool(job["valid"]),
                    "job_cpu_s": float(job["cpu_seconds"]),
                    "wall_s": job_wall(results, method, ep, target, seed),
                    "shared_wall_s": shared_wall(results, method, ep),
                    "shared_job_cpu_s": shared_cpu(results, method, ep),
                }
            )
    df = pd.DataFrame(rows)
    pairs = {m: set(map(tuple, g[["episode", "target"]].values)) for m, g in df.groupby("method")}
    common = set.intersection(*pairs.values())
    df = df[[(e, t) in common for e, t in df[["episode", "target"]].values]]
    print(f"{len(common)} (episode, target) pairs common to {sorted(pairs)}")
    summary = {}
    for m, g in df.groupby("method"):
        n_valid = int(g["valid"].sum())
        shared_job = g.groupby("episode")["shared_job_cpu_s"].first().sum()
        shared_wall_s = g.groupby("episode")["shared_wall_s"].first().sum()
        s = {
            "attempted": len(g),
            "valid": n_valid,
            "yield": n_valid / len(g),
            "job_cpu_s_per_valid": g["job_cpu_s"].sum() / n_valid if n_valid else float("inf"),
            "job_cpu_s_per_valid_incl_shared": (g["job_cpu_s"].sum() + shared_job) / n_valid
            if n_valid
            else float("inf"),
            "wall_s_per_valid": g["wall_s"].sum() / n_valid if n_valid else float("inf"),
            "wall_s_per_valid_incl_shared": (g["wall_s"].sum() + shared_wall_s) / n_valid
            if n_valid
            else float("inf"),
        }
        summary[m] = s
    table = pd.DataFrame(summary).T
    with pd.option_context("display.width", 200, "display.max_columns", 20, "display.precision", 2):
        print(table)
    if "pose6daug" in summary:
        swap = summary["pose6daug"]
        print(
            f"swap: {3600 / swap['job_cpu_s_per_valid']:.0f} valid episodes per core-hour (job.json CPU, writing "
            f"included; goal 2000), {3600 / swap['job_cpu_s_per_valid_incl_shared']:.0f} with poses and plates"
        )
    if "pose6daug" in summary and "mimicgen" in summary:
        for k in (
            "job_cpu_s_per_valid",
            "job_cpu_s_per_valid_incl_shared",
            "wall_s_per_valid",
            "wall_s_per_valid_incl_shared",
        ):
            ratio = summary["mimicgen"][k] / summary["pose6daug"][k]
            verdict = "meets" if ratio >= 5 else "misses"
            print(f"MimicGen-style / swap, {k}: {ratio:.1f}x ({verdict} the 5x target)")
        per_target = summary["pose6daug"]["job_cpu_s_per_valid"]
        shared = summary["pose6daug"]["job_cpu_s_per_valid_incl_shared"] - per_target
        n_pairs = df[df.method == "pose6daug"].groupby("episode").size().mean()
        for n in (2, 4, 8, 16, 32):  # plates and poses amortised over n (target, seed) pairs per source episode
            ratio = summary["mimicgen"]["job_cpu_s_per_valid"] / (per_target + shared * n_pairs / n)
            print(f"  with {n:2d} (target, seed) pairs per source episode: {ratio:.1f}x (job CPU, incl. shared)")
    print()
    print((results / "report" / "augmentation_quality.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
