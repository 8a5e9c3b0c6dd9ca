"""Object pose trajectories: grasp interval from the gripper state, rigid coupling, resting after release."""

import numpy as np
import pytest
import trimesh

from pose6daug.core.contract import load_episode
from pose6daug.core.geometry import T_obj_canon_at_rest, inv_T, make_T, rot_z, transform_points
from pose6daug.sim.gripper import grasp_interval
from pose6daug.swap.pose_files import load_poses
from pose6daug.swap.poses import kinematic_trajectory, seat_on_support


def test_grasp_interval_waits_for_the_fingers_to_stop():
    closed = np.array([0, 0, 1, 1, 1, 1, 1, 1, 0, 0], bool)
    opening = np.array([0.08, 0.08, 0.08, 0.07, 0.06, 0.0601, 0.0601, 0.06, 0.06, 0.07])
    assert grasp_interval(closed, opening) == (5, 8)
    with pytest.raises(ValueError, match="never closes"):
        grasp_interval(np.zeros(5, bool), np.full(5, 0.08))


def test_kinematic_trajectory_is_rigid_while_grasped_and_static_outside():
    T = 30
    T_eef = np.stack([make_T(rot_z(0.05 * t), [0.01 * t, 0.0, 1.0 + 0.002 * t]) for t in range(T)])
    T_obj0 = make_T(rot_z(0.3), [0.0, 0.05, 0.8])
    T_kin, T_eef_obj = kinematic_trajectory(T_eef, T_obj0, onset=10, release=20)
    np.testing.assert_allclose(T_kin[:10], np.broadcast_to(T_obj0, (10, 4, 4)))
    rel = inv_T(T_eef[10:20]) @ T_kin[10:20]
    np.testing.assert_allclose(rel, np.broadcast_to(T_eef_obj, rel.shape), atol=1e-12)
    np.testing.assert_allclose(T_kin[20:], np.broadcast_to(T_eef[20] @ T_eef_obj, (10, 4, 4)), atol=1e-12)


def test_released_object_is_levelled_and_seated_on_the_support_below():
    box = trimesh.creation.box([0.05, 0.05, 0.1])
    v = np.asarray(box.vertices) + [0, 0, 0.05]  # canonical: resting on z = 0
    tilted = make_T(rot_z(0.4), [0.1, 0.2, 0.95])
    tilted[:3, :3] = tilted[:3, :3] @ trimesh.transformations.rotation_matrix(0.1, [1, 0, 0])[:3, :3]
    supports = [{"x": [-1, 1], "y": [-1, 1], "z": 0.8}, {"x": [0, 0.3], "y": [0, 0.3], "z": 0.815}]
    T = seat_on_support(tilted, v, supports)
    p = v @ T[:3, :3].T + T[:3, 3]
    assert p[:, 2].min() == pytest.approx(0.815, abs=1e-9) and T[2, 2] == pytest.approx(1.0)
    assert np.arctan2(T[1, 0], T[0, 0]) == pytest.approx(0.4, abs=1e-6)  # heading kept


@pytest.mark.slow
def test_poses_of_a_recorded_episode(workflow_run):
    wd = workflow_run["dir"] / "results"
    ep = load_episode(wd / "episodes" / "t000", frames=False)
    T_kin, (onset, release) = load_poses(wd / "poses" / "t000", "kinematic")
    T_sim, _ = load_poses(wd / "poses" / "t000", "sim")
    phases = ep.trajectory["phase"].to_numpy()
    assert phases[onset] == "grasp" and phases[release] == "release"
    with np.load(wd / "poses" / "t000" / "poses.npz") as z:
        err_mm, err_deg = z["error_mm"], z["error_deg"]
    assert err_mm[:onset].max() < 1.0  # static before the grasp (the fingers may nudge it)
    assert err_mm[onset:release].max() < 15.0 and err_deg[onset:release].max() < 5.0
    assert np.median(err_mm[release:]) < 10.0
    # After release the kinematic estimate rests on the cabinet floor.
    mesh = trimesh.load(wd / "episodes" / "t000" / "object_mesh.glb", force="mesh")
    floor = next(s["z"] for s in ep.meta["supports"] if s["name"] == "cabinet_floor")
    p = np.asarray(mesh.vertices) @ T_kin[-1][:3, :3].T + T_kin[-1][:3, 3]
    assert p[:, 2].min() == pytest.approx(floor, abs=1e-6)
    np.testing.assert_allclose(T_sim, ep.matrices("T_world_obj"))


