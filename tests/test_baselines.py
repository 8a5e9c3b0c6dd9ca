"""Baselines: MimicGen-style generation (object-centric transform, executed in physics) and per-view 2D editing."""

import json

import numpy as np
import pytest

from pose6daug.baselines.mimicgen import execute, generate_plan, subtask_bounds, transform_poses
from pose6daug.core.contract import LABEL_OBJECT, LABEL_ROBOT, load_episode
from pose6daug.core.geometry import inv_T, rot_z
from pose6daug.core.settings import MimicGenParams
from pose6daug.swap.pose_files import load_poses


def _shifted(T, d):
    out = T.copy()
    out[:3, 3] += d
    return out


def test_transform_keeps_each_pose_fixed_relative_to_its_object():
    rng = np.random.default_rng(0)
    T_src = np.eye(4)
    T_src[:3, 3] = [0.1, -0.2, 0.8]
    T_eef = np.repeat(np.eye(4)[None], 5, 0)
    T_eef[:, :3, 3] = rng.normal(size=(5, 3))
    np.testing.assert_allclose(transform_poses(T_eef, T_src, T_src), T_eef, atol=1e-12)
    d = np.array([0.03, -0.02, 0.0])
    moved = transform_poses(T_eef, T_src, _shifted(T_src, d))
    np.testing.assert_allclose(moved[:, :3, 3], T_eef[:, :3, 3] + d, atol=1e-12)
    np.testing.assert_allclose(moved[:, :3, :3], T_eef[:, :3, :3], atol=1e-12)
    T_new = T_src.copy()
    T_new[:3, :3] = rot_z(0.7)
    rotated = transform_poses(T_eef, T_src, T_new)
    np.testing.assert_allclose(inv_T(T_new) @ rotated, inv_T(T_src) @ T_eef, atol=1e-12)


@pytest.fixture(scope="module")
def source(workflow_run):
    wd = workflow_run["dir"] / "results"
    ep = load_episode(wd / "episodes" / "t000", frames=False)
    T_obj, (onset, release) = load_poses(wd / "poses" / "t000", "sim")
    return wd, ep, T_obj, onset


def test_plan_shifts_the_grasp_segment_with_the_object_and_keeps_the_place_segment(source):
    wd, ep, T_obj, onset = source
    d = np.array([0.02, 0.015, 0.0])
    same = generate_plan(ep.trajectory, T_obj, onset, T_obj[0])
    moved = generate_plan(ep.trajectory, T_obj, onset, _shifted(T_obj[0], d))
    (g0, _, ref0), (p0, _, ref1) = same
    (g1, _, _), (p1, _, _) = moved
    assert (ref0, ref1) == ("object", "cabinet")
    assert len(g0) == onset + 1 and len(g0) + len(p0) == ep.n_frames
    np.testing.assert_allclose(g1[:, :3, 3] - g0[:, :3, 3], np.broadcast_to(d, g0[:, :3, 3].shape), atol=1e-12)
    np.testing.assert_allclose(p1, p0)  # relative to the (fixed) cabinet
    # The grasp segment ends where the fingers hold the object: the recorded eef pose at onset, give or take the
    # last commanded step.
    assert np.linalg.norm(g0[-1, :3, 3] - ep.matrices("T_world_eef")[onset][:3, 3]) < 0.01
    assert subtask_bounds(onset, ep.n_frames)[0] == (0, onset + 1, "object")


def _run(wd, ep, T_obj, onset, T_new, params):
    from pose6daug.core.settings import SceneParams
    from pose6daug.sim.scene import make_env

    scene = SceneParams.from_dict(ep.meta["scene"])
    env = make_env(wd / "objects" / ep.meta["object_id"], seed=0, horizon=10**6, scene=scene)
    env.reset()
    env.sim.set_state_from_flattened(ep.vectors("sim_state")[0])
    env.set_object_pose(T_new)
    segments = generate_plan(ep.trajectory, T_obj, onset, T_new)
    traj, success = execute(env, segments, params, np.random.default_rng(0), horizon=2 * ep.n_frames)
    env.close()
    return traj, success


