"""The swap's ``physics`` check: the recorded actions replayed open loop with the target in the source's place.

- An episode of the project's scene: in the Counter-to-Cabinet scene with the target as its object
  (:mod:`pose6daug.sim.replay`); the target must end in the cabinet.
- An episode imported from a robosuite, robomimic or MimicGen HDF5 file: in its own model, the target colliding in
  its object's place (:mod:`pose6daug.sources.replay`); the environment's own success check must hold.

Not run when it is off, when there is nothing to replay (a folder's episode without states, a source that did not
succeed) or when an earlier check has already rejected the swap.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from pose6daug.core.geometry import inv_T
from pose6daug.core.settings import SwapParams
from pose6daug.objects.library import scaled_physics
from pose6daug.sim.replay import physics_replay, replayable, target_env  # robosuite on first use
from pose6daug.sources import replay as imported
from pose6daug.swap.grasp import rejected_by


def physics_check(ep_dir, ep, mesh, target, T_world_tgt, params: SwapParams, reasons: list[str]) -> dict:
    """The check's record (``run``, why not, or the replay's outcome), with a ``reason`` when it rejects."""
    if not params.physics_check:
        return {"run": False, "why": "swap.physics_check is off"}
    scene, own = replayable(ep_dir, ep), imported.can_replay(ep_dir, ep)
    if not (scene or own):
        return {
            "run": False,
            "why": "no recorded states and actions of a successful episode, in the project's scene or with its own "
            "model and environment (meta.json: source.env_name)",
        }
    if reasons:
        return {"run": False, "why": f"already rejected by {', '.join(rejected_by(reasons))}"}
    if own:
        return imported_check(ep_dir, ep, mesh, target, T_world_tgt)
    with tempfile.TemporaryDirectory() as tmp:
        env = target_env(ep.meta, mesh, target, Path(tmp))
        try:
            out = {"run": True} | physics_replay(env, ep.vectors("sim_state"), ep.vectors("action"), T_world_tgt)
        finally:
            env.close()
    if not out["success"]:
        out["reason"] = (
            f"physics: the recorded actions, replayed with the target in the source's place, leave it "
            f"{100 * out['final_position_error_m']:.1f} cm from its final pose in the swap, "
            f"{'inside' if out['object_in_cabinet'] else 'outside'} the cabinet (the source episode succeeds)"
        )
    return out


def imported_check(ep_dir, ep, mesh, target, T_world_tgt) -> dict:
    """An import's replay in its own model with ``mesh`` (the target in its canonical frame, posed by
    ``T_world_tgt``) in the object body's place, with the library target's friction and its mass scaled with the
    hull's volume (:func:`pose6daug.objects.library.scaled_physics`, as the scene's replay has it)."""
    T_world_body = ep.matrices("T_world_obj")
    T_body_tgt = inv_T(T_world_body[0]) @ np.asarray(T_world_tgt)[0]
    v = np.asarray(mesh.vertices, float) @ T_body_tgt[:3, :3].T + T_body_tgt[:3, 3]
    physics = scaled_physics(target, mesh.vertices, mesh.faces)
    mass = physics["mass_kg"]
    xml = imported.target_model_xml((Path(ep_dir) / "source_model.xml").read_text(), ep.meta.get("object_body"), v,
                                    np.asarray(mesh.faces), mass, physics["friction"])  # fmt: skip
    out = {"run": True, "model": "the episode's own", "mass_kg": mass}
    out |= imported.replay_import(ep.meta, xml, ep.vectors("sim_state"), ep.vectors("action"), T_world_body[-1])
    if not out["success"]:
        out["reason"] = (
            f"physics: the recorded actions, replayed in the episode's own model with the target in its object's "
            f"place, fail the task's own success check ({out['check']}); the target ends "
            f"{100 * out['final_position_error_m']:.1f} cm from its final pose in the swap (the source succeeds)"
        )
    return out
