"""Record one source episode in the project's scene (rule ``episode``, source kind ``expert``): simulate the
scripted expert, keep it only if it succeeds, then render every camera from the recorded simulator states and
write the episode folder.

Simulating first and rendering afterwards keeps rendering (the cost here) to the kept episodes only.

    python -m pose6daug.sources.expert --spec '{"episode": "ep000", "object": "can_0", "seed": 0, ...}' \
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

import pose6daug
from pose6daug.core import cli, runtime
from pose6daug.core.contract import SEGMENTATION_LABELS, Episode, write_episode
from pose6daug.core.settings import SceneParams
from pose6daug.objects import load_object
from pose6daug.sim.episode import CommandNoise, attempt_seed, render_states, simulate
from pose6daug.sim.expert import ScriptedExpert
from pose6daug.sim.gripper import record_gripper
from pose6daug.sim.scene import CAMERAS, TASK, make_env

log = logging.getLogger("pose6daug.sources.expert")


def spec_hash(spec: dict) -> str:
    return hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:16]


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
        "segmentation_labels": SEGMENTATION_LABELS,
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
    try:
        spec = json.loads(args.spec)
    except json.JSONDecodeError as e:
        raise ValueError(f"--spec: not valid JSON ({e})") from None
    record_episode(spec, args.object_dir, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
