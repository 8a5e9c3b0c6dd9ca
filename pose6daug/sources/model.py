"""What an imported episode takes from its own MuJoCo model: asset paths that resolve on this machine, the body tree
(segmentation labels, the manipulated object), the object's mesh from its geoms, and the support surfaces."""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from pose6daug.core.contract import LABEL_FIXTURE, LABEL_MARKER, LABEL_OBJECT, LABEL_ROBOT
from pose6daug.core.geometry import T_from_pos_mat, inv_T
from pose6daug.sim.render import ROBOT_PREFIXES

FILE_ELEMENTS = ("mesh", "texture", "hfield", "skin")


def resolve_assets(xml: str, env=None, where: str = "model_file") -> str:
    """The model XML with every asset file path resolved on this machine.  Paths recorded on another machine (the
    known pitfall of moved robosuite assets) are first rewritten by robosuite's own ``env.edit_model_xml`` (any
    path through a ``robosuite`` folder, to the installed one), then any still missing is looked up after its
    ``models/assets/`` part in the installed robosuite's assets.  An asset found nowhere is an error naming it."""
    import robosuite

    if env is not None:
        xml = env.edit_model_xml(xml)
    root = ET.fromstring(xml)
    assets = Path(robosuite.models.assets_root)
    missing = []
    for tag in FILE_ELEMENTS:
        for elem in root.iter(tag):
            f = elem.get("file")
            if not f or (os.path.isabs(f) and Path(f).exists()):
                continue
            tail = f.replace("\\", "/").rpartition("models/assets/")[2] if "models/assets/" in f else None
            if tail and (assets / tail).exists():
                elem.set("file", str(assets / tail))
            elif not Path(f).exists():
                missing.append(f)
    if missing:
        raise ValueError(
            f"{where}: {len(missing)} asset files found neither where recorded nor in the installed robosuite "
            f"({assets}): {missing[:3]}{' ...' if len(missing) > 3 else ''}"
        )
    return ET.tostring(root, encoding="unicode")


def subtree(model, body_id: int) -> np.ndarray:
    """Whether each body is ``body_id`` or below it, (nbody,) bool."""
    inside = np.zeros(model.nbody, bool)
    inside[body_id] = True
    for b in range(body_id + 1, model.nbody):  # MuJoCo orders bodies parent first
        inside[b] = inside[model.body_parentid[b]]
    return inside


def marker_bodies(model, object_body: int) -> list[int]:
    """Visual-only markers: bodies (not the world, the robot or the object) with geoms, none of which collides
    (``contype`` and ``conaffinity`` 0), as robosuite's ``Visual*`` objects (the goal markers of PickPlace)."""
    obj = subtree(model, object_body)
    out = []
    for b in range(1, model.nbody):
        geoms = np.flatnonzero(model.geom_bodyid == b)
        if obj[b] or model.body(b).name.startswith(ROBOT_PREFIXES) or not len(geoms):
            continue
        if not (model.geom_contype[geoms].any() or model.geom_conaffinity[geoms].any()):
            out.append(b)
    return out


def tree_labels(model, object_body: int) -> np.ndarray:
    """Label of every geom (ngeom,) uint8 from the model's body tree: the robot (bodies named with robosuite's robot,
    gripper and mount prefixes), the object (the subtree of ``object_body``), visual-only markers
    (:func:`marker_bodies`), other fixtures (any other body's geoms) and background (the world body's own geoms:
    floor, walls)."""
    obj = subtree(model, object_body)
    robot = np.array([model.body(b).name.startswith(ROBOT_PREFIXES) for b in range(model.nbody)])
    markers = set(marker_bodies(model, object_body))
    labels = np.zeros(model.ngeom, np.uint8)
    for g in range(model.ngeom):
        b = model.geom_bodyid[g]
        if obj[b]:
            labels[g] = LABEL_OBJECT
        elif robot[b]:
            labels[g] = LABEL_ROBOT
        elif b in markers:
            labels[g] = LABEL_MARKER
        elif b != 0:
            labels[g] = LABEL_FIXTURE
    return labels


def free_bodies(model) -> list[str]:
    """Bodies with a free joint outside the robot: the candidates for the manipulated object."""
    out = []
    for j in range(model.njnt):
        if model.jnt_type[j] == 0:  # mjJNT_FREE
            name = model.body(model.jnt_bodyid[j]).name
            if not name.startswith(ROBOT_PREFIXES):
                out.append(name)
    return out


def body_id(model, name: str, where: str) -> int:
    """The id of body ``name``; an unknown name is an error listing the free bodies the model has."""
    import mujoco

    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if b < 0:
        raise ValueError(
            f"{where}: unknown object body {name!r}; the model's free bodies are {free_bodies(model)}"
        )
    return b


def _geom_colour(model, g: int) -> np.ndarray:
    """A geom's RGBA (uint8): its material's colour, times its texture's mean colour where it has one."""
    m = model.geom_matid[g]
    rgba = model.mat_rgba[m].copy() if m >= 0 else model.geom_rgba[g].copy()
    if m >= 0:
        tex = model.mat_texid[m].max()  # any texture role
        if tex >= 0 and model.tex_nchannel[tex] >= 3:
            a, n = model.tex_adr[tex], model.tex_width[tex] * model.tex_height[tex] * model.tex_nchannel[tex]
            pix = model.tex_data[a : a + n].reshape(-1, model.tex_nchannel[tex])[:, :3]
            rgba[:3] *= pix.mean(0) / 255.0
    return np.clip(np.round(rgba * 255), 0, 255).astype(np.uint8)


