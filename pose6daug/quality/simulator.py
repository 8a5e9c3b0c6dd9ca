"""MuJoCo's reference for an augmented episode: the scene re-rendered with the target at the episode's target pose
and the robot at the recorded state, and a physics replay of the source actions with the target inserted
(``pose6daug.sim.replay``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pose6daug.objects import load_object
from pose6daug.objects.library import load_mesh_file
from pose6daug.sim import replay
from pose6daug.sim.render import MultiCameraRenderer
from pose6daug.sim.scene import CAMERAS


# --- simulator reference and replay ----------------------------------------------------------------------------
def target_env(ep, ep_dir: Path, target_dir: Path, workdir: Path):
    """A Counter-to-Cabinet env (the episode's scene) whose object is the episode's ``object_mesh.glb`` (the
    target as rendered)."""

    mesh = load_mesh_file(ep_dir / "object_mesh.glb")
    return replay.target_env(ep.meta, mesh, load_object(target_dir), workdir), mesh


def simulator_reference(env, ep, frames, finger_qpos=None):
    """MuJoCo renders (rgb, depth, seg per camera) of the episode's recorded states with the target moved to the
    episode's ``T_world_obj`` at each of ``frames``; ``finger_qpos (T, 2)``: the finger joints set to these (the
    physics replay's, closed on the target), the arm kept at its recorded state."""

    states = ep.vectors("sim_state").copy()
    if finger_qpos is not None:
        idx = env.robots[0]._ref_gripper_joint_pos_indexes["right"]
        states[:, 1 + np.asarray(idx)] = np.asarray(finger_qpos, float)[: len(states)]
    T_world_obj = ep.matrices("T_world_obj")
    H, W = ep.meta["image_size"]
    model, data = env.sim.model._model, env.sim.data._data
    cams = {c: ep.meta.get("mujoco_cameras", CAMERAS)[c] for c in ep.cameras}
    out = {c: ([], [], []) for c in cams}
    with MultiCameraRenderer(model, cams, W, H) as r:
        for t in frames:
            env.sim.set_state_from_flattened(states[t])
            env.set_object_pose(T_world_obj[t])
            res = r.render(data)
            for c in cams:
                for lst, arr in zip(out[c], res[c], strict=False):
                    lst.append(arr)
    return {c: tuple(np.stack(x) for x in out[c]) for c in cams}


def physics_replay(env, ep) -> dict:
    """Insert the target at the episode's initial pose, replay the recorded actions open loop."""
    return replay.physics_replay(env, ep.vectors("sim_state"), ep.vectors("action"), ep.matrices("T_world_obj"))
