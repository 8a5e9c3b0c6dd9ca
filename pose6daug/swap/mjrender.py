"""MuJoCo's own renders for the swap, in the episode's model: its lights, its cameras at every recorded state (the
wrist camera too), the target's mesh with its texture and the library's material.  Depth comes from the same pass as
colour.  Each render draws a subset of the model's geoms, the others hidden:

* ``scene``: the static scene (fixtures, floor, walls; not the robot, not the object);
* ``robot``: the robot at the recorded state;
* ``source``: the scene with the source object at its recorded ``T_world_obj``;
* ``target``: the target at the swap's pose, with the scene where the model's lights cast shadows (else alone);
* ``world``: the scene and the robot, for re-drawing the robot where retargeted fingers change it.

The plates stage (:func:`restore_plate`, once per episode) uses the first three: where the source object hid the
robot (the fingers behind it), the plate's hole shows what lay behind the robot; the robot's render fills it
wherever it is nearer than the plate.  Where a light casts shadows, the source's shadow leaves the plate
(differential rendering: the plate times ``scene / source`` where it shows that surface).  The swap
(:func:`render_target`) renders the target: its pixels where it is nearer than the scene, and its shadow (the plate
times ``target / scene``).

The model: an imported episode's ``source_model.xml``; the project's scene rebuilt from ``meta.json: scene``.  Its
own object is hidden; the source and the target come in as mocap bodies.  The plates stage writes it
(``model.xml``) so that no swap rebuilds it.  A folder episode without a model keeps the ray caster.
"""

from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from pose6daug.core.contract import LABEL_BACKGROUND, LABEL_FIXTURE, LABEL_OBJECT, LABEL_ROBOT, CameraFrames
from pose6daug.core.geometry import quat_wxyz_from_matrix
from pose6daug.swap.composite import composite, lost_to_plate

TARGET, SOURCE = "pose6daug_target", "pose6daug_source"
# in the plates folder: the episode's model, its object hidden, the source as a mocap body
MODEL_FILE = "model.xml"
HIDDEN_GROUP = 5  # a geom group no render enables
SHADOW_RATIO_RANGE = (0.2, 5.0)  # a ratio outside it is not a shadow (a surface the two renders disagree on)
SAME_SURFACE = 0.01  # the plate shows the model's scene surface where their depths agree within this share
POSE_TOL = 1e-4  # a static camera's render is reused while the subset's pose moves less than this (m, rotation)


def has_model(ep) -> bool:
    """Whether the episode has a model to render in (an import's own, or the project's scene) and the recorded
    simulator states to pose it by (a real rig's folder has neither)."""
    model = (ep.dir / "source_model.xml").exists() or bool(ep.meta.get("scene"))
    return model and "sim_state" in ep.trajectory.columns


def episode_model_xml(ep, source_mesh) -> str:
    """The episode's model (its object's body named in the root's ``pose6daug_object_body``, hidden in every
    render) and the source object
    ``source_mesh`` (trimesh, in the frame ``T_world_obj`` refers to) as a mocap body ``pose6daug_source``."""
    if (ep.dir / "source_model.xml").exists():
        body = ep.meta.get("object_body")
        if not body:
            raise ValueError(f"{ep.dir}/meta.json: an imported episode names its 'object_body'")
        xml = (ep.dir / "source_model.xml").read_text()
    else:
        from pose6daug.core.settings import SceneParams
        from pose6daug.sim.scene import make_env

        env = make_env(None, scene=SceneParams.from_dict(ep.meta.get("scene")))  # the object, a box: hidden
        try:
            xml, body = env.model.get_xml(), env.obj.root_body
        finally:
            env.close()
    root = ET.fromstring(xml)
    root.set("pose6daug_object_body", body)
    if not any(b.get("name") == body for b in root.iter("body")):
        raise ValueError(f"{ep.dir}: the model has no body {body!r} (meta.json: object_body)")
    _add_mesh(root, SOURCE, source_mesh, None, rgba=(0.5, 0.5, 0.5, 1))
    return ET.tostring(root, encoding="unicode")