def _geom_mesh(model, g: int):
    """The geom's surface in its own frame (trimesh), mesh or primitive; None for a plane or a zero-size geom."""
    import trimesh

    kind, size = int(model.geom_type[g]), model.geom_size[g]
    if kind == 7:  # mjGEOM_MESH
        m = model.geom_dataid[g]
        v0, nv = model.mesh_vertadr[m], model.mesh_vertnum[m]
        f0, nf = model.mesh_faceadr[m], model.mesh_facenum[m]
        return trimesh.Trimesh(
            model.mesh_vert[v0 : v0 + nv].copy(), model.mesh_face[f0 : f0 + nf].copy(), process=False
        )
    if kind == 6:
        return trimesh.creation.box(extents=2 * size)
    if kind == 2:
        return trimesh.creation.icosphere(subdivisions=3, radius=size[0])
    if kind == 5:
        return trimesh.creation.cylinder(radius=size[0], height=2 * size[1], sections=32)
    if kind == 3:
        return trimesh.creation.capsule(radius=size[0], height=2 * size[1], count=[32, 16])
    if kind == 4:
        s = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        s.vertices *= size[:3]
        return s
    return None


def object_mesh(model, data, object_body: int):
    """The object's mesh (trimesh, vertex colours) in the frame of ``object_body`` (the frame its pose refers to),
    from the geoms of its subtree, mesh and primitive alike: the visual geoms (group 1, robosuite's), or every geom
    when it has none, posed as in ``data`` (after ``mj_forward``)."""
    import trimesh

    obj = subtree(model, object_body)
    geoms = [g for g in range(model.ngeom) if obj[model.geom_bodyid[g]]]
    visual = [g for g in geoms if model.geom_group[g] == 1]
    T_world_body = T_from_pos_mat(data.xpos[object_body], data.xmat[object_body])
    parts = []
    for g in visual or geoms:
        m = _geom_mesh(model, g)
        if m is None or not len(m.faces):
            continue
        T_world_geom = T_from_pos_mat(data.geom_xpos[g], data.geom_xmat[g])
        m.apply_transform(inv_T(T_world_body) @ T_world_geom)
        m.visual = trimesh.visual.ColorVisuals(
            m, vertex_colors=np.tile(_geom_colour(model, g), (len(m.vertices), 1))
        )
        parts.append(m)
    if not parts:
        raise ValueError(f"object body {model.body(object_body).name!r} has no geoms with a surface")
    return trimesh.util.concatenate(parts)


def model_supports(model, data, exclude: np.ndarray) -> list[dict]:
    """Horizontal support surfaces of the model: the top faces of the axis-aligned (about z) box geoms of bodies
    fixed to the world (tables, bins, counters), not in ``exclude`` (nbody,) and not the robot's."""
    out = []
    for g in range(model.ngeom):
        b = model.geom_bodyid[g]
        if model.geom_type[g] != 6 or exclude[b] or model.body(b).name.startswith(ROBOT_PREFIXES):
            continue
        if model.body_weldid[b] != 0:  # moves: not a support
            continue
        R = data.geom_xmat[g].reshape(3, 3)
        axis = int(np.argmax(np.abs(R[2])))  # the geom axis along world z
        if abs(R[2, axis]) < 0.999:
            continue
        half = np.abs(R) @ model.geom_size[g]  # its world-axis half extents
        c = data.geom_xpos[g]
        out.append(
            {
                "name": model.geom(g).name or f"geom{g}",
                "x": [float(c[0] - half[0]), float(c[0] + half[0])],
                "y": [float(c[1] - half[1]), float(c[1] + half[1])],
                "z": float(c[2] + half[2]),
            }
        )
    return out


def T_world_body(data, body: int) -> np.ndarray:
    return T_from_pos_mat(data.xpos[body], data.xmat[body])


def model_lighting(model, data) -> dict:
    """The ray caster's lighting (:class:`pose6daug.swap.raycast.Lighting`) from the model's lights, as MuJoCo's
    fixed-function lighting combines them: ``ambient`` the mean over RGB of the headlight's and every light's
    ambient term plus the headlight's diffuse term times 0.6 (it shines from the camera: a surface faces it at
    about 53 degrees on average), ``diffuse`` the mean of the other lights' diffuse terms, ``direction_world`` their
    diffuse-weighted mean direction (world, after ``mj_forward``)."""
    head = model.vis.headlight
    ambient = float(np.mean(head.ambient)) * float(head.active) + float(model.light_ambient.mean(1).sum())
    ambient += 0.6 * float(np.mean(head.diffuse)) * float(head.active)
    weights = model.light_diffuse.mean(1) * (model.light_active if hasattr(model, "light_active") else 1)
    if model.nlight and weights.sum() > 0:
        d = (data.light_xdir * weights[:, None]).sum(0)
        direction = d / max(np.linalg.norm(d), 1e-9)
    else:
        direction = np.array([0.0, 0.0, -1.0])
    return {"direction_world": [float(x) for x in direction], "ambient": ambient, "diffuse": float(weights.sum())}