def test_load_poses_rejects_an_unknown_source(tmp_path):
    with pytest.raises(ValueError, match="'kinematic' or 'sim'"):
        load_poses(tmp_path, "magic")


def test_the_canonical_frame_at_rest_needs_no_origin_convention():
    box = trimesh.creation.box([0.04, 0.06, 0.1])
    canon = np.asarray(box.vertices) + [0, 0, 0.05]  # base at the origin, z up
    # a canonical mesh resting upright, at any heading: the identity
    np.testing.assert_allclose(
        T_obj_canon_at_rest(canon, make_T(rot_z(0.7), [0.3, 0.1, 0.9])), np.eye(4), atol=1e-12
    )
    # the same box with its origin at its centre: the canonical origin is 5 cm below it
    centred = np.asarray(box.vertices)
    np.testing.assert_allclose(
        T_obj_canon_at_rest(centred, np.eye(4)), make_T(np.eye(3), [0, 0, -0.05]), atol=1e-12
    )
    # lying on its side (object z along world -y): canonical z is the world's up, the base the face it lies on
    R = trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0])[:3, :3]
    T_world_obj = make_T(R, [0.2, 0.0, 0.83])
    T = T_world_obj @ T_obj_canon_at_rest(centred, T_world_obj)
    np.testing.assert_allclose(T[:3, 2], [0, 0, 1], atol=1e-12)
    p = transform_points(inv_T(T_obj_canon_at_rest(centred, T_world_obj)), centred)
    assert p[:, 2].min() == pytest.approx(0.0, abs=1e-12) and p[:, 2].max() == pytest.approx(0.06)


def _reframed_copy(src, dst, M):
    """A copy of episode folder ``src`` whose object mesh has another origin and axes (``T_canon_obj = M``), with
    no listed supports and no recorded gripper: what someone else's episode may look like."""
    import json
    import shutil

    import pandas as pd

    shutil.copytree(src, dst)
    mesh = trimesh.load(dst / "object_mesh.glb", force="mesh", process=False)
    mesh.apply_transform(inv_T(M))
    mesh.export(dst / "object_mesh.glb")
    traj = pd.read_parquet(dst / "trajectory.parquet")
    traj["T_world_obj"] = [(np.asarray(m).reshape(4, 4) @ M).reshape(16).tolist() for m in traj["T_world_obj"]]
    traj.to_parquet(dst / "trajectory.parquet", index=False)
    meta = json.loads((dst / "meta.json").read_text())
    del meta["supports"]
    (dst / "meta.json").write_text(json.dumps(meta))
    (dst / "gripper.npz").unlink()


