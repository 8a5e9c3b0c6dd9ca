"""``scene.geometry.robot_visual: lowpoly``: the robot's visual meshes decimated and cached, the physics untouched,
the rendered robot where the full one is."""

from __future__ import annotations

import numpy as np
import pytest

from pose6daug.core.contract import LABEL_ROBOT
from pose6daug.core.settings import ConfigError, SceneParams
from pose6daug.sim import robot_mesh
from pose6daug.sim.scene import CAMERAS, make_env

FACES = 20000


def _robot_visual_mesh_faces(env) -> int:
    """Faces of the distinct meshes of the robot's visual geoms (group 1, robot label)."""
    import mujoco

    from pose6daug.sim.render import geom_labels

    m = env.sim.model._model
    g = np.flatnonzero(
        (geom_labels(m) == LABEL_ROBOT) & (m.geom_group == 1) & (m.geom_type == mujoco.mjtGeom.mjGEOM_MESH)
    )
    return int(m.mesh_facenum[np.unique(m.geom_dataid[g])].sum())


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    path = tmp_path_factory.mktemp("robot_meshes")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("POSE6DAUG_MESH_CACHE", str(path))
        yield path


@pytest.fixture(scope="module")
def envs(cache):
    """Full and low-poly scenes stepped through the same random actions."""
    out = {}
    actions = np.random.default_rng(0).uniform(-1, 1, (15, 7))
    for name, scene in (("full", SceneParams()), ("lowpoly", SceneParams(robot_visual="lowpoly"))):
        env = make_env(None, seed=0, scene=scene)
        env.reset()
        for a in actions:
            env.step(a)
        out[name] = env
    return out


def test_lowpoly_physics_is_bit_identical(envs):
    full, low = envs["full"], envs["lowpoly"]
    np.testing.assert_array_equal(full.sim.data.qpos, low.sim.data.qpos)
    np.testing.assert_array_equal(full.sim.data.qvel, low.sim.data.qvel)
    mf, ml = full.sim.model._model, low.sim.model._model
    for field in ("body_mass", "body_inertia", "body_ipos", "geom_matid", "geom_rgba", "geom_group"):
        np.testing.assert_array_equal(getattr(mf, field), getattr(ml, field), err_msg=field)
    collides = (mf.geom_contype != 0) | (mf.geom_conaffinity != 0)
    for field in ("geom_pos", "geom_quat", "geom_size", "geom_dataid"):
        np.testing.assert_array_equal(getattr(mf, field)[collides], getattr(ml, field)[collides], err_msg=field)


def test_lowpoly_robot_has_fewer_faces_than_the_target(envs):
    assert _robot_visual_mesh_faces(envs["full"]) > 150_000
    assert FACES / 2 < _robot_visual_mesh_faces(envs["lowpoly"]) <= FACES


def test_lowpoly_robot_mask_overlaps_the_full_one(envs):
    from pose6daug.sim.render import MultiCameraRenderer

    masks = {}
    for name, env in envs.items():
        with MultiCameraRenderer(env.sim.model._model, CAMERAS, 128, 128) as r:
            masks[name] = {c: seg == LABEL_ROBOT for c, (_, _, seg) in r.render(env.sim.data._data).items()}
    for c in CAMERAS:
        a, b = masks["full"][c], masks["lowpoly"][c]
        assert a.sum() > 20, f"{c}: the robot is not in view"
        iou = (a & b).sum() / (a | b).sum()
        assert iou > 0.9, f"{c}: robot mask IoU {iou:.3f}"


def test_decimated_meshes_are_cached_and_reused(envs, cache, monkeypatch):
    files = {p.name: p.stat().st_mtime_ns for p in cache.glob("*.obj")}
    assert len(files) > 20 and not list(cache.glob("*.tmp"))

    def no_decimation(*args):
        raise AssertionError("decimated again")

    monkeypatch.setattr(robot_mesh, "_decimate", no_decimation)
    env = make_env(None, seed=0, scene=SceneParams(robot_visual="lowpoly"))
    assert _robot_visual_mesh_faces(env) == _robot_visual_mesh_faces(envs["lowpoly"])
    assert {p.name: p.stat().st_mtime_ns for p in cache.glob("*.obj")} == files


def test_decimation_is_deterministic(tmp_path):
    meshes = robot_mesh.visual_meshes(make_env(None).robots[0].robot_model)
    src = meshes["gripper0_right_finger_vis"].get("file")
    a = robot_mesh.decimated_mesh(src, 300, tmp_path / "a")
    b = robot_mesh.decimated_mesh(src, 300, tmp_path / "b")
    assert a.read_bytes() == b.read_bytes() and 0 < a.read_text().count("\nf ") <= 300


def test_face_budget_keeps_to_the_total():
    counts = {"a": 16, "b": 600, "c": 7000, "d": 33000, "e": 12000}
    for total in (1000, 5000, 20000, 60000):
        b = robot_mesh.face_budget(counts, total)
        assert sum(b.values()) <= total and all(robot_mesh.MIN_FACES <= b[k] <= n for k, n in counts.items())
    assert robot_mesh.face_budget(counts, 60000) == counts


@pytest.mark.parametrize(
    "values, key",
    [({"robot_visual": "medium"}, "robot_visual"), ({"robot_visual_faces": 10}, "robot_visual_faces")],
)
def test_bad_robot_visual_names_the_key(values, key):
    with pytest.raises(ConfigError, match=rf"scene\.geometry\.{key}:"):
        SceneParams.from_dict(values)


def test_an_imported_models_robot_visuals_are_decimated_and_nothing_else(tmp_path):
    """A whole model's XML (as an import reads it): only meshes the robot's bodies use as visual geoms are
    pointed at decimations; the others (here PickPlace's objects) keep their files."""
    import xml.etree.ElementTree as ET

    from pose6daug.core import runtime

    runtime.configure_gl()
    import robosuite as suite

    from pose6daug.sim.render import ROBOT_PREFIXES
    from pose6daug.sim.robot_mesh import use_lowpoly_visuals_xml

    env = suite.make("PickPlaceCan", robots="Panda", has_renderer=False, has_offscreen_renderer=False,
                     use_camera_obs=False)  # fmt: skip
    root = ET.fromstring(env.sim.model.get_xml())
    env.close()
    before = {m.get("name"): m.get("file") for m in root.iter("mesh")}
    budget = use_lowpoly_visuals_xml(root, 5000, ROBOT_PREFIXES, cache=tmp_path)
    after = {m.get("name"): m.get("file") for m in root.iter("mesh")}
    changed = {n for n in after if after[n] != before[n]}
    assert changed and changed <= set(budget) and sum(budget.values()) <= 5000
    assert all(n.startswith(ROBOT_PREFIXES) for n in changed)
    assert all(after[n].startswith(str(tmp_path)) for n in changed)
    assert not any(n.startswith(("Can", "Milk", "Bread", "Cereal")) for n in changed)
