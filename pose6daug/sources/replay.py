"""An imported demonstration replayed in its own model with another object in its object's place, as robosuite's own
playback does (``reset_from_xml_string``, the first recorded state, the recorded actions through ``env.step``):
the swap's ``physics`` check for episodes imported from robosuite, robomimic or MimicGen HDF5 files, which carry
their model (``source_model.xml``), states, actions and environment (``meta.json: source.env_name, env_kwargs``).

The object's body keeps its name, joint and every geom robosuite's environment refers to (its success check and
rewards read them), but those geoms stop colliding and weigh nothing; one collision geom of the target's mesh, in
the body's frame, with the target's mass and friction, takes their place.  The verdict is the environment's own
success check at the last step, with how far the object's body ends from where the recording (and so the swap)
puts it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

TARGET_GEOM = "pose6daug_target"


def can_replay(ep_dir, ep) -> bool:
    """An imported episode whose source succeeded, with its model, environment, object body, states and actions."""
    recorded = {"sim_state", "action"} <= set(ep.trajectory.columns)
    meta = ep.meta
    return (
        recorded
        and (Path(ep_dir) / "source_model.xml").exists()
        and bool((meta.get("source") or {}).get("env_name"))
        and bool(meta.get("object_body"))
        and bool(meta.get("success"))
    )


def target_model_xml(
    xml: str, body: str, vertices: np.ndarray, faces: np.ndarray, mass_kg: float, friction
) -> str:
    """The model ``xml`` with the target (``vertices`` in the frame of body ``body``) colliding in its object's
    place: the body's own geoms keep their names but neither collide nor weigh anything."""
    root = ET.fromstring(xml)
    node = next((b for b in root.iter("body") if b.get("name") == body), None)
    if node is None:
        raise ValueError(f"the model has no body {body!r} (meta.json: object_body)")
    for g in node.findall("geom"):
        g.set("contype", "0")
        g.set("conaffinity", "0")
        g.set("mass", "0")
        g.attrib.pop("density", None)
    for inertial in node.findall("inertial"):  # the target's geom gives the body its mass and inertia
        node.remove(inertial)
    asset = root.find("asset")
    if asset is None:
        asset = ET.SubElement(root, "asset")
    v, f = np.asarray(vertices, float), np.asarray(faces)
    ET.SubElement(asset, "mesh", name=TARGET_GEOM, vertex=" ".join(f"{x:.7g}" for x in v.ravel()),
                  face=" ".join(map(str, f.ravel())))  # fmt: skip
    ET.SubElement(node, "geom", name=TARGET_GEOM, type="mesh", mesh=TARGET_GEOM, mass=f"{mass_kg:.6g}",
                  friction=" ".join(f"{x:g}" for x in friction), condim="6", solref="0.01 1",
                  solimp="0.95 0.99 0.001", group="0", rgba="0.5 0.5 0.5 1")  # fmt: skip
    return ET.tostring(root, encoding="unicode")


def replay_import(
    meta: dict, xml: str, states: np.ndarray, actions: np.ndarray, T_world_body_end: np.ndarray
) -> dict:
    """From the first recorded state, the recorded ``actions`` stepped through ``env.step`` in the model ``xml``
    (:func:`target_model_xml`): ``success`` (the environment's own check at the end), the body's final position
    and its distance from ``T_world_body_end`` (where the recording ends it)."""
    from pose6daug.sources.hdf5 import make_source_env
    from pose6daug.sources.model import T_world_body, body_id

    args = meta.get("source") or {}
    where = f"meta.json: source.env_name ({args['env_name']})"
    env = make_source_env(args["env_name"], dict(args.get("env_kwargs") or {}), where)
    try:
        env.reset()
        env.reset_from_xml_string(xml)
        env.sim.set_state_from_flattened(states[0])
        env.sim.forward()
        for a in actions:
            env.step(a)
        success = bool(env._check_success())
        model, data = env.sim.model._model, env.sim.data._data
        final = T_world_body(data, body_id(model, meta.get("object_body"), where))
    finally:
        env.close()
    error = float(np.linalg.norm(final[:3, 3] - np.asarray(T_world_body_end)[:3, 3]))
    return {"success": success, "final_position_m": final[:3, 3].tolist(), "final_position_error_m": error,
            "steps": len(actions), "check": f"{args['env_name']}._check_success"}  # fmt: skip