def _add_mesh(root, name: str, mesh, folder: Path | None, rgba=None) -> None:
    """A mocap body ``name`` with one visual mesh geom: textured with the library's material (``folder``: where its
    OBJ and texture go), or in one colour (the mesh inlined in the XML)."""
    from pose6daug.objects.library import TexturedMesh, write_obj

    asset = root.find("asset")
    if asset is None:
        asset = ET.SubElement(root, "asset")
    geom = {"name": name, "type": "mesh", "mesh": name, "contype": "0", "conaffinity": "0", "group": "1"}
    if folder is None:
        v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces)
        ET.SubElement(asset, "mesh", name=name, vertex=" ".join(f"{x:.7g}" for x in v.ravel()),
                      face=" ".join(map(str, f.ravel())))  # fmt: skip
        geom["rgba"] = " ".join(f"{x:g}" for x in rgba)
    else:
        visual = mesh.visual
        material = getattr(visual, "material", None)
        image = getattr(material, "baseColorTexture", None) or getattr(material, "image", None)
        if getattr(visual, "uv", None) is None or image is None:
            raise ValueError(f"target mesh {name!r}: a textured mesh (per-vertex UVs and an image) is needed")
        verts, faces, uv = np.asarray(mesh.vertices, float), np.asarray(mesh.faces), np.asarray(visual.uv)
        write_obj(folder / f"{name}.obj", TexturedMesh(verts, faces, uv))
        image.convert("RGB").save(folder / f"{name}.png")
        ET.SubElement(asset, "mesh", name=name, file=str(folder / f"{name}.obj"))
        ET.SubElement(asset, "texture", name=name, type="2d", file=str(folder / f"{name}.png"))
        ET.SubElement(asset, "material", name=name, texture=name, specular="0.2", shininess="0.2")
        geom["material"] = name
    body = ET.SubElement(root.find("worldbody"), "body", name=name, mocap="true", pos="0 0 -10")
    ET.SubElement(body, "geom", geom)


