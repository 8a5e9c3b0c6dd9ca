"""Record one source episode (rule ``episode``): simulate the scripted expert, keep it only if it succeeds, then
render every camera from the recorded simulator states and write the episode folder.

Simulating first and rendering afterwards keeps rendering (the cost here) to the kept episodes only.

    python -m pose6daug.sim.episode --spec '{"episode": "ep000", "object": "can_0", "seed": 0, ...}' \
        --object-dir results/objects/can_0 --out results/episodes/ep000
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import sys
import time

import numpy as np
import pandas as pd

import pose6daug
from pose6daug.core import runtime
from pose6daug.core.contract import CameraFrames, Episode, write_episode
from pose6daug.core.settings import SceneParams
from pose6daug.core.state import robot_state
from pose6daug.objects import load_object
from pose6daug.sim import jit
from pose6daug.sim.expert import ScriptedExpert
from pose6daug.sim.gripper import pad_gap, record_gripper
from pose6daug.sim.render import MultiCameraRenderer
from pose6daug.sim.scene import CAMERAS, TASK, make_env

log = logging.getLogger("pose6daug.sim.episode")


def spec_hash(spec: dict) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


def attempt_seed(seed: int, attempt: int) -> int:
    """Placement seed of one attempt: a pure function of the episode's scene seed and the attempt number."""
    return int(np.random.SeedSequence([seed, attempt]).generate_state(1)[0])


def robot_joints(env) -> tuple[np.ndarray, float]:
    """The robot's joint positions ``(7,) float64`` and gripper opening (m) now: what the recorder writes as
    ``joint_pos`` and ``gripper_opening_m`` and what a rollout feeds :func:`pose6daug.core.state.robot_state`."""
    robot = env.robots[0]
    joint_pos = np.asarray(env.sim.data.qpos[robot._ref_joint_pos_indexes], np.float64)
    # the gap between the finger pads in metres, for any robosuite gripper (not a difference of joint values)
    return joint_pos, pad_gap(env)


def observed_state(env) -> np.ndarray:
    """``observation.state`` of the env now, built as the datasets build it from the recorded columns."""
    return robot_state(*robot_joints(env), env.T_world_eef())


def frame_row(env, t: int, phase: str, action: np.ndarray, state: np.ndarray) -> dict:
    """One row of ``trajectory.parquet``: the state before the frame's action, and the action."""
    joint_pos, gripper_opening_m = robot_joints(env)
    return {
        "frame": t,
        "time_s": t / env.control_freq,
        "phase": phase,
        "action": np.asarray(action, np.float64),
        "joint_pos": joint_pos,
        "T_world_eef": env.T_world_eef(),
        "gripper_opening_m": gripper_opening_m,
        "gripper_closed": bool(action[-1] > 0),
        "T_world_obj": env.T_world_obj(),
        "sim_state": np.asarray(state, np.float64),
    }


class CommandNoise:
    """Temporally correlated noise on the expert's position command (an Ornstein-Uhlenbeck process in OSC_POSE
    units, stationary standard deviation ``std``, correlation time about ``1 / theta`` steps), as DART (Laskey et al.,
    CoRL 2017) injects it while recording: the executed commands drift, and the expert's own commands, computed
    closed loop from where the robot really is, show how to come back.  The noise is capped at ``ratio`` times the
    command's size (none once the expert holds still), so the path is perturbed but every step still heads for the
    waypoint and the waypoints (grasp, release: millimetre tolerances) are reached.  ``std`` 0 adds nothing."""

    def __init__(self, std: float, seed: int, theta: float = 0.2, ratio: float = 0.5):
        self.std, self.theta, self.ratio = float(std), theta, ratio
        self.rng = np.random.default_rng(np.random.SeedSequence([seed, 23]))
        self.n = np.zeros(3)

    def __call__(self, action: np.ndarray) -> np.ndarray:
        if self.std <= 0:
            return action
        th = self.theta
        self.n = (1 - th) * self.n + self.std * np.sqrt(2 * th - th * th) * self.rng.standard_normal(3)
        out = np.array(action, np.float64)
        cap = self.ratio * float(np.linalg.norm(out[:3]))
        size = float(np.linalg.norm(self.n))
        out[:3] = np.clip(out[:3] + self.n * min(1.0, cap / max(size, 1e-12)), -1, 1)
        return out


def simulate(
    env, expert, horizon: int, settle_steps: int = 5, noise: CommandNoise | None = None
) -> tuple[pd.DataFrame, bool]:
    """Run the expert from the current reset; one row per frame (state before the frame's action).  With
    ``noise``, the executed command (``action``) is the expert's plus the noise, and ``expert_action`` is the
    expert's own."""
    rows = []
    for t in range(horizon):
        if expert.done and settle_steps <= 0:
            break
        if expert.done:
            settle_steps -= 1
        state = env.sim.get_state().flatten()
        command = expert.act(env)
        action = noise(command) if noise is not None and not expert.done else command
        row = frame_row(env, t, expert.phase, action, state)
        if noise is not None:
            row["expert_action"] = np.asarray(command, np.float64)
        rows.append(row)
        env.step(action)
    jit.mark_jit_warm()  # the controllers' jitted functions have run: renderers may be made now
    return pd.DataFrame(rows), env.is_success()


