"""Train a policy on a LeRobot dataset (rule ``train``, per named policy and seed).

Two regimes, as in the paper: from scratch on a dataset (e.g. original + augmented, Table 1), or continuing from a
base checkpoint on another dataset (e.g. augmented episodes only, Table 2).  ``--policy groot_style`` trains
:mod:`pose6daug.learn.modeling_groot`; ``--policy lerobot:<type>`` trains one of lerobot's own policies through its training entry
point (``lerobot-train``) on the same dataset.  The output folder holds ``checkpoint.pt`` (loads with
``weights_only=True``: config, normalisation, dataset, code version) and ``train.json`` (losses, CPU seconds).

    python -m pose6daug.learn.train --dataset results/datasets/swap --repo-id pose6daug/swap --seed 0 \\
        --params '{...}' --out results/policies/swap/0 [--init results/policies/base/0]
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import shutil
import subprocess
import sys
import time
from dataclasses import asdict, replace
from pathlib import Path

from pose6daug.core.io_utils import atomic, read_json, write_json
from pose6daug.core.settings import PolicyConfig
from pose6daug.core.state import ACTION, ENV_ACTION
from pose6daug.learn.lerobot_policy import check_lerobot_args, pretrained_dir
from pose6daug.learn.modeling_groot import load_arrays, load_checkpoint, save_checkpoint, train
from pose6daug.sim.expert import ExpertParams

log = logging.getLogger("pose6daug.learn.train")


def dataset_record(root: Path, repo_id: str) -> dict:
    src = read_json(root / "sources.json") if (root / "sources.json").exists() else {}
    return {
        "root": str(root),
        "repo_id": repo_id,
        "n_episodes": src.get("n_episodes"),
        "n_frames": src.get("n_frames"),
        "episodes": [r["folder"] for r in src.get("episodes", []) if r.get("included")],
    }


def train_groot_style(root: Path, repo_id: str, params: dict, seed: int, init_dir: Path | None, out: Path) -> dict:
    import numpy as np

    cfg = PolicyConfig.from_dict({**params, "seed": seed})
    t0 = time.process_time()
    arrays = load_arrays(
        root,
        repo_id,
        cfg.cameras,
        cfg.image_size,
        ACTION if cfg.action_space == "absolute" else ENV_ACTION,
        cfg.crop,
    )
    t_load = time.process_time() - t0
    cfg = replace(cfg, state_dim=arrays["state"].shape[1], action_dim=arrays["action"].shape[1])
    init = None
    if init_dir is not None:
        _, init = load_checkpoint(init_dir / "checkpoint.pt")
        base_cfg = PolicyConfig.from_dict(init["config"])
        arch = ("cameras", "image_size", "crop", "d_model", "n_heads", "n_layers", "chunk", "action_space", "state_dim",
                "action_dim")  # fmt: skip
        diff = [k for k in arch if getattr(base_cfg, k) != getattr(cfg, k)]
        if diff:
            raise ValueError(f"{init_dir}/checkpoint.pt: trained with another architecture ({diff} differ)")
    model, stats, losses = train(arrays, cfg, init)
    record = {
        "policy": "groot_style",
        "seed": seed,
        "regime": "finetune" if init_dir else "scratch",
        "init": str(init_dir) if init_dir else None,
        "config": params,
        "loss_first": float(np.mean(losses[:20])),
        "loss_last": float(np.mean(losses[-20:])),
        "losses": [round(x, 5) for x in losses],
        "cpu_seconds": {"load": t_load, "train": time.process_time() - t0 - t_load},
        "n_params": sum(p.numel() for p in model.parameters()),
    }
    dataset = dataset_record(root, repo_id)
    with atomic(out, folder=True) as tmp:
        save_checkpoint(tmp / "checkpoint.pt", model, stats, losses, dataset, {"regime": record["regime"]})
        write_json(tmp / "train.json", {**record, "dataset": dataset})
    return record


def train_lerobot(root: Path, repo_id: str, policy_type: str, params: dict, seed: int, out: Path) -> dict:
    """Train one of lerobot's policies with ``lerobot-train`` (offline); ``params`` become ``--key=value``."""
    tmp_out = out.parent / f".{out.name}.lerobot-{os.getpid()}"
    shutil.rmtree(tmp_out, ignore_errors=True)
    cmd = [
        sys.executable, "-m", "lerobot.scripts.lerobot_train", f"--dataset.repo_id={repo_id}",
        f"--dataset.root={root}", "--dataset.video_backend=pyav", f"--policy.type={policy_type}",
        "--policy.device=cpu", "--policy.push_to_hub=false", "--wandb.enable=false", f"--seed={seed}",
        f"--output_dir={tmp_out}",
    ]  # fmt: skip
    cmd += [f"--{k}={v}" for k, v in params.items()]
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled")
    t0 = time.time()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True)
    sys.stderr.write(proc.stdout[-20000:] + proc.stderr[-20000:])
    if proc.returncode != 0:
        shutil.rmtree(tmp_out, ignore_errors=True)
        raise RuntimeError(f"lerobot-train failed ({proc.returncode}); see the log above: {' '.join(cmd)}")
    record = {"policy": f"lerobot:{policy_type}", "seed": seed, "command": cmd, "wall_seconds": time.time() - t0}
    with atomic(out, folder=True) as tmp:
        shutil.move(str(tmp_out), tmp / "lerobot")
        write_json(tmp / "train.json", {**record, "dataset": dataset_record(root, repo_id)})
    return record


