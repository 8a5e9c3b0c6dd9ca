"""Rollouts of a trained policy in the Counter-to-Cabinet scene (rule ``rollout``, per policy, object and seed).

The policy is in the loop, loaded by the type its folder records (:func:`pose6daug.learn.policies.registry.load_runner`):
the gr00t_flow policy sees, every ``replan`` steps, its RGB views (rendered at the dataset's size, cropped and
resized as in training) and the robot state, and predicts an action chunk whose first ``replan`` actions are
executed; a lerobot policy (``lerobot:<type>``) is run through lerobot's own API and observes every step; the
scripted expert (``kind: expert``), the oracle of the evaluation path, reads the simulator through the same loop.
The state is built by :func:`pose6daug.core.state.robot_state`, as the datasets build it.  Success is the scene's
RoboCasa rule (the object's bounding box inside the cabinet interior, the gripper open and away), checked every
step; a rollout stops at success or at the horizon, and records how far it got (:class:`TaskProgress`: grasped,
lifted, reached the cabinet).  With ``early_stop``, a rollout also stops once the object can no longer reach the
cabinet (it fell off the counter or was knocked over: ``stop`` says why a rollout ended).  Only RGB is rendered (no
depth read-back, no segmentation pass), with one renderer for all rollouts of the job.  The scene steps as
``env.step`` does, bit for bit, without robosuite's per-step overhead (:func:`pose6daug.sim.osc.env_step`).

    python -m pose6daug.learn.rollout --policy results/policies/swap/0 --object results/objects/jar_3 --seed 0 \\
        --params '{"n": 2, "horizon": 400}' --out results/rollouts/swap/0/jar_3/0.parquet
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path

import numpy as np

from pose6daug.core import cli
from pose6daug.core.io_utils import atomic
from pose6daug.core.settings import RolloutParams, SceneParams
from pose6daug.core.video import write_preview
from pose6daug.learn.policies.registry import load_runner
from pose6daug.objects import load_object
from pose6daug.sim.episode import observed_state
from pose6daug.sim.osc import env_step
from pose6daug.sim.render import MultiCameraRenderer
from pose6daug.sim.scene import CAMERAS, make_env

log = logging.getLogger("pose6daug.learn.rollout")


def rollout_seed(seed: int, k: int) -> int:
    return int(np.random.SeedSequence([seed, k, 11]).generate_state(1)[0])


class TaskProgress:
    """How far a rollout got, stage by stage (ever, not only at the end): grasped (robosuite's grasp test), lifted
    (grasped with the object ``lift_m`` above where it started), in the cabinet; success is the task's own rule.
    Where success is rare, these tell policies apart and show where they fail."""

    lift_m = 0.05

    def __init__(self, env):
        self.z0 = float(env.T_world_obj()[2, 3])
        self.grasped = self.lifted = self.in_cabinet = False
        self.max_lift_m = 0.0

    def update(self, env) -> None:
        lift = float(env.T_world_obj()[2, 3]) - self.z0
        grasped = env.is_grasped()
        self.max_lift_m = max(self.max_lift_m, lift)
        self.grasped |= grasped
        self.lifted |= grasped and lift >= self.lift_m
        self.in_cabinet |= env.object_in_cabinet()

    def record(self) -> dict:
        return {"grasped": self.grasped, "lifted": self.lifted, "reached_cabinet": self.in_cabinet,
                "max_lift_m": self.max_lift_m}  # fmt: skip


def observe(env, renderer, cameras) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """What a policy sees now: each camera's RGB view ``(H, W, 3) uint8`` at the render size (nothing is rendered
    for a policy without cameras), and ``observation.state``, built from the env as the datasets build it from the
    recorded columns."""
    if not cameras:
        return {}, observed_state(env)
    out = renderer.render(env.sim.data._data, segmentation=False, depth=False)
    return {c: out[c][0] for c in cameras}, observed_state(env)


def run_rollouts(policy_dir, object_dir, seed: int, params: RolloutParams, out_path):
    import pandas as pd
    import torch

    torch.set_num_threads(1)  # one core per rollout job; results do not depend on the machine's core count
    runner = load_runner(policy_dir, seed, params)
    info = load_object(object_dir)
    env = make_env(
        object_dir,
        seed=seed,
        horizon=params.horizon + 10,
        scene=SceneParams.from_dict(params.scene),
        control_freq=params.fps,
    )
    env.reset()
    env_step(env)(np.zeros(env.action_dim))  # compiles the controllers' jitted code before a GL context exists
    rows, videos = [], []
    cams = {c: CAMERAS[c] for c in runner.cameras}
    with MultiCameraRenderer(
        env.sim.model._model,
        cams,
        params.width,
        params.height,
        shadows=params.shadows,
        reflections=params.reflections,
    ) as r:
        for k in range(params.n):
            t0 = time.process_time()
            env.reseed_placement(rollout_seed(seed, k))
            env.reset()
            step = env_step(env)  # robosuite's controllers are new at every reset
            runner.reset(env)
            progress = TaskProgress(env)
            frames, success, t, chunk, stop = [], False, 0, [], "horizon"
            while t < params.horizon:
                if not chunk:
                    views, state = observe(env, r, runner.cameras)
                    chunk = list(runner.act(views, state))
                    if k < params.videos and views and t % params.replan == 0:
                        frames.append(views)
                step(runner.env_action(chunk.pop(0), env))
                t += 1
                progress.update(env)
                if env.is_success():
                    success, stop = True, "success"
                    break
                if params.early_stop and (lost := env.lost_object()):
                    stop = lost
                    break
            if k < params.videos and frames:
                videos.append([np.stack([f[c] for f in frames]) for c in runner.cameras])
            T = env.T_world_obj()
            rows.append(
                {
                    "rollout": k,
                    "seed": seed,
                    "placement_seed": rollout_seed(seed, k),
                    "object_id": info.id,
                    "object_category": info.category,
                    "object_split": info.split,
                    "success": success,
                    "steps": t,
                    "stop": stop,
                    "object_in_cabinet": bool(env.object_in_cabinet()),
                    **progress.record(),
                    "final_object_xyz": T[:3, 3].tolist(),
                    "cpu_seconds": time.process_time() - t0,
                }
            )
            log.info("rollout %d: %s after %d steps (%s)", k, "success" if success else "failure", t, stop)
    env.close()
    df = pd.DataFrame(rows)
    df["policy"] = str(policy_dir)
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    for k, views in enumerate(videos):
        write_preview(out_path.with_name(f"{out_path.stem}_rollout{k}.mp4"), views, max(1, 20 // params.replan))
    with atomic(out_path) as tmp:
        df.to_parquet(tmp, index=False)
    return df


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--policy", required=True)
    ap.add_argument("--object", required=True)
    ap.add_argument("--seed", type=int, required=True)
    ap.add_argument("--params", default="{}")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    df = run_rollouts(
        args.policy, args.object, args.seed, RolloutParams.from_dict(json.loads(args.params)), args.out
    )
    log.info("%s: %d/%d successes", args.out, int(df["success"].sum()), len(df))
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
