"""Which learning rate fine-tunes the base policy (Table 2's protocol: the base checkpoint continued briefly on the
hard objects' augmented episodes alone), measured on a finished default run (``make run``).

For each rate, the base policy (``results/policies/base/0``) is fine-tuned with the product's own command
(``python -m pose6daug.learn.train --init ...``) for ``--steps`` steps with a linear warm-up and cosine decay on the
swap's hard-pair episodes alone (the dataset part ``results/dataset_parts/hard_pose6daug/0``), then rolled out
(``python -m pose6daug.learn.rollout``) on the hard objects (``results/hard/targets.json``) and on seen objects, at
rollout seeds the run's evaluation did not use.  The base policy itself is rolled out the same way (rate 0).
Prints one JSON object and writes it to ``--out``: per rate, the successes on the hard and on the seen objects and
the training loss at the start and end.

    python benchmarks/bench_finetune_lr.py --run /tmp/fresh --lrs 1e-3 3e-4 1e-4 --steps 400 \\
        --seen rs_can bottle_0 --n 8 --out benchmarks/results/finetune_lr.json
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path


def run(cmd: list[str], cwd: Path) -> None:
    subprocess.run(cmd, cwd=cwd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def rollouts(policy: Path, objects: list[str], run_dir: Path, params: dict, seed: int, tmp: Path) -> dict:
    import pandas as pd

    out = {}
    for o in objects:
        table = tmp / f"{policy.name}_{o}.parquet"
        run([sys.executable, "-m", "pose6daug.learn.rollout", "--policy", str(policy), "--object",
             str(run_dir / "results" / "objects" / o), "--seed", str(seed), "--params", json.dumps(params),
             "--out", str(table)], run_dir)  # fmt: skip
        df = pd.read_parquet(table)
        out[o] = [int(df["success"].sum()), len(df)]
    return out


def main(argv=None) -> int:
    from pose6daug.plan import jobs
    from pose6daug.plan.config import load_config

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--run", required=True, help="a finished default run's working directory")
    ap.add_argument("--lrs", type=float, nargs="+", default=[1e-3, 3e-4, 1e-4])
    ap.add_argument("--steps", type=int, default=400, help="fine-tuning steps (5%% of the base's 8000)")
    ap.add_argument("--warmup", type=int, default=40)
    ap.add_argument("--seen", nargs="+", default=["rs_can", "bottle_0"])
    ap.add_argument("--n", type=int, default=8, help="rollouts per object")
    ap.add_argument("--seed", type=int, default=500, help="rollout seed (not one of the run's evaluation.seeds)")
    ap.add_argument("--dataset", help="what to fine-tune on (default: the swap's hard-pair part); e.g. "
                    "results/datasets/original for the control")  # fmt: skip
    ap.add_argument("--no-base", action="store_true", help="skip the base policy's own rollouts")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    run_dir = Path(args.run).resolve()
    cfg = load_config(run_dir / "config.yaml")
    if args.seed in cfg["evaluation"]["seeds"]:
        ap.error(f"--seed {args.seed} is one of the run's evaluation.seeds")
    hard = json.loads((run_dir / "results" / "hard" / "targets.json").read_text())["hard"]
    part = run_dir / (args.dataset or "results/dataset_parts/hard_pose6daug/0")
    params = jobs.rollout_params(cfg) | {"n": args.n, "videos": 0}
    base = run_dir / "results" / "policies" / "base" / "0"
    result = {"run": str(run_dir), "dataset": str(part), "hard": hard, "seen": args.seen, "steps": args.steps,
              "warmup_steps": args.warmup, "rollout_seed": args.seed, "n_per_object": args.n, "rates": {}}  # fmt: skip
    git = ["git", "-C", str(Path(__file__).resolve().parent.parent)]
    result["commit"] = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    result["dirty"] = bool(subprocess.run([*git, "status", "--porcelain"], capture_output=True, text=True).stdout)
    result["run_commit"] = subprocess.run(["git", "-C", str(run_dir), "rev-parse", "HEAD"], capture_output=True,
                                          text=True).stdout.strip()  # fmt: skip
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        if not args.no_base:
            result["rates"]["0 (base)"] = {
                "hard": rollouts(base, hard, run_dir, params, args.seed, tmp),
                "seen": rollouts(base, args.seen, run_dir, params, args.seed, tmp),
            }
        for lr in args.lrs:
            pol = tmp / f"lr_{lr:g}"
            train = jobs.train_params(cfg, "base") | {"steps": args.steps, "lr": lr, "warmup_steps": args.warmup}
            run([sys.executable, "-m", "pose6daug.learn.train", "--dataset", str(part), "--repo-id",
                 "pose6daug/part" if "dataset_parts" in str(part) else jobs.repo_id(str(part)), "--seed", "0", "--params", json.dumps(train), "--out", str(pol), "--init",
                 str(base)], run_dir)  # fmt: skip
            rec = json.loads((pol / "train.json").read_text())
            result["rates"][f"{lr:g}"] = {
                "loss_first": rec["loss_first"],
                "loss_last": rec["loss_last"],
                "hard": rollouts(pol, hard, run_dir, params, args.seed, tmp),
                "seen": rollouts(pol, args.seen, run_dir, params, args.seed, tmp),
            }
            print(json.dumps({f"{lr:g}": result["rates"][f"{lr:g}"]}), flush=True)
    for r in result["rates"].values():
        for k in ("hard", "seen"):
            s, n = (sum(v[i] for v in r[k].values()) for i in (0, 1))
            r[f"{k}_success"] = s / n if n else None
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