def write_expert(params: dict, seed: int, out: Path) -> dict:
    """The scripted expert as a policy folder: ``expert.json`` (its parameters), nothing trained; rollouts run
    :class:`pose6daug.sim.expert.ScriptedExpert` behind the same interface as the trained policies."""
    expert = ExpertParams(**params)
    record = {"policy": "expert", "seed": seed, "regime": "none", "params": asdict(expert), "dataset": None}
    with atomic(out, folder=True) as tmp:
        write_json(tmp / "expert.json", record)
    return record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", help="the LeRobot dataset folder (not for --policy expert)")
    ap.add_argument("--repo-id")
    ap.add_argument("--policy", default="groot_style", help="groot_style | lerobot:<type> | expert")
    ap.add_argument(
        "--params", default="{}", help="JSON: training.params or (lerobot:<type>) training.lerobot_args"
    )
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--init", default=None, help="a trained policy folder to continue from")
    ap.add_argument("--threads", type=int, default=1, help="CPU threads (the job's; params.threads wins)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    params = json.loads(args.params)
    out = Path(args.out)
    if args.policy == "expert":
        write_expert(params, args.seed, out)
        log.info("%s: the scripted expert (nothing to train)", out)
        return 0
    if not (args.dataset and args.repo_id):
        ap.error(f"--policy {args.policy} needs --dataset and --repo-id")
    root = Path(args.dataset)
    if args.policy == "groot_style":
        params.setdefault("threads", args.threads)
        rec = train_groot_style(root, args.repo_id, params, args.seed, Path(args.init) if args.init else None, out)
        log.info(
            "%s: loss %.4f -> %.4f, %.0f s CPU",
            out,
            rec["loss_first"],
            rec["loss_last"],
            rec["cpu_seconds"]["train"],
        )
    elif args.policy.startswith("lerobot:"):
        check_lerobot_args(params)
        if args.init:  # continue from the init policy's last checkpoint
            params.setdefault("policy.pretrained_path", str(pretrained_dir(args.init)))
        rec = train_lerobot(root, args.repo_id, args.policy.split(":", 1)[1], params, args.seed, out)
        log.info("%s: lerobot-train done in %.0f s", out, rec["wall_seconds"])
    else:
        raise ValueError(f"--policy must be 'groot_style', 'lerobot:<type>' or 'expert'. Got {args.policy!r}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
