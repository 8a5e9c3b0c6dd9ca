"""MuJoCo's reference for an augmented episode: the scene re-rendered with the target at the episode's target pose
and the robot at the recorded state, and a physics replay of the source actions with the target inserted."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pose6daug.core.settings import SceneParams
from pose6daug.objects import load_object
from pose6daug.objects.library import entry_from_mesh, load_mesh_file
from pose6daug.sim.render import MultiCameraRenderer
from pose6daug.sim.scene import CAMERAS, make_env


# --- simulator reference and replay ----------------------------------------------------------------------------
def target_env(ep, ep_dir: Path, target_dir: Path, workdir: Path):
    """A Counter-to-Cabinet env (the episode's scene) whose object is the episode's ``object_mesh.glb`` (the
    target as rendered)."""

    mesh = load_mesh_file(ep_dir / "object_mesh.glb")
    base = load_object(target_dir)
    entry_from_mesh(mesh, base, "quality_target", workdir / "target")
    env = make_env(workdir / "target", seed=0, horizon=10**6, scene=SceneParams.from_dict(ep.meta.get("scene")))
    env.reset()
    return env, mesh


def simulator_reference(env, ep, frames):
    """MuJoCo renders (rgb, depth, seg per camera) of the episode's recorded states with the target moved to the
    episode's ``T_world_obj`` at each of ``frames``."""

    states = ep.vectors("sim_state")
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
    states = ep.vectors("sim_state")
    actions = ep.vectors("action")
    T_world_obj = ep.matrices("T_world_obj")
    env.sim.set_state_from_flattened(states[0])
    env.set_object_pose(T_world_obj[0])
    for a in actions:
        env.step(a)
    final = env.T_world_obj()
    return {
        "success": env.is_success(),
        "object_in_cabinet": bool(env.object_in_cabinet()),
        "final_position_error_m": float(np.linalg.norm(final[:3, 3] - T_world_obj[-1][:3, 3])),
    }
