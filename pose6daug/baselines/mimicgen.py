"""MimicGen-style generation (baseline; rule ``mimicgen`` per source episode, target and attempt).

The MimicGen algorithm (Mandlekar et al., 2023) in the Counter-to-Cabinet scene:

1. Split the source episode into object-centric subtasks at the gripper events: *grasp* (from the start until the
   fingers have closed on the object; relative to the object) and *place* (the rest; relative to the cabinet, which
   does not move in this scene, so its transform is the identity).
2. Put the target object into the simulator at the source's initial object pose, perturbed as the swap perturbs
   (rotation about z or flip, shift along the horizontal part of the approach axis; drawn from the attempt's seed)
   and re-seated on the counter.  No rescaling: the simulator grasps the real target.
3. Transform each subtask's end-effector target poses by ``T_world_obj_new @ inv(T_world_obj_src)`` (the frame of
   that subtask's reference object), interpolate from the robot's current pose to the first pose of each segment,
   and execute with the same OSC_POSE controller, converting target poses back to delta actions against the
   current pose (with MimicGen's action noise).
4. Keep the episode only if the task succeeds; a valid attempt is rendered by the simulator into a full
   source-style episode.  Every attempt writes ``attempt.json`` (success, CPU seconds, the perturbation).

    python -m pose6daug.baselines.mimicgen --episode results/episodes/ep000 --poses results/poses/ep000 \
        --target results/objects/jar_3 --attempt 0 --params '{...}' --out results/baselines/mimicgen/ep000/jar_3/0
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation, Slerp

import pose6daug
from pose6daug.core import cli
from pose6daug.core.contract import Episode, load_episode, write_episode_files
from pose6daug.core.geometry import inv_T
from pose6daug.core.io_utils import atomic, write_job, write_json
from pose6daug.core.settings import MimicGenParams, SceneParams
from pose6daug.objects import load_object
from pose6daug.sim import jit
from pose6daug.sim.episode import frame_row, render_states
from pose6daug.sim.gripper import record_gripper
from pose6daug.sim.scene import CAMERAS, make_env
from pose6daug.swap.perturb import approach_xy, draw_perturbation, perturbation_rng, perturbation_rotation
from pose6daug.swap.pose_files import load_poses
from pose6daug.swap.writer import augmented_meta

log = logging.getLogger("pose6daug.baselines.mimicgen")

# robosuite's OSC_POSE maps inputs in [-1, 1] to these deltas (m, rad).
OSC_POS_SCALE = 0.05
OSC_ROT_SCALE = 0.5


def commanded_poses(T_world_eef: np.ndarray, actions: np.ndarray) -> np.ndarray:
    """The controller's target pose at each step: the current eef pose moved by the delta action (world frame)."""
    out = np.array(T_world_eef, float, copy=True)
    out[:, :3, 3] += actions[:, :3] * OSC_POS_SCALE
    dR = Rotation.from_rotvec(actions[:, 3:6] * OSC_ROT_SCALE).as_matrix()
    out[:, :3, :3] = dR @ T_world_eef[:, :3, :3]
    return out


def subtask_bounds(onset: int, n_frames: int) -> list[tuple[int, int, str]]:
    """``(start, end, reference)`` of each subtask: grasp (relative to the object) until the fingers have closed,
    then place (relative to the cabinet)."""
    return [(0, onset + 1, "object"), (onset + 1, n_frames, "cabinet")]


def transform_poses(
    T_world_eef: np.ndarray, T_world_ref_src: np.ndarray, T_world_ref_new: np.ndarray
) -> np.ndarray:
    """MimicGen's object-centric transform: keep each pose fixed relative to its reference frame."""
    return T_world_ref_new @ inv_T(T_world_ref_src) @ T_world_eef


def interpolate(T_from: np.ndarray, T_to: np.ndarray, n: int) -> np.ndarray:
    """``n`` poses strictly after ``T_from`` up to and including ``T_to``: linear in position, slerp in rotation."""
    if n <= 0:
        return np.empty((0, 4, 4))
    s = np.arange(1, n + 1) / n
    out = np.repeat(np.eye(4)[None], n, 0)
    out[:, :3, 3] = (1 - s)[:, None] * T_from[:3, 3] + s[:, None] * T_to[:3, 3]
    slerp = Slerp([0, 1], Rotation.from_matrix(np.stack([T_from[:3, :3], T_to[:3, :3]])))
    out[:, :3, :3] = slerp(s).as_matrix()
    return out