@pytest.mark.slow
def test_identity_mimicgen_reproduces_the_successful_source_episode(source, tmp_path):
    """Target = source object, no perturbation, no noise: the transform is the identity; the attempt succeeds along
    the source's path and is written as a full simulator-rendered episode."""
    from pose6daug.baselines.mimicgen import run_attempt

    wd, ep, T_obj, onset = source
    params = MimicGenParams(action_noise=0.0, rotation_deg=0.0, shift_m=0.0, flip_prob=0.0)
    out = tmp_path / "attempt"
    rec = run_attempt(wd / "episodes" / "t000", wd / "poses" / "t000", wd / "objects" / "box_0", 0, params, out)
    assert rec["valid"] and rec["perturbation"]["yaw_rad"] == 0.0
    got = load_episode(out)
    assert got.meta["method"] == "mimicgen" and got.meta["object_id"] == "box_0"
    np.testing.assert_allclose(got.matrices("T_world_obj")[0], T_obj[0], atol=1e-6)
    assert np.linalg.norm(got.matrices("T_world_obj")[-1][:3, 3] - T_obj[-1][:3, 3]) < 0.01
    src = ep.matrices("T_world_eef")[:, :3, 3]
    path = got.matrices("T_world_eef")[:, :3, 3]
    dist = np.linalg.norm(src[:, None] - path[None], axis=2).min(1)  # each source point to the replayed path
    assert np.median(dist) < 0.002 and dist.max() < 0.02, (np.median(dist), dist.max())
    # Rendered by the simulator with the object where the trajectory says.
    for c in got.cameras:
        assert (got.frames[c].seg[0] == LABEL_OBJECT).any() or c == "wrist"


@pytest.mark.slow
def test_shifted_object_is_grasped_where_it_was_moved(source):
    wd, ep, T_obj, onset = source
    d = np.array([0.03, -0.02, 0.0])
    traj, success = _run(wd, ep, T_obj, onset, _shifted(T_obj[0], d), MimicGenParams(action_noise=0.0))
    assert success
    T_eef = np.stack(traj["T_world_eef"].to_numpy())
    closed = np.flatnonzero(traj["gripper_closed"].to_numpy())[0]
    src_close = ep.matrices("T_world_eef")[np.flatnonzero(ep.trajectory["gripper_closed"].to_numpy())[0]]
    np.testing.assert_allclose(T_eef[closed][:2, 3] - src_close[:2, 3], d[:2], atol=0.005)


@pytest.mark.slow
def test_workflow_attempts_record_yield_and_valid_ones_are_full_episodes(workflow_run):
    wd = workflow_run["dir"] / "results"
    attempts = [json.loads((wd / f"baselines/mimicgen/t000/rs_can/{a}/attempt.json").read_text()) for a in (0, 1)]
    assert [a["attempt"] for a in attempts] == [0, 1]
    assert attempts[0]["perturbation"] != attempts[1]["perturbation"]  # a fresh seed per attempt
    for a in attempts:
        assert a["cpu_seconds"]["total"] > 0
        folder = wd / f"baselines/mimicgen/t000/rs_can/{a['attempt']}"
        if a["valid"]:
            ep = load_episode(folder)
            assert ep.meta["object_id"] == "rs_can" and ep.meta["method"] == "mimicgen"
            # Simulated: the trajectory's object pose is the simulator's, and the task succeeded.
            assert (ep.frames["left"].seg == LABEL_OBJECT).any()
        else:
            assert not (folder / "frames").exists()


@pytest.mark.slow
def test_edit2d_edits_each_view_inside_the_source_box_and_keeps_the_robot(workflow_run):
    wd = workflow_run["dir"] / "results"
    src = load_episode(wd / "episodes" / "t000")
    out = load_episode(wd / "baselines" / "edit2d" / "t000" / "rs_can" / "0")
    assert out.meta["method"] == "edit2d"
    for c in src.cameras:
        s_obj = src.frames[c].seg == LABEL_OBJECT
        o_obj = out.frames[c].seg == LABEL_OBJECT
        robot = src.frames[c].seg == LABEL_ROBOT
        assert o_obj.any(), c
        for t in np.flatnonzero(o_obj.any((1, 2))):
            rows, cols = np.nonzero(s_obj[t])
            r, q = np.nonzero(o_obj[t])
            assert (
                rows.min() <= r.min() and r.max() <= rows.max() and cols.min() <= q.min() and q.max() <= cols.max()
            )
        np.testing.assert_array_equal(out.frames[c].rgb[robot & ~s_obj], src.frames[c].rgb[robot & ~s_obj])
        assert not (o_obj & robot).any()
