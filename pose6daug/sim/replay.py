"""An episode's recorded actions replayed open loop in physics with another object in the source's place: whether
the recorded motion still carries that object into the cabinet.  The swap's ``physics`` check, whose verdict the
quality stage reads (DESIGN.md section 4).

The recorded actions are replayed open loop through the episode's controller, as ``env.step`` would, so the arm
yields to the object as the recorded one would have (a target the fingers land on pushes the compliant arm off its
path, and the carry goes wrong from there).  MuJoCo is stepped directly, with robosuite's operational-space torque
computed without robosuite's per-step overhead (:mod:`pose6daug.sim.osc`, the same floats as ``env.step``): about 1
CPU s for an episode, where ``env.step`` took 6-9.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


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
    from pose6daug.core.settings import SceneParams
    from pose6daug.objects.library import entry_from_mesh
    from pose6daug.sim.scene import make_env  # robosuite: imported where a swap replays, not where it is rejected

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
    """From the recorded first state (``states (T, 1 + nq + nv)``, MuJoCo's flattened ``time, qpos, qvel``) with the
    object at ``T_world_obj[0]``, step the recorded ``actions (T, A)`` as ``env.step`` would
    (:func:`pose6daug.sim.osc.env_step`); the outcome, how far the object ends from ``T_world_obj[-1]``, and the
    finger joints at each frame (``finger_qpos (T, 2)``)."""
    from pose6daug.sim import jit
    from pose6daug.sim.osc import env_step

    env.sim.set_state_from_flattened(states[0])
    env.set_object_pose(T_world_obj[0])
    step = env_step(env)
    fingers = env.robots[0]._ref_gripper_joint_pos_indexes["right"]
    finger_qpos = [env.sim.data.qpos[fingers].copy()]
    for a in actions:
        step(a)
        finger_qpos.append(env.sim.data.qpos[fingers].copy())
    jit.mark_jit_warm()  # robosuite's jitted functions have run in this process
    final = env.T_world_obj()
    return {
        "success": bool(env.is_success()),
        "object_in_cabinet": bool(env.object_in_cabinet()),
        "final_position_error_m": float(np.linalg.norm(final[:3, 3] - T_world_obj[-1][:3, 3])),
        # the finger joints the replay closed on the object, one row per recorded frame (the quality stage renders
        # its reference at them)
        "finger_qpos": np.round(np.asarray(finger_qpos[: len(states)]), 6).tolist(),
    }