@pytest.mark.slow
def test_an_episode_with_another_mesh_origin_and_no_supports_swaps_alike(workflow_run, tmp_path):
    """The poses and the swap plan of an episode whose mesh origin is its centre (axes turned), without supports or
    gripper record, match those of the original: the base comes from the mesh and pose, the support from depth,
    the pads from the Panda default; only the canonical heading, which follows the mesh's x axis, turns with it."""
    from pose6daug.core.settings import SwapParams
    from pose6daug.swap.plan import plan_target
    from pose6daug.swap.pose_files import write_poses
    from pose6daug.swap.poses import compute_poses, gripper_geometry

    wd = workflow_run["dir"] / "results"
    orig = load_episode(wd / "episodes" / "t000")
    M = make_T(rot_z(0.9), [0.004, -0.003, 0.04])  # the new object frame in the canonical one
    _reframed_copy(wd / "episodes" / "t000", tmp_path / "ep", M)
    ep = load_episode(tmp_path / "ep")
    assert ep.gripper is None and "supports" not in ep.meta
    poses = compute_poses(ep)
    counter = next(s["z"] for s in orig.meta["supports"] if s["name"] == "counter")
    assert poses["supports"][0]["z"] == pytest.approx(counter, abs=0.003)  # estimated from depth
    floor = next(s["z"] for s in orig.meta["supports"] if s["name"] == "cabinet_floor")
    assert poses["supports"][-1]["z"] == pytest.approx(floor, abs=0.005)
    ref = compute_poses(orig)
    np.testing.assert_allclose(poses["T_world_obj_kinematic"] @ inv_T(M), ref["T_world_obj_kinematic"], atol=6e-3)
    g, g_ref = gripper_geometry(ep), gripper_geometry(orig)  # the Panda default against the recorded pads
    closed = ep.trajectory["gripper_closed"].to_numpy().astype(bool)
    # free: open, and not in the 10 frames the fingers take to open after the release
    half, free = (
        g["pads_world"].shape[1] // 2,
        ~np.convolve(closed, np.ones(11), "full")[: len(closed)].astype(bool),
    )
    for side in (slice(0, half), slice(half, None)):  # pad centres: 2 mm while free, 6 mm squeezed (off-centre)
        gap = np.linalg.norm(g["pads_world"][:, side].mean(1) - g_ref["pads_world"][:, side].mean(1), axis=-1)
        assert gap[free].max() < 2e-3 and gap.max() < 6e-3
    np.testing.assert_allclose(g["closing_axis_eef"], g_ref["closing_axis_eef"], atol=1e-3)
    write_poses(tmp_path / "poses", poses | g, "t000")
    params = SwapParams(pose_source="sim", rotation_deg=0.0, shift_m=0.0, flip_prob=0.0, rescale=False)
    a = plan_target(tmp_path / "ep", tmp_path / "poses", wd / "objects" / "box_0", 0, params)
    b = plan_target(wd / "episodes" / "t000", wd / "poses" / "t000", wd / "objects" / "box_0", 0, params)
    # the same base and support; the canonical heading follows the mesh's own x axis, turned here by M's 0.9 rad
    np.testing.assert_allclose(a.T_world_tgt[:, :3, 3], b.T_world_tgt[:, :3, 3], atol=1e-6)
    np.testing.assert_allclose(a.T_world_tgt[:, :3, :3], b.T_world_tgt[:, :3, :3] @ rot_z(0.9), atol=1e-6)
    np.testing.assert_allclose(a.vertices, b.vertices, atol=1e-9)
    assert a.grasp.fingertip_canon[2] == pytest.approx(b.grasp.fingertip_canon[2], abs=1e-6)
    assert a.grasp.source_width_m == pytest.approx(b.grasp.source_width_m, abs=1e-6)


def test_an_object_let_go_onto_another_object_rests_on_it(tmp_path):
    """Stacking: released onto a cube 6.3 cm above the table, the object is not seated through the cube onto the
    table (the recorded pose says where it came to rest), and the kinematic error stays small."""
    import pandas as pd

    from pose6daug.core.contract import Episode
    from pose6daug.swap.poses import compute_poses

    box = trimesh.creation.box([0.04, 0.04, 0.06])
    box.apply_translation([0, 0, 0.03])  # canonical: base at the origin
    box.export(tmp_path / "object_mesh.glb")
    T, onset, release = 40, 10, 30
    # the hand grasps the object on the table (0.8), lifts it 6.3 cm, carries it and lets go onto a cube (0.863)
    lift = np.clip(np.arange(T) - onset - 2, 0, 6) / 6 * 0.063  # after the fingers have closed
    y = 0.002 * np.clip(np.arange(T) - onset, 0, release - onset)
    T_eef = np.stack([make_T(np.eye(3), [0.0, y[t], 0.9 + lift[t]]) for t in range(T)])
    T_obj = np.stack([make_T(np.eye(3), [0.0, y[t], 0.8 + lift[t]]) for t in range(T)])
    rows = {
        "gripper_closed": [onset <= t < release for t in range(T)],
        "gripper_opening_m": [0.08 if t < onset else 0.04 for t in range(T)],
        "T_world_eef": [m.ravel() for m in T_eef],
        "T_world_obj": [m.ravel() for m in T_obj],
    }
    meta = {"cameras": [], "supports": [{"name": "table", "x": [-1, 1], "y": [-1, 1], "z": 0.8}]}
    poses = compute_poses(Episode(tmp_path, meta, {}, {}, {}, pd.DataFrame(rows)))
    end = transform_points(poses["T_world_obj_kinematic"][-1], np.asarray(box.vertices))
    assert end[:, 2].min() == pytest.approx(0.863, abs=1e-6)  # on the cube, not the table
    assert poses["error_mm"].max() < 3.0  # seated on the table: 63 mm