def interpolation_steps(T_from: np.ndarray, T_to: np.ndarray, params: MimicGenParams) -> int:
    """MimicGen's interpolation length, stretched so the move respects the source's speed limits."""
    dist = float(np.linalg.norm(T_to[:3, 3] - T_from[:3, 3]))
    rot = float(np.linalg.norm(Rotation.from_matrix(T_to[:3, :3] @ T_from[:3, :3].T).as_rotvec()))
    return max(
        params.interpolation_steps, int(np.ceil(dist / params.max_step_m)), int(np.ceil(rot / params.max_rot_rad))
    )


def delta_action(T_cur: np.ndarray, T_goal: np.ndarray, gripper: float) -> np.ndarray:
    """The OSC_POSE delta action that moves the eef from ``T_cur`` toward ``T_goal`` (clipped to the limits)."""
    dp = (T_goal[:3, 3] - T_cur[:3, 3]) / OSC_POS_SCALE
    drot = Rotation.from_matrix(T_goal[:3, :3] @ T_cur[:3, :3].T).as_rotvec() / OSC_ROT_SCALE
    return np.concatenate([np.clip(dp, -1, 1), np.clip(drot, -1, 1), [gripper]])


def new_object_pose(
    T_world_obj0: np.ndarray, target_vertices: np.ndarray, approach_xy: np.ndarray, params, rng
) -> tuple[np.ndarray, dict]:
    """The target's initial pose: the source's, perturbed in the canonical frame (same draw as the swap's),
    re-seated so the target rests where the source rested."""

    yaw, flip, shift = draw_perturbation(rng, params, approach_xy)
    A = np.eye(4)
    A[:3, :3] = perturbation_rotation(yaw, flip)
    A[:2, 3] = shift * approach_xy
    A[2, 3] = -float((target_vertices @ A[:3, :3].T)[:, 2].min())
    return T_world_obj0 @ A, {"yaw_rad": yaw, "flip": flip, "shift_m": shift, "approach_xy": approach_xy.tolist()}


def generate_plan(src_traj: pd.DataFrame, T_world_obj_src: np.ndarray, onset: int, T_world_obj_new: np.ndarray):
    """Target eef poses and gripper commands of each subtask segment, transformed to the new object pose."""
    T_world_eef = np.stack(src_traj["T_world_eef"].to_numpy()).reshape(-1, 4, 4)
    actions = np.stack(src_traj["action"].to_numpy())
    goals = commanded_poses(T_world_eef, actions)
    segments = []
    for start, end, ref in subtask_bounds(onset, len(src_traj)):
        if ref == "object":
            seg = transform_poses(goals[start:end], T_world_obj_src[0], T_world_obj_new)
        else:
            seg = goals[start:end]  # the cabinet is fixed: identity transform
        segments.append((seg, actions[start:end, -1], ref))
    return segments


def execute(env, segments, params: MimicGenParams, rng, horizon: int):
    """Run the transformed segments in physics; returns the per-frame table and success."""
    rows = []
    t = 0

    def step(goal, gripper, phase):
        nonlocal t
        state = env.sim.get_state().flatten()
        a = delta_action(env.T_world_eef(), goal, gripper)
        if params.action_noise > 0:
            a[:6] = np.clip(a[:6] + rng.normal(0, params.action_noise, 6), -1, 1)
        rows.append(frame_row(env, t, phase, a, state))
        env.step(a)
        t += 1

    last_goal = env.T_world_eef()
    for seg, grippers, ref in segments:
        phase = "grasp" if ref == "object" else "place"
        for goal in interpolate(last_goal, seg[0], interpolation_steps(last_goal, seg[0], params)):
            step(goal, grippers[0] if ref == "object" else 1.0, f"interp_{phase}")
        for goal, g in zip(seg, grippers, strict=False):
            step(goal, g, phase)
            if t >= horizon:
                break
        last_goal = seg[-1]
    for _ in range(params.settle_steps):
        step(env.T_world_eef(), -1.0, "settle")

    jit.mark_jit_warm()
    return pd.DataFrame(rows), env.is_success()