def render_states(
    env,
    states: np.ndarray,
    cameras: dict[str, str],
    width: int,
    height: int,
    shadows: bool = True,
    reflections: bool = False,
    labels: np.ndarray | None = None,
):
    """Render every camera at every recorded simulator state: frames and (K, T_cam_world) per camera (``labels``:
    each geom's segmentation label, :class:`~pose6daug.sim.render.MultiCameraRenderer`)."""

    model, data = env.sim.model._model, env.sim.data._data
    buf = {c: ([], [], []) for c in cameras}
    T_cam_world = {c: [] for c in cameras}
    with MultiCameraRenderer(model, cameras, width, height, shadows, reflections, labels) as r:
        K = r.intrinsics()
        for s in states:
            env.sim.set_state_from_flattened(s)
            env.sim.forward()
            out = r.render(data)
            ext = r.extrinsics(data)
            for c in cameras:
                for lst, arr in zip(buf[c], out[c]):
                    lst.append(arr)
                T_cam_world[c].append(ext[c])
    frames = {c: CameraFrames(*(np.stack(lst) for lst in buf[c])) for c in cameras}
    return frames, K, {c: np.stack(v) for c, v in T_cam_world.items()}


def record_episode(spec: dict, object_dir: str, out_dir: str) -> dict:
    info = load_object(object_dir)
    if info.id != spec["object"]:
        raise ValueError(
            f"{object_dir}/info.json: object id {info.id!r} does not match the episode's object {spec['object']!r}"
        )
    scene = SceneParams.from_dict(spec.get("scene"))
    render = spec["render"]
    cameras = {c: CAMERAS[c] for c in render["cameras"]}
    env = make_env(object_dir, seed=spec["seed"], horizon=spec["horizon"], scene=scene, control_freq=spec["fps"])
    expert = ScriptedExpert()
    t0 = time.process_time()
    failures = []
    for attempt in range(spec["max_attempts"]):
        env.reseed_placement(attempt_seed(spec["seed"], attempt))
        env.reset()
        expert.reset(env)
        noise = (
            CommandNoise(spec["expert_noise"], attempt_seed(spec["seed"], attempt))
            if spec.get("expert_noise")
            else None
        )
        traj, success = simulate(env, expert, spec["horizon"], noise=noise)
        log.info(
            "attempt %d: %s after %d steps (last phase %s)",
            attempt,
            "success" if success else "failure",
            len(traj),
            expert.phase,
        )
        if success:
            break
        failures.append({"attempt": attempt, "steps": len(traj), "last_phase": expert.phase})
    else:
        raise RuntimeError(
            f"episode {spec['episode']}: the expert failed all {spec['max_attempts']} attempts "
            f"on object {spec['object']} (scene seed {spec['seed']}): {failures}"
        )
    sim_cpu = time.process_time() - t0
    t1 = time.process_time()
    frames, K, T_cam_world = render_states(
        env,
        np.stack(traj["sim_state"].to_numpy()),
        cameras,
        render["width"],
        render["height"],
        render.get("shadows", True),
        render.get("reflections", False),
    )
    gripper = record_gripper(env, np.stack(traj["sim_state"].to_numpy()))
    render_cpu = time.process_time() - t1
    meta = {
        "episode": spec["episode"],
        "task": TASK,
        "object_id": info.id,
        "object_category": info.category,
        "object_split": info.split,
        "scene_seed": spec["seed"],
        "attempt": attempt,
        "failed_attempts": failures,
        "placement_seed": attempt_seed(spec["seed"], attempt),
        "fps": spec["fps"],
        "expert_noise": spec.get("expert_noise", 0.0),
        "scene": spec.get("scene") or {},
        "cameras": list(cameras),
        "mujoco_cameras": cameras,
        "image_size": [render["height"], render["width"]],
        "n_frames": len(traj),
        "success": True,
        "T_body_canon": info.T_body_canon.tolist(),
        "object_dims_m": info.dims_m.tolist(),
        "segmentation_labels": {"background": 0, "robot": 1, "object": 2, "fixture": 3},
        "supports": scene.supports(),
        "software": {
            "pose6daug": pose6daug.__version__,
            "robosuite": __import__("robosuite").__version__,
            "mujoco": __import__("mujoco").__version__,
            "gl": runtime.configure_gl(),
        },
        "config_hash": spec_hash(spec),
        "cpu_seconds": {"simulate": sim_cpu, "render": render_cpu},
    }
    env.close()
    write_episode(out_dir, Episode(None, meta, K, T_cam_world, frames, traj, gripper), info.mesh_path)
    log.info(
        "wrote %s: %d frames, %d failed attempts, simulate %.1f s, render %.1f s CPU",
        out_dir,
        len(traj),
        len(failures),
        sim_cpu,
        render_cpu,
    )
    return meta


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spec", required=True, help="episode spec as JSON (what the workflow passes)")
    ap.add_argument("--object-dir", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    try:
        spec = json.loads(args.spec)
    except json.JSONDecodeError as e:
        print(f"--spec: not valid JSON ({e})", file=sys.stderr)
        return 2
    record_episode(spec, args.object_dir, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
