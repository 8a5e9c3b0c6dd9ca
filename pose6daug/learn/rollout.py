"""Rollouts of a trained policy in the Counter-to-Cabinet scene (rule ``rollout``, per policy, object and seed).

The policy is in the loop.  The GR00T-style policy (``checkpoint.pt``) sees, every ``replan`` steps, the three RGB
views (rendered at the dataset's size and resized as in training) and the robot state, and predicts an action chunk
whose first ``replan`` actions are executed; an absolute action (an end-effector pose target) becomes the env's
OSC_POSE delta against the end-effector pose at the step it is executed.  ``kind: expert`` (``expert.json``) runs
the scripted expert through the same loop, the oracle of the evaluation path.  A lerobot policy (``lerobot:<type>``: ``lerobot/`` as
``lerobot-train`` saved it) is loaded and run through lerobot's own API (:mod:`pose6daug.learn.lerobot_policy`):
it observes every step and ``select_action`` gives the step's action.  The state is built by
:func:`pose6daug.core.state.robot_state`, as the datasets build it.  Success is the scene's RoboCasa rule (the
object's bounding box inside the cabinet interior, the gripper open and away), checked every step; a rollout stops
at success or at the horizon, and records how far it got (:class:`TaskProgress`: grasped, lifted, reached the
cabinet).  With ``early_stop``, a rollout also stops once the object can no longer reach the cabinet (it fell off
the counter or was knocked over: ``stop`` says why a rollout ended).  Only RGB is rendered (no depth read-back, no segmentation pass), with one renderer for all rollouts of
the job.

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

from pose6daug.core.io_utils import atomic
from pose6daug.core.settings import RolloutParams, SceneParams
from pose6daug.core.state import to_env_action
from pose6daug.core.video import write_preview
from pose6daug.learn.lerobot_policy import LeRobotRunner
from pose6daug.learn.modeling_groot import load_checkpoint
from pose6daug.objects import load_object
from pose6daug.sim.episode import observed_state
from pose6daug.sim.render import MultiCameraRenderer
from pose6daug.sim.scene import CAMERAS, TASK, make_env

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


def groot_images(views: dict[str, np.ndarray], cameras, image_size: int, crop: dict | None = None) -> np.ndarray:
    """The GR00T-style policy's images ``(views, 3, S, S) uint8``, cropped and resized as training does with the
    decoded frames (:func:`pose6daug.learn.modeling_groot.policy_view`)."""
    from pose6daug.learn.modeling_groot import policy_view

    return np.stack([policy_view(views[c], image_size, (crop or {}).get(c)) for c in cameras])


class GrootStyleRunner:
    """The GR00T-style policy in the loop: :meth:`act` gives the first ``replan`` actions of a predicted chunk."""

    def __init__(self, policy_dir, seed: int, replan: int, noise: float = 1.0):
        import torch

        self.model, _ = load_checkpoint(Path(policy_dir) / "checkpoint.pt")
        self.cameras = self.model.cfg.cameras
        self.gen = torch.Generator().manual_seed(seed)
        self.replan = replan
        self.noise = noise

    def reset(self, env) -> None:
        pass

    def act(self, views: dict[str, np.ndarray], state: np.ndarray) -> list[np.ndarray]:
        import torch

        imgs = torch.from_numpy(groot_images(views, self.cameras, self.model.cfg.image_size, self.model.cfg.crop))[
            None
        ]
        task = torch.zeros(1, dtype=torch.long)
        pred = self.model.predict(imgs, torch.from_numpy(state)[None], task, self.gen, self.noise)[0].numpy()
        return list(pred[: self.replan])

    def env_action(self, action: np.ndarray, env) -> np.ndarray:
        """The env's OSC_POSE action for one predicted action, at the step it is executed: an absolute target is
        converted against the end-effector pose then (so a chunk does not accumulate drift)."""
        if self.model.cfg.action_space == "absolute":
            return to_env_action(action, env.T_world_eef())
        return np.clip(action, -1, 1)


class ExpertRunner:
    """The scripted expert (:class:`pose6daug.sim.expert.ScriptedExpert`) behind the policies' interface: the
    oracle of the evaluation path.  It reads the simulator (object pose, gripper), not the images, so it asks for
    no views (``cameras`` empty: nothing is rendered) and gives one action per step, closed loop."""

    cameras: list[str] = []

    def __init__(self, policy_dir):
        from pose6daug.sim.expert import ExpertParams, ScriptedExpert

        record = json.loads((Path(policy_dir) / "expert.json").read_text())
        self.expert = ScriptedExpert(ExpertParams(**record.get("params", {})))
        self.env = None

    def reset(self, env) -> None:
        self.env = env
        self.expert.reset(env)

    def act(self, views: dict[str, np.ndarray], state: np.ndarray) -> list[np.ndarray]:
        return [self.expert.act(self.env)]

    def env_action(self, action: np.ndarray, env) -> np.ndarray:
        return action  # the expert speaks the env's OSC_POSE action


def load_runner(policy_dir, seed: int, params: RolloutParams):
    """The policy a rule ``train`` folder holds: GR00T-style (``checkpoint.pt``), lerobot's (``lerobot/``) or the
    scripted expert (``expert.json``)."""
    policy_dir = Path(policy_dir)
    if (policy_dir / "expert.json").exists():
        return ExpertRunner(policy_dir)
    if (policy_dir / "checkpoint.pt").exists():
        return GrootStyleRunner(policy_dir, seed, params.replan, params.noise)
    if (policy_dir / "lerobot").is_dir():
        import torch

        torch.manual_seed(seed)  # lerobot's policies that sample (diffusion, flow) draw from torch's global RNG
        return LeRobotRunner(policy_dir, TASK)
    raise FileNotFoundError(
        f"{policy_dir}: none of checkpoint.pt (groot_style), lerobot/ (lerobot:<type>), expert.json (expert)"
    )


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
    env.step(np.zeros(env.action_dim))  # warms the controllers' jitted code before a GL context exists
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
            runner.reset(env)
            progress = TaskProgress(env)
            frames, success, t, chunk, stop = [], False, 0, [], "horizon"
            while t < params.horizon:
                if not chunk:
                    views, state = observe(env, r, runner.cameras)
                    chunk = list(runner.act(views, state))
                    if k < params.videos and views and t % params.replan == 0:
                        frames.append(views)
                env.step(runner.env_action(chunk.pop(0), env))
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
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    df = run_rollouts(
        args.policy, args.object, args.seed, RolloutParams.from_dict(json.loads(args.params)), args.out
    )
    log.info("%s: %d/%d successes", args.out, int(df["success"].sum()), len(df))
    return 0


if __name__ == "__main__":
    sys.exit(main())