class ModelRenderer:
    """Renders subsets of an episode's model (:func:`episode_model_xml`, optionally with the target added) at its
    recorded states."""

    def __init__(self, ep, xml: str, target_mesh=None, shadows: bool = True):
        import mujoco

        from pose6daug.sim.render import MultiCameraRenderer
        from pose6daug.sources.model import body_id, subtree, tree_labels

        root = ET.fromstring(xml)
        body = root.attrib.pop("pose6daug_object_body")
        with tempfile.TemporaryDirectory() as tmp:
            if target_mesh is not None:
                _add_mesh(root, TARGET, target_mesh, Path(tmp))
            self.model = m = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
        self.data = mujoco.MjData(m)
        obj = body_id(m, body, f"{ep.dir}: model")
        labels, special = tree_labels(m, obj), subtree(m, obj)[m.geom_bodyid]
        names = [n for n in (TARGET, SOURCE) if mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) >= 0]
        gid = {n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in names}
        self.mocap = {n: m.body_mocapid[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)] for n in names}
        special[list(gid.values())] = True
        labels[list(gid.values())] = LABEL_OBJECT
        scene = ~special & np.isin(labels, (0, LABEL_FIXTURE))
        self.group = m.geom_group.copy()
        self.shadows = shadows and bool(m.light_castshadow.any())  # robosuite's arenas' lights cast none
        self.sets = {"scene": scene, "robot": labels == LABEL_ROBOT, "world": scene | (labels == LABEL_ROBOT)}
        for key, n in (("target", TARGET), ("source", SOURCE)):
            if n in gid:
                self.sets[key] = scene.copy() if self.shadows else np.zeros(m.ngeom, bool)
                self.sets[key][gid[n]] = True
        if TARGET in gid:  # the whole scene with the target: the simulator's render (the ablation's ceiling)
            self.sets["simulator"] = scene | self.sets["robot"]
            self.sets["simulator"][gid[TARGET]] = True
        cameras = ep.meta.get("mujoco_cameras")
        if not cameras:
            raise ValueError(f"{ep.dir}/meta.json: no 'mujoco_cameras' (the model's camera of each view)")
        H, W = ep.meta["image_size"]
        self.r = MultiCameraRenderer(m, {c: cameras[c] for c in ep.cameras}, W, H, shadows=True, labels=labels)
        self.far = 0.5 * self.r._far  # nothing drawn: the far plane (float32 z-buffer: only just below it)
        self.states = ep.vectors("sim_state")
        self.T_world_obj = ep.matrices("T_world_obj")
        self.static = {
            c: bool(np.allclose(ep.T_cam_world[c], ep.T_cam_world[c][0], atol=1e-9)) for c in ep.cameras
        }
        self._cache: dict = {}
        self._fingers = None

    def set_frame(self, t: int, T_world_tgt: np.ndarray | None = None, finger_offsets=None) -> None:
        """The model at the recorded state of frame ``t``, the target at ``T_world_tgt``; ``finger_offsets (2,)``:
        the left and right pad moved outward by as much along the closing axis (retargeted fingers,
        :mod:`pose6daug.swap.fingers`)."""
        import mujoco

        m, d, s = self.model, self.data, self.states[t]
        d.time = s[0]
        d.qpos[:] = s[1 : 1 + m.nq]
        d.qvel[:] = s[1 + m.nq : 1 + m.nq + m.nv]
        for name, T in ((TARGET, T_world_tgt), (SOURCE, self.T_world_obj[t])):
            if name in self.mocap and T is not None:
                d.mocap_pos[self.mocap[name]] = T[:3, 3]
                d.mocap_quat[self.mocap[name]] = quat_wxyz_from_matrix(T[:3, :3])
        self._pose = {"scene": None, "robot": None, "target": T_world_tgt, "source": self.T_world_obj[t],
                      "simulator": None, "world": None}  # fmt: skip
        mujoco.mj_forward(m, d)
        if finger_offsets is not None and np.any(finger_offsets):
            fj = self.finger_joints
            d.qpos[fj.qpos_adr] = fj.qpos(d, finger_offsets)
            mujoco.mj_forward(m, d)

    @property
    def finger_joints(self):
        """The model's finger joints (:class:`pose6daug.swap.fingers.FingerJoints`)."""
        from pose6daug.swap.fingers import FingerJoints

        if self._fingers is None:
            self._fingers = FingerJoints(self.model)
        return self._fingers

    def render(self, subset: str, cameras, segmentation: bool = False) -> dict:
        """Per camera ``(rgb uint8, depth float32)`` (and ``seg`` with ``segmentation``) of the geoms of ``subset``
        alone at the frame last set.  A static camera's render of the scene, or of an object that has not moved, is
        reused."""
        pose = self._pose[subset]
        todo = []
        for c in cameras:
            hit = self._cache.get((subset, c))
            if not (self.static[c] and subset not in ("robot", "simulator", "world") and hit is not None) or (
                pose is not None and not np.allclose(hit[0], pose, atol=POSE_TOL)
            ):
                todo.append(c)
        if todo:
            self.model.geom_group[:] = np.where(self.sets[subset], self.group, HIDDEN_GROUP)
            out = self.r.render(self.data, segmentation=segmentation, cameras=todo)
            for c in todo:
                self._cache[(subset, c)] = (pose, out[c] if segmentation else out[c][:2])
        return {c: self._cache[(subset, c)][1] for c in cameras}

    def close(self) -> None:
        self.r.close()


