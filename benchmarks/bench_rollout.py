"""Rollout benchmark: the CPU seconds of a rollout job and where they go, per rollout.

    taskset -c 0 python benchmarks/bench_rollout.py --policy results/policies/base/0 \\
        --object results/objects/jar_3 [--n 2] [--horizon 400] [--seed 0] [--env-step]

Runs ``run_rollouts`` (the rule ``rollout``'s job) with the given settings over the defaults of section
``evaluation.params`` and prints, per rollout, the CPU seconds of stepping the scene (physics and the arm's
controller), rendering the policy's views and building its state (``observe``), the policy's inference
(``runner.act``), and the job's set-up and writing (environment, renderer, parquet and videos), with rollouts per
core-hour.  ``--env-step`` steps through robosuite's own ``env.step`` instead of ``pose6daug.sim.osc.env_step``: the figure before it, and a check that the outcomes are the same.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

from bench_swap import _timed  # beside this script

os.environ.setdefault("OMP_NUM_THREADS", "1")


def main() -> None:
    import pose6daug  # noqa: F401  (before mujoco)
    from pose6daug.core.settings import RolloutParams
    from pose6daug.learn import rollout
    from pose6daug.learn.policies import registry

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", required=True)
    ap.add_argument("--object", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n", type=int, default=2)
    ap.add_argument("--horizon", type=int, default=400)
    ap.add_argument(
        "--env-step", action="store_true", help="step through robosuite's env.step (the figure before)"
    )
    args = ap.parse_args()
    acc: dict = {}
    lean = rollout.env_step
    rollout.env_step = (lambda env: env.step) if args.env_step else lean
    make_step = rollout.env_step
    rollout.env_step = lambda env: _timed(acc, "step (physics, controller)", make_step(env))
    rollout.observe = _timed(acc, "observe (render, state)", rollout.observe)
    load_runner = registry.load_runner

    def timed_runner(*a, **k):
        runner = load_runner(*a, **k)
        runner.act = _timed(acc, "policy (act)", runner.act)
        return runner

    rollout.load_runner = timed_runner
    params = RolloutParams.from_dict({"n": args.n, "horizon": args.horizon, "videos": 0})
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.process_time()
        df = rollout.run_rollouts(args.policy, args.object, args.seed, params, Path(tmp) / "r.parquet")
        total = time.process_time() - t0
    steps = int(df["steps"].sum())
    print(f"{args.policy} on {Path(args.object).name}: {args.n} rollouts, {steps} steps, "
          f"{'env.step' if args.env_step else 'sim.osc.env_step'}; {len(os.sched_getaffinity(0))} core(s)")  # fmt: skip
    for k, v in acc.items():
        print(f"    {k:28s} {v / args.n:6.2f} s per rollout ({1000 * v / max(steps, 1):5.2f} ms per step)")
    print(f"    {'set-up, writing, other':28s} {(total - sum(acc.values())) / args.n:6.2f} s per rollout")
    print(f"    -> {3600 * args.n / total:.0f} rollouts per core-hour ({total:.1f} CPU s for the job)")
    cols = ["rollout", "success", "steps", "stop", "final_object_xyz"]
    print(json.dumps(df[cols].to_dict("records")))


if __name__ == "__main__":
    main()
