"""Train a policy on a LeRobot dataset (rule ``train``, per named policy and seed).

Two regimes, as in the paper: from scratch on a dataset (e.g. original + augmented, Table 1), or continuing from a
base checkpoint on another dataset (e.g. augmented episodes only, Table 2).  ``--policy`` names a policy type of
:mod:`pose6daug.learn.policies.registry`: ``gr00t_flow`` (the small GR00T-style flow-matching policy; ``checkpoint.pt``
loads with ``weights_only=True``: config, normalisation, dataset, code version), ``lerobot:<type>`` (one of
lerobot's own policies, through its training entry point ``lerobot-train``) or ``expert`` (the scripted expert,
nothing trained).  Every output folder holds ``train.json``: the policy type, and what the training did (losses,
CPU seconds).

    python -m pose6daug.learn.train --dataset results/datasets/swap --repo-id pose6daug/swap --seed 0 \\
        --params '{...}' --out results/policies/swap/0 [--init results/policies/base/0]
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from pose6daug.core import cli
from pose6daug.learn.policies.registry import POLICIES, TrainJob, get_policy

log = logging.getLogger("pose6daug.learn.train")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", help="the LeRobot dataset folder (not for --policy expert)")
    ap.add_argument("--repo-id")
    ap.add_argument("--policy", default="gr00t_flow", help=" | ".join(p.display() for p in POLICIES.values()))
    ap.add_argument("--params", default="{}", help="JSON: the policy type's parameters (training.params, ...)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--init", default=None, help="a trained policy folder to continue from")
    ap.add_argument("--threads", type=int, default=1, help="CPU threads (the job's; params.threads wins)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    try:
        policy = get_policy(args.policy)
    except ValueError as e:
        ap.error(str(e))
    if policy.needs_dataset and not (args.dataset and args.repo_id):
        ap.error(f"--policy {args.policy} needs --dataset and --repo-id")
    job = TrainJob(
        policy=args.policy,
        dataset=Path(args.dataset) if args.dataset else None,
        repo_id=args.repo_id,
        params=json.loads(args.params),
        seed=args.seed,
        init=Path(args.init) if args.init else None,
        threads=args.threads,
        out=Path(args.out),
    )
    policy.train(job)
    log.info("%s: policy %s written", job.out, args.policy)
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