def _ratio(num, den):
    """Per pixel and channel ``num / den`` of two renders, 1 where it is no shadow's (outside
    ``SHADOW_RATIO_RANGE``)."""
    r = (num.astype(np.float32) + 1.0) / (den.astype(np.float32) + 1.0)
    return np.where((r < SHADOW_RATIO_RANGE[0]) | (r > SHADOW_RATIO_RANGE[1]), 1.0, r)


def relight(rgb, depth, seg, ratio, scene_depth):
    """The plate scaled by ``ratio`` where it shows the model's scene surface (scene label, same depth)."""
    on_scene = np.isin(seg, (LABEL_BACKGROUND, LABEL_FIXTURE)) & (
        np.abs(depth - scene_depth) < SAME_SURFACE * scene_depth
    )
    return np.clip(rgb * np.where(on_scene[..., None], ratio, 1.0), 0, 255).astype(np.uint8)


def restore_plate(ep, plates: dict, xml: str) -> dict:
    """In place, every camera's plate (``rgb``, ``depth``, ``seg``, ``hole``): the robot rendered at the recorded state
    where the source object hid it (inside the hole, nearer than the fill), and the source's shadow divided out where
    the model's lights cast one.  Returns per camera the pixels restored (robot) and relit (shadow)."""
    from scipy.ndimage import binary_dilation

    mr = ModelRenderer(ep, xml)
    cams = list(ep.cameras)
    stats = {c: {"robot_restored_pixels": 0, "shadow_relit_pixels": 0} for c in cams}
    try:
        for t in range(ep.n_frames):
            mr.set_frame(t)
            # the robot, where the hole touches it in the recording: the source object may have hidden part of it
            near = [c for c in cams if (binary_dilation(plates[c]["hole"][t], iterations=2)
                                        & (ep.frames[c].seg[t] == LABEL_ROBOT)).any()]  # fmt: skip
            robot = mr.render("robot", near) if near else {}
            scene = mr.render("scene", cams) if mr.shadows else {}
            source = mr.render("source", cams) if mr.shadows else {}
            for c in cams:
                p = plates[c]
                rgb, depth, seg = p["rgb"][t], p["depth"][t], p["seg"][t]
                if c in robot:
                    r_rgb, r_d = robot[c]
                    fill = p["hole"][t] & (r_d < depth) & (r_d < mr.far)
                    rgb[fill], depth[fill], seg[fill] = r_rgb[fill], r_d[fill], LABEL_ROBOT
                    stats[c]["robot_restored_pixels"] += int(fill.sum())
                if mr.shadows:
                    ratio = _ratio(scene[c][0], source[c][0])
                    before = rgb.copy()
                    rgb[:] = relight(rgb, depth, seg, ratio, scene[c][1])
                    stats[c]["shadow_relit_pixels"] += int((rgb != before).any(-1).sum())
    finally:
        mr.close()
    return stats


def repaint_robot(mr: ModelRenderer, t: int, offsets, plates: dict, cameras) -> dict:
    """In place, frame ``t`` of every camera's plate re-drawn where the robot's render changes when its fingers
    move by ``offsets (2,)`` (:mod:`pose6daug.swap.fingers`): there the plate takes the render of the scene and the
    robot at the new finger joints (the new fingers; a robot-free background where the recorded ones were).
    Returns per camera the pixels re-drawn."""
    mr.set_frame(t)
    before = mr.render("world", cameras)
    mr.set_frame(t, None, offsets)
    after = mr.render("world", cameras, segmentation=True)
    out = {}
    for c in cameras:
        (b_rgb, b_d), (a_rgb, a_d, a_seg) = before[c], after[c]
        changed = (np.abs(a_d - b_d) > 1e-4 * np.minimum(a_d, b_d)) | (a_rgb != b_rgb).any(-1)
        p = plates[c]
        p["rgb"][t][changed], p["depth"][t][changed], p["seg"][t][changed] = (
            a_rgb[changed], a_d[changed], a_seg[changed])  # fmt: skip
        out[c] = int(changed.sum())
    return out


