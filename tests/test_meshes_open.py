"""A user's target mesh that is open (a cup without a lid, 7 cm wide), given through ``objects.meshes``: it becomes a
library entry, and the penetration check measures the fingers against its convex hull, which is what MuJoCo
collides with, so the cup's open top does not make points outside it count as inside."""

from __future__ import annotations

import numpy as np
import pytest

from pose6daug.swap.grasp import penetration_depths
from tests.conftest import TEST_CONFIG

RADIUS, HEIGHT = 0.035, 0.09


def _cylinder(open_top: bool):
    import trimesh

    cyl = trimesh.creation.cylinder(radius=RADIUS, height=HEIGHT, sections=48)
    cyl.apply_translation([0, 0, HEIGHT / 2])
    if open_top:
        cyl = trimesh.Trimesh(cyl.vertices, cyl.faces[cyl.triangles_center[:, 2] < HEIGHT - 1e-9])
    return cyl


@pytest.fixture(scope="module")
def open_cup(tmp_path_factory):
    """The cup built as a user's mesh file goes through the library: (library entry, its loaded mesh)."""
    from pose6daug.objects.library import build_object, library_specs, load_object
    from pose6daug.plan.config import validate_config

    tmp = tmp_path_factory.mktemp("open_cup")
    _cylinder(open_top=True).export(tmp / "cup.stl")
    objects = dict(TEST_CONFIG["objects"], meshes={"cup": {"file": str(tmp / "cup.stl"), "category": "cup"}})
    spec = library_specs(validate_config({"objects": objects})["objects"])["cup"]
    info = build_object(spec, tmp / "cup")
    mesh = load_object(tmp / "cup").load_mesh()
    assert info["drop_test"]["settled"]
    return info, mesh


def _depth_per_point(points, vertices, faces):
    """Penetration of each point on its own (one point per frame, object at the origin)."""
    T = np.repeat(np.eye(4)[None], len(points), 0)
    return penetration_depths(points[:, None], T, vertices, faces, np.arange(len(points)))


def _ring(radius, z):
    a = np.linspace(0, 2 * np.pi, 72, endpoint=False)
    aa, zz = np.meshgrid(a, z)
    return np.stack([radius * np.cos(aa), radius * np.sin(aa), zz], -1).reshape(-1, 3)


def test_open_cup_is_measured_as_the_simulator_collides_with_it(open_cup):
    info, mesh = open_cup
    v, f = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    merged = mesh.copy()
    merged.merge_vertices()
    assert not merged.is_watertight  # the library kept the cup open, as the user gave it
    np.testing.assert_allclose(info["dims_m"], [2 * RADIUS, 2 * RADIUS, HEIGHT], atol=1e-3)
    z = np.linspace(0.005, HEIGHT - 0.005, 12)
    outside = _depth_per_point(_ring(RADIUS + 0.003, z), v, f)
    assert outside.max() == 0.0  # 3 mm outside the wall is outside, at every height and side
    inside = _depth_per_point(_ring(RADIUS - 0.005, z[2:-2]), v, f)
    assert np.all((inside > 0.0045) & (inside <= 0.0051))  # 5 mm into the wall, up to the 48-gon's flats
    closed = _cylinder(open_top=False)
    points = np.concatenate([_ring(RADIUS + 0.003, z), _ring(RADIUS - 0.005, z), [[0, 0, HEIGHT / 2]]])
    np.testing.assert_allclose(
        _depth_per_point(points, v, f),
        _depth_per_point(points, np.asarray(closed.vertices), np.asarray(closed.faces)),
        atol=1e-9,
    )  # the open cup is what its closed hull is (the opening included: MuJoCo collides with the hull)


@pytest.mark.slow
def test_swap_keeps_an_open_cup_that_the_grasp_fits(open_cup, expert_rollout, object_dir):
    """The source grasp (the scripted expert on a box) applied to the cup after the fit-to-grasp rescale (its width
    brought to the gap the fingers closed to): the fingers rest on its wall, so the swap's penetration rule
    (augment.py) passes it."""
    from pose6daug.core.settings import SwapParams
    from pose6daug.objects import load_object
    from pose6daug.sim.gripper import closing_axis_eef, grasp_interval, pad_points
    from pose6daug.swap.grasp import grasp_geometry, plan_swap
    from pose6daug.swap.perturb import perturbation_rng

    _, cup = open_cup
    env, traj = expert_rollout
    onset, _ = grasp_interval(traj["gripper_closed"].to_numpy(), traj["gripper_opening_m"].to_numpy())
    states = np.stack(traj["sim_state"].to_numpy())
    T_obj = np.stack(traj["T_world_obj"].to_numpy())
    pads = pad_points(env, states)
    env.sim.set_state_from_flattened(states[onset])
    env.sim.forward()
    src = load_object(object_dir).load_mesh()
    src_v, src_f = np.asarray(src.vertices), np.asarray(src.faces)
    grasp = grasp_geometry(
        T_obj[onset],
        np.stack(traj["T_world_eef"].to_numpy())[onset],
        closing_axis_eef(env),
        src_v,
        src_f,
        traj["gripper_opening_m"].iloc[onset],
    )
    params = SwapParams(rescale_mode="fit")
    v, record = plan_swap(
        np.asarray(cup.vertices), np.asarray(cup.faces), grasp, params, perturbation_rng(0, "e", "cup")
    )
    assert not record["reasons"]
    frames = np.arange(len(states))
    pen = penetration_depths(pads, T_obj, v, np.asarray(cup.faces), frames)
    pen_src = penetration_depths(pads, T_obj, src_v, src_f, frames)
    assert pen.max() <= params.max_penetration_m + pen_src.max(), (pen.max(), pen_src.max())
    assert pen.max() < 0.002  # contact only: the pads touch the wall
