"""lerobot's own policies (``training.policy: lerobot:<type>``): trained with ``lerobot-train`` on the same
dataset, where it leaves them, how the workflow's options for it are checked, and how a rollout runs one.

A rollout loads the policy as lerobot does (``<PolicyClass>.from_pretrained`` on the saved ``pretrained_model``
folder, with the pre- and post-processor pipelines saved beside it: renaming, batching, device, normalisation) and
asks it for one action per control step with ``select_action``; the policy's own action queue (e.g. ACT's
``n_action_steps``) decides when it predicts a new chunk, as in ``lerobot-eval``.  Importing this module is cheap:
lerobot and torch are imported when a policy is loaded.
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from pose6daug.core.io_utils import atomic, write_json
from pose6daug.core.settings import RolloutParams
from pose6daug.core.state import OBS_IMAGES, OBS_STATE, TASK_KEY, image_key, to_env_action
from pose6daug.learn.policies.base import TrainJob

log = logging.getLogger("pose6daug.learn.train")

# lerobot-train options the workflow sets itself (train_lerobot): the dataset, the policy
# type (training.policy), the seed (training.seeds) and the output folder (written atomically).
RESERVED_ARGS = ("dataset.repo_id", "dataset.root", "policy.type", "seed", "output_dir")


def check_lerobot_args(args: dict) -> None:
    """``training.lerobot_args``: refuse the options the workflow sets itself (cheap: nothing is imported)."""
    for key in args:
        if key in RESERVED_ARGS or key.startswith("config_path"):
            raise ValueError(
                f"training.lerobot_args.{key}: set by the workflow (dataset, training.policy, training.seeds, the "
                f"rule's output folder); remove it. Reserved: {', '.join(RESERVED_ARGS)}"
            )


def pretrained_dir(policy_dir) -> Path:
    """The ``pretrained_model`` folder of a policy trained by ``lerobot-train`` (its last checkpoint)."""
    path = Path(policy_dir) / "lerobot" / "checkpoints" / "last" / "pretrained_model"
    if not (path / "config.json").exists():
        raise FileNotFoundError(f"{policy_dir}: no lerobot checkpoint ({path}/config.json not found)")
    return path


def train_lerobot(job: TrainJob, policy_type: str, params: dict) -> dict:
    """Train one of lerobot's policies with ``lerobot-train`` (offline); ``params`` become ``--key=value``."""
    root, out = job.dataset, job.out
    tmp_out = out.parent / f".{out.name}.lerobot-{os.getpid()}"
    shutil.rmtree(tmp_out, ignore_errors=True)
    cmd = [
        sys.executable, "-m", "lerobot.scripts.lerobot_train", f"--dataset.repo_id={job.repo_id}",
        f"--dataset.root={root}", "--dataset.video_backend=pyav", f"--policy.type={policy_type}",
        "--policy.device=cpu", "--policy.push_to_hub=false", "--wandb.enable=false", f"--seed={job.seed}",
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
    record = {
        "policy": f"lerobot:{policy_type}",
        "seed": job.seed,
        "command": cmd,
        "wall_seconds": time.time() - t0,
    }
    with atomic(out, folder=True) as tmp:
        shutil.move(str(tmp_out), tmp / "lerobot")
        write_json(tmp / "train.json", {**record, "dataset": job.dataset_record()})
    return record


def train_policy(job: TrainJob) -> dict:
    """Rule ``train`` for ``lerobot:<type>``: ``job.params`` are ``training.lerobot_args``; with ``job.init``,
    ``lerobot-train`` continues from that policy's last checkpoint."""
    params = dict(job.params)
    check_lerobot_args(params)
    if job.init:
        params.setdefault("policy.pretrained_path", str(pretrained_dir(job.init)))
    rec = train_lerobot(job, job.variant, params)
    log.info("%s: lerobot-train done in %.0f s", job.out, rec["wall_seconds"])
    return rec


class LeRobotRunner:
    """A lerobot policy in the rollout loop: :meth:`act` gives the one action to execute now."""

    def __init__(self, policy_dir, task: str, device: str = "cpu"):
        from lerobot.configs.policies import PreTrainedConfig
        from lerobot.policies.factory import get_policy_class, make_pre_post_processors

        path = pretrained_dir(policy_dir)
        cfg = PreTrainedConfig.from_pretrained(path)
        cfg.device = device
        self.policy = get_policy_class(cfg.type).from_pretrained(path, config=cfg)
        self.policy.eval()
        self.pre, self.post = make_pre_post_processors(
            self.policy.config,
            pretrained_path=str(path),
            preprocessor_overrides={"device_processor": {"device": device}},
        )
        prefix = OBS_IMAGES + "."
        self.shapes = {k: tuple(f.shape) for k, f in cfg.input_features.items()}
        self.cameras = [k.removeprefix(prefix) for k in cfg.input_features if k.startswith(prefix)]
        self.task = task

    def env_action(self, action: np.ndarray, env) -> np.ndarray:
        """The env's OSC_POSE action for the dataset's ``action`` (an end-effector pose target), converted against
        the end-effector pose now."""
        return to_env_action(action, env.T_world_eef())

    def reset(self, env=None) -> None:
        self.policy.reset()
        self.pre.reset()
        self.post.reset()

    def observation(self, views: dict[str, np.ndarray], state: np.ndarray) -> dict:
        """lerobot's batch of one frame: images ``(1, 3, H, W) float32`` in [0, 1] at the policy's size (as its
        dataset decodes them), ``observation.state (1, 17)`` and the task string."""
        import cv2
        import torch

        obs = {}
        for c in self.cameras:
            _, H, W = self.shapes[image_key(c)]
            img = views[c]
            if img.shape[:2] != (H, W):
                img = cv2.resize(img, (W, H), interpolation=cv2.INTER_AREA)
            obs[image_key(c)] = torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1)[None].float() / 255
        obs[OBS_STATE] = torch.from_numpy(np.asarray(state, np.float32))[None]
        obs[TASK_KEY] = [self.task]
        return obs

    def act(self, views: dict[str, np.ndarray], state: np.ndarray) -> list[np.ndarray]:
        import torch

        with torch.inference_mode():
            action = self.post(self.policy.select_action(self.pre(self.observation(views, state))))
        return [action[0].detach().cpu().numpy().astype(np.float64)]


def make_runner(policy_dir, seed: int, params: RolloutParams) -> LeRobotRunner:
    import torch

    from pose6daug.sim.scene import TASK

    torch.manual_seed(seed)  # lerobot's policies that sample (diffusion, flow) draw from torch's global RNG
    return LeRobotRunner(policy_dir, TASK)
