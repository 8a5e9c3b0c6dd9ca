"""Object pose trajectories: grasp interval from the gripper state, rigid coupling, resting after release."""

import numpy as np
import pytest
import trimesh

from pose6daug.core.contract import load_episode
from pose6daug.core.geometry import inv_T, make_T, rot_z
from pose6daug.swap.pose_files import load_poses
from pose6daug.swap.poses import grasp_interval, kinematic_trajectory, seat_on_support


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
