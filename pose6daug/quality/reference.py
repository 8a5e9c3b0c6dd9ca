"""MuJoCo's own render of a swap in an imported episode's model: the episode's model (``source_model.xml``) with the
target mesh added as a mocap body at ``T_world_tgt``, the robot at each recorded state and the source object moved
out of sight.  The measure of what the swap's ray caster should have drawn."""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from pose6daug.core.contract import LABEL_OBJECT
from pose6daug.core.geometry import quat_wxyz_from_matrix
from pose6daug.sim.render import MultiCameraRenderer
from pose6daug.sources.model import body_id, subtree, tree_labels

TARGET = "pose6daug_target"


def model_with_target(xml: str, mesh_file: Path, rgba=(0.8, 0.6, 0.2, 1.0)) -> str:
    """The model XML with a mocap body ``pose6daug_target`` whose one visual geom is the mesh ``mesh_file``
    (no collisions: the recorded states, whose layout a mocap body does not change, stay valid)."""
    root = ET.fromstring(xml)
    asset = root.find("asset")
    if asset is None:
        asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "mesh", name=TARGET, file=str(mesh_file))
    body = ET.SubElement(root.find("worldbody"), "body", name=TARGET, mocap="true", pos="0 0 -10")
    ET.SubElement(body, "geom", name=TARGET, type="mesh", mesh=TARGET, contype="0", conaffinity="0", group="1",
                  rgba=" ".join(map(str, rgba)))  # fmt: skip
    return ET.tostring(root, encoding="unicode")


def render_swap_reference(src_dir, T_world_tgt: np.ndarray, mesh, frames) -> dict:
    """Per camera ``(rgb, depth, seg)`` stacks at ``frames``: the source episode's model and recorded states with
    the target ``mesh`` (trimesh, in the frame ``T_world_tgt (T, 4, 4)`` refers to) in place of the source object,
    which is moved 10 m below the floor.  Labels: the target is the object; the rest as the import labelled it."""
    import mujoco

    from pose6daug.core.contract import load_episode

    src_dir = Path(src_dir)
    ep = load_episode(src_dir, frames=False)
    if not (src_dir / "source_model.xml").exists():
        raise FileNotFoundError(f"{src_dir}/source_model.xml: not an imported episode (no model of its own)")
    try:  # MuJoCo draws the mesh in one colour: the mean of the target's
        rgba = tuple(np.asarray(mesh.visual.to_color().vertex_colors, float)[:, :4].mean(0) / 255.0)
    except (AttributeError, ValueError, IndexError):
        rgba = (0.8, 0.6, 0.2, 1.0)
    with tempfile.TemporaryDirectory() as tmp:
        stl = Path(tmp) / "target.stl"
        mesh.export(stl)
        xml = model_with_target((src_dir / "source_model.xml").read_text(), stl, rgba)
        model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    body, cameras = ep.meta.get("object_body"), ep.meta.get("mujoco_cameras")
    if not body or not cameras:
        raise ValueError(f"{src_dir}/meta.json: an imported episode names its 'object_body' and 'mujoco_cameras'")
    obj = body_id(model, body, str(src_dir))
    labels = tree_labels(model, obj)
    labels[subtree(model, obj)[model.geom_bodyid]] = 0
    labels[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, TARGET)] = LABEL_OBJECT
    mocap = model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, TARGET)]
    jnt = [j for j in range(model.njnt) if model.jnt_bodyid[j] == obj and model.jnt_type[j] == 0]
    states = ep.vectors("sim_state")
    H, W = ep.meta["image_size"]
    out = {c: ([], [], []) for c in ep.cameras}
    with MultiCameraRenderer(model, cameras, W, H, labels=labels) as r:
        for t in frames:
            data.time = states[t][0]
            data.qpos[:] = states[t][1 : 1 + model.nq]
            data.qvel[:] = states[t][1 + model.nq : 1 + model.nq + model.nv]
            if jnt:
                data.qpos[model.jnt_qposadr[jnt[0]] + 2] -= 10.0  # the source object, out of sight
            data.mocap_pos[mocap] = T_world_tgt[t][:3, 3]
            data.mocap_quat[mocap] = quat_wxyz_from_matrix(T_world_tgt[t][:3, :3])
            mujoco.mj_forward(model, data)
            res = r.render(data)
            for c in ep.cameras:
                for lst, arr in zip(out[c], res[c], strict=False):
                    lst.append(arr)
    return {c: tuple(np.stack(x) for x in out[c]) for c in ep.cameras}