def run_attempt(ep_dir, poses_dir, target_dir, attempt: int, params: MimicGenParams, out_dir) -> dict:
    t0 = time.process_time()
    ep = load_episode(ep_dir, frames=False)
    target = load_object(target_dir)
    T_world_obj_src, (onset, release) = load_poses(poses_dir, "sim")
    if len(T_world_obj_src) != ep.n_frames:
        raise ValueError(
            f"{poses_dir}/poses.npz: {len(T_world_obj_src)} poses for an episode of {ep.n_frames} frames"
        )
    tgt_v = np.asarray(target.load_mesh().vertices)
    T_world_eef = ep.matrices("T_world_eef")
    a_xy = approach_xy(inv_T(T_world_obj_src[onset]) @ T_world_eef[onset])
    rng = perturbation_rng(attempt, ep.meta["episode"], target.id)
    T_world_obj_new, perturbation = new_object_pose(T_world_obj_src[0], tgt_v, a_xy, params, rng)

    scene = SceneParams.from_dict(ep.meta.get("scene"))
    env = make_env(target_dir, seed=attempt, horizon=10**6, scene=scene, control_freq=ep.meta["fps"])
    env.reset()
    src_states = np.stack(ep.trajectory["sim_state"].to_numpy())
    if src_states.shape[1] != env.sim.get_state().flatten().shape[0]:
        raise ValueError(
            f"{ep_dir}/trajectory.parquet: sim_state has {src_states.shape[1]} values, the scene "
            f"with {target.id} has {env.sim.get_state().flatten().shape[0]}"
        )
    env.sim.set_state_from_flattened(src_states[0])  # the source's initial robot state
    env.set_object_pose(T_world_obj_new)
    segments = generate_plan(ep.trajectory, T_world_obj_src, onset, T_world_obj_new)
    horizon = 2 * ep.n_frames + 200
    traj, success = execute(env, segments, params, np.random.default_rng([attempt, 7]), horizon)
    sim_cpu = time.process_time() - t0
    record = {
        "method": "mimicgen",
        "attempt": attempt,
        "valid": success,
        "target": target.id,
        "source_episode": ep.meta["episode"],
        "perturbation": perturbation,
        "n_frames": len(traj),
        "subtasks": [{"start": s, "end": e, "reference": r} for s, e, r in subtask_bounds(onset, ep.n_frames)],
        "params": asdict(params),
        "cpu_seconds": {"simulate": sim_cpu},
    }
    with atomic(out_dir, folder=True) as tmp:
        if success:
            t1 = time.process_time()
            H, W = ep.meta["image_size"]
            cameras = {c: CAMERAS[c] for c in ep.cameras}
            states = np.stack(traj["sim_state"].to_numpy())
            frames, K, T_cam_world = render_states(env, states, cameras, W, H)
            gripper = record_gripper(env, states)
            record["cpu_seconds"]["render"] = time.process_time() - t1
            meta = augmented_meta(ep, target, tgt_v, attempt, "mimicgen")
            meta.update(
                {
                    "n_frames": len(traj),
                    "sim_state_describes": "this episode (with the target object)",
                    "T_body_canon": target.T_body_canon.tolist(),
                    "software": dict(ep.meta.get("software", {}), pose6daug=pose6daug.__version__),
                }
            )
            write_episode_files(tmp, Episode(None, meta, K, T_cam_world, frames, traj, gripper), target.mesh_path)
            write_json(tmp / "qc.json", {"pass": True, "reasons": [], "note": "executed in physics: task success"})
        else:
            traj.drop(columns=["sim_state"]).assign(
                T_world_eef=lambda d: [np.asarray(m).reshape(16).tolist() for m in d["T_world_eef"]],
                T_world_obj=lambda d: [np.asarray(m).reshape(16).tolist() for m in d["T_world_obj"]],
            ).to_parquet(tmp / "failed_trajectory.parquet", index=False)
        record["cpu_seconds"]["total"] = time.process_time() - t0
        write_json(tmp / "attempt.json", record)
        reasons = [] if success else ["physics: the task did not succeed"]
        write_job(tmp, "mimicgen", success, t0, reasons)
    env.close()
    return record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for name in ("episode", "poses", "target", "out"):
        ap.add_argument(f"--{name}", required=True)
    ap.add_argument("--attempt", type=int, required=True)
    ap.add_argument("--params", default="{}", help="MimicGen-style settings as JSON")
    args = ap.parse_args(argv)
    params = MimicGenParams.from_dict(json.loads(args.params))
    rec = run_attempt(args.episode, args.poses, args.target, args.attempt, params, Path(args.out))
    log.info(
        "%s: %s after %d steps, %.1f s CPU",
        args.out,
        "VALID" if rec["valid"] else "failed",
        rec["n_frames"],
        rec["cpu_seconds"]["total"],
    )
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
