"""An episode's recorded actions replayed open loop in physics with another object in the source's place: whether
the recorded motion still carries that object into the cabinet.  The swap's ``physics`` check and the quality
stage's replay (DESIGN.md section 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pose6daug.core.settings import SceneParams
from pose6daug.objects.library import entry_from_mesh
from pose6daug.sim.scene import make_env


def replayable(ep_dir, ep) -> bool:
    """An episode of the project's scene (not imported with a model of its own) whose source succeeded, with the
    simulator states and actions to replay (a folder's episode may have neither): its replay says something about
    the object put in its place."""
    recorded = {"sim_state", "action"} <= set(ep.trajectory.columns)
    own_model = (Path(ep_dir) / "source_model.xml").exists()
    return recorded and bool(ep.meta.get("scene")) and bool(ep.meta.get("success")) and not own_model


def target_env(meta: dict, mesh, base, workdir: Path):
    """The episode's Counter-to-Cabinet scene (``meta``: its ``meta.json``) whose object is ``mesh``, a textured
    trimesh in the target's body frame, with the physics of the library object ``base`` scaled to it."""
    entry_from_mesh(mesh, base, "replay_target", Path(workdir) / "target")
    env = make_env(
        Path(workdir) / "target",
        seed=0,
        horizon=10**6,
        scene=SceneParams.from_dict(meta.get("scene")),
        control_freq=int(meta.get("fps", 20)),
    )
    env.reset()
    return env


def physics_replay(env, states: np.ndarray, actions: np.ndarray, T_world_obj: np.ndarray) -> dict:
    """From the recorded first state with the object at ``T_world_obj[0]``, step the recorded actions; the outcome
    and how far the object ends from ``T_world_obj[-1]``."""
    env.sim.set_state_from_flattened(states[0])
    env.set_object_pose(T_world_obj[0])
    for a in actions:
        env.step(a)
    final = env.T_world_obj()
    return {
        "success": bool(env.is_success()),
        "object_in_cabinet": bool(env.object_in_cabinet()),
        "final_position_error_m": float(np.linalg.norm(final[:3, 3] - T_world_obj[-1][:3, 3])),
    }