def render_target(mr: ModelRenderer, t: int, T_world_tgt: np.ndarray, cameras, finger_offsets=None) -> dict:
    """Per camera ``(rgb, depth with inf off the target, mask, shadow ratio or None)`` of the target at frame ``t``."""
    mr.set_frame(t, T_world_tgt, finger_offsets)
    tgt = mr.render("target", cameras)
    scene = mr.render("scene", cameras) if mr.shadows else {}
    out = {}
    for c in cameras:
        rgb, d = tgt[c]
        if mr.shadows:
            s_rgb, s_d = scene[c]
            mask = d < s_d - 1e-4
            ratio = np.where(mask[..., None], 1.0, _ratio(rgb, s_rgb))
            out[c] = (rgb, np.where(mask, d, np.inf).astype(np.float32), mask, ratio, s_d)
        else:
            mask = d < mr.far
            out[c] = (rgb, np.where(mask, d, np.inf).astype(np.float32), mask, None, None)
    return out


def render_composite_mujoco(mr: ModelRenderer, T_world_tgt, plates: dict, ep, finger_offsets=None):
    """Every camera's frames: the plate, with the robot re-drawn where retargeted fingers (``finger_offsets (T,
    2)``, :mod:`pose6daug.swap.fingers`) change it, relit by the target's shadow where it shows the model's scene,
    then the target over it by depth (:func:`pose6daug.swap.composite.composite`).  Returns ``(frames, counts,
    repainted)``: per camera ``CameraFrames``, ``(interior, lost)`` per frame
    (:func:`pose6daug.swap.composite.lost_to_plate`) and the robot's pixels re-drawn per frame."""
    cams = list(ep.cameras)
    counts = {c: (np.zeros(ep.n_frames, np.int64), np.zeros(ep.n_frames, np.int64)) for c in cams}
    repainted = {c: np.zeros(ep.n_frames, np.int64) for c in cams}
    for t in range(ep.n_frames):
        offsets = None if finger_offsets is None else finger_offsets[t]
        if offsets is not None and np.abs(offsets).max() > 1e-5:
            for c, k in repaint_robot(mr, t, offsets, plates, cams).items():
                repainted[c][t] = k
        for c, (rgb, depth, mask, ratio, scene_depth) in render_target(
            mr, t, T_world_tgt[t], cams, offsets
        ).items():
            p = plates[c]
            if ratio is not None:
                p["rgb"][t] = relight(p["rgb"][t], p["depth"][t], p["seg"][t], ratio, scene_depth)
            src = ep.frames[c].seg[t] == LABEL_OBJECT
            counts[c][0][t], counts[c][1][t] = lost_to_plate(mask, p["seg"][t], src, depth < p["depth"][t])
            p["rgb"][t], p["depth"][t], p["seg"][t] = composite(
                p["rgb"][t], p["depth"][t], p["seg"][t], rgb, depth, mask
            )
    frames = {c: CameraFrames(plates[c]["rgb"], plates[c]["depth"], plates[c]["seg"]) for c in cams}
    return frames, counts, repainted


def render_simulator(mr: ModelRenderer, T_world_tgt, ep, finger_offsets=None) -> dict:
    """The ablation's appearance ceiling: per camera the whole scene rendered by MuJoCo (colour, depth, labels) with
    the target at ``T_world_tgt`` and the robot at the recorded states (its fingers moved by ``finger_offsets``
    where retargeted), the source object hidden."""
    out = {c: ([], [], []) for c in ep.cameras}
    for t in range(ep.n_frames):
        mr.set_frame(t, T_world_tgt[t], None if finger_offsets is None else finger_offsets[t])
        for c, arrays in mr.render("simulator", list(ep.cameras), segmentation=True).items():
            for lst, a in zip(out[c], arrays, strict=False):
                lst.append(a)
    return {c: CameraFrames(*(np.stack(x) for x in out[c])) for c in ep.cameras}
