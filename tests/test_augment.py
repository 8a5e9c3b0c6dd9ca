"""The swap: identity swap reproduces the recording, rigid coupling, support, grasp compatibility, physics,
determinism."""

import dataclasses
import json
import shutil

import cv2
import numpy as np
import pytest
import trimesh

from pose6daug.core.contract import LABEL_OBJECT, load_episode
from pose6daug.core.geometry import inv_T
from pose6daug.core.settings import SwapParams
from pose6daug.swap.augment import augment_episode
from pose6daug.swap.grasp import GraspGeometry, plan_swap
from pose6daug.swap.perturb import perturbation_rng
from pose6daug.swap.pose_files import load_poses


def _grasp(width=0.05, tip_z=0.08):
    return GraspGeometry(np.array([0.0, 0.0, tip_z]), np.array([1.0, 0.0, 0.0]), np.zeros(2), width, width)


def _box(x, y, z):
    m = trimesh.creation.box([x, y, z])
    return np.asarray(m.vertices) + [0, 0, z / 2], np.asarray(m.faces)


def test_every_perturbation_is_reseated_on_its_support():
    v, f = _box(0.05, 0.07, 0.11)
    for seed in range(20):
        params = SwapParams(flip_prob=0.5, shift_m=0.03)
        out, rec = plan_swap(v, f, _grasp(), params, perturbation_rng(seed, "ep", "box"))
        assert out[:, 2].min() == pytest.approx(0.0, abs=1e-12)


def test_seeds_are_deterministic_and_distinct():
    v, f = _box(0.05, 0.07, 0.11)
    a = plan_swap(v, f, _grasp(), SwapParams(), perturbation_rng(3, "ep", "box"))
    b = plan_swap(v, f, _grasp(), SwapParams(), perturbation_rng(3, "ep", "box"))
    c = plan_swap(v, f, _grasp(), SwapParams(), perturbation_rng(4, "ep", "box"))
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1] and a[1]["yaw_rad"] != c[1]["yaw_rad"]


FIT = SwapParams(rotation_deg=0, rescale_mode="fit")


def test_height_is_brought_into_the_grasp_band():
    v, f = _box(0.05, 0.05, 0.05)  # too short for fingertips 8 cm up
    out, rec = plan_swap(v, f, _grasp(tip_z=0.08), FIT, perturbation_rng(0, "e", "t"))
    assert (
        0.08 + 0.015 - 1e-9 <= out[:, 2].max() <= 0.08 + 0.04 + 1e-9 and rec["scale_z"] > 1 and not rec["reasons"]
    )
    out, rec = plan_swap(v, f, _grasp(tip_z=0.3), FIT, perturbation_rng(0, "e", "t"))
    assert any(r.startswith("height") for r in rec["reasons"])  # would need a 6.3x stretch


def test_a_target_wider_than_the_grasp_is_rescaled_or_rejected():
    wide_v, f = _box(0.075, 0.075, 0.1)
    out, rec = plan_swap(wide_v, f, _grasp(width=0.06), FIT, perturbation_rng(0, "e", "t"))
    assert rec["scale_xy"] == pytest.approx(0.06 / 0.075) and rec["target_width_m"] == pytest.approx(0.06)
    assert np.ptp(out[:, 0]) == pytest.approx(0.06)
    huge_v, f = _box(0.2, 0.2, 0.1)
    out, rec = plan_swap(huge_v, f, _grasp(width=0.06), FIT, perturbation_rng(0, "e", "t"))
    assert any(r.startswith("width") for r in rec["reasons"])


@pytest.mark.slow
def test_identity_swap_reproduces_the_recorded_frames(identity_swap):
    res, aug, src, wd = identity_swap
    assert res["qc"]["pass"], res["qc"]
    # the recorded actions carry the object itself into the cabinet again, where the swap puts it at the end
    physics = res["qc"]["physics"]
    assert physics["run"] and physics["success"] and physics["final_position_error_m"] < 0.02, physics
    for c in src.cameras:
        a, s = aug.frames[c].seg == LABEL_OBJECT, src.frames[c].seg == LABEL_OBJECT
        inter, union = (a & s).sum((1, 2)), (a | s).sum((1, 2))
        big = s.sum((1, 2)) >= 50
        iou = inter[union > 0] / union[union > 0]
        assert np.median(iou) >= 0.95, (c, np.median(iou))
        assert (inter[big] / union[big]).min() >= 0.85, (c, (inter[big] / union[big]).min())
        # Outside the dilated source mask (robot pixels included) every pixel is the original's.
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7))
        dilated = np.stack([cv2.dilate(m.astype(np.uint8), kernel) for m in s]).astype(bool)
        np.testing.assert_array_equal(aug.frames[c].rgb[~dilated], src.frames[c].rgb[~dilated])


@pytest.mark.slow
def test_a_target_the_recorded_motion_cannot_carry_is_rejected_by_physics(workflow_run, tmp_path):
    """The source object itself, 40 kg and slippery: every geometric check passes (same shape, same pose), and only
    the physics replay can tell that the recorded grasp would not lift it."""
    wd = workflow_run["dir"] / "results"
    heavy = tmp_path / "objects" / "box_0"
    shutil.copytree(wd / "objects" / "box_0", heavy)
    info = json.loads((heavy / "info.json").read_text())
    info["physics"]["mass_kg"], info["physics"]["friction"] = 40.0, [0.05, 0.005, 0.0001]
    (heavy / "info.json").write_text(json.dumps(info))
    params = SwapParams(pose_source="sim", rotation_deg=0.0, shift_m=0.0, flip_prob=0.0, rescale=False)
    args = (wd / "episodes" / "t000", wd / "poses" / "t000", wd / "plates" / "t000", heavy, 0)
    qc = augment_episode(*args, params, tmp_path / "aug")["qc"]
    assert not qc["pass"] and qc["rejected_by"] == ["physics"], qc["reasons"]
    assert qc["reasons"][0].startswith("physics: ") and "outside the cabinet" in qc["reasons"][0]
    assert qc["physics"]["run"] and not qc["physics"]["object_in_cabinet"]
    assert json.loads((tmp_path / "aug" / "qc.json").read_text())["rejected_by"] == ["physics"]
    # with the check off, nothing else notices
    off = augment_episode(*args, dataclasses.replace(params, physics_check=False), tmp_path / "off")["qc"]
    assert off["pass"] and off["physics"] == {"run": False, "why": "swap.physics_check is off"}


@pytest.mark.slow
def test_swap_follows_the_gripper_rigidly_and_is_deterministic(workflow_run, tmp_path):
    wd = workflow_run["dir"] / "results"
    made = wd / "augmented" / "t000" / "rs_can" / "0"
    aug = load_episode(made)
    _, (onset, release) = load_poses(wd / "poses" / "t000")
    rel = inv_T(aug.matrices("T_world_eef")[onset:release]) @ aug.matrices("T_world_obj")[onset:release]
    np.testing.assert_allclose(rel, np.broadcast_to(rel[0], rel.shape), atol=1e-9)
    assert aug.meta["object_id"] == "rs_can" and aug.meta["augmented"]
    src = load_episode(wd / "episodes" / "t000", frames=False)
    np.testing.assert_array_equal(np.stack(aug.trajectory["action"]), np.stack(src.trajectory["action"]))
    # Support at t = 0: the target's lowest point is on the counter.
    mesh = trimesh.load(made / "object_mesh.glb", force="mesh")
    T0 = aug.matrices("T_world_obj")[0]
    assert abs((np.asarray(mesh.vertices) @ T0[:3, :3].T + T0[:3, 3])[:, 2].min() - 0.8) < 0.002
    # The same (episode, target, seed) again gives the same arrays.
    again = tmp_path / "again"
    augment_episode(
        wd / "episodes" / "t000",
        wd / "poses" / "t000",
        wd / "plates" / "t000",
        wd / "objects" / "rs_can",
        0,
        SwapParams(),
        again,
    )
    rerun = load_episode(again)
    for c in aug.cameras:
        np.testing.assert_array_equal(rerun.frames[c].rgb, aug.frames[c].rgb)
        np.testing.assert_array_equal(rerun.frames[c].seg, aug.frames[c].seg)
        assert rerun.frames[c].depth_m.tobytes() == aug.frames[c].depth_m.tobytes()


def test_schema_defaults_and_swap_params_agree():
    from dataclasses import asdict

    from pose6daug.plan.config import validate_config
    from pose6daug.plan.jobs import JOB_LIST_KEYS

    schema = {k: v for k, v in validate_config({})["swap"].items() if k not in JOB_LIST_KEYS}
    params = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(SwapParams()).items()}
    assert schema == params


@pytest.mark.slow
def test_augmented_target_matches_the_simulator_rendering_it_there(workflow_run, tmp_path):
    """Put the (scaled, perturbed) target into the MuJoCo scene at T_world_tgt(t), the robot at its recorded joints,
    render: the augmented episode's target mask must match MuJoCo's, occlusions by the robot included."""
    from scipy.spatial.transform import Rotation

    from pose6daug.sim.episode import render_states
    from pose6daug.sim.scene import CAMERAS, make_env

    wd = workflow_run["dir"] / "results"
    made = wd / "augmented" / "t000" / "rs_can" / "0"
    aug = load_episode(made)
    from pose6daug.objects import load_object
    from pose6daug.objects.library import entry_from_mesh, load_mesh_file

    entry = tmp_path / "target"
    entry_from_mesh(
        load_mesh_file(made / "object_mesh.glb"), load_object(wd / "objects" / "rs_can"), "target", entry
    )
    from pose6daug.core.settings import SceneParams

    env = make_env(entry, seed=0, scene=SceneParams.from_dict(aug.meta["scene"]))  # the episode's scene and robot
    env.reset()
    env.step(np.zeros(env.action_dim))
    adr = env.sim.model.get_joint_qpos_addr(env.obj.joints[0])[0]
    idx = np.linspace(0, aug.n_frames - 1, 8).round().astype(int)
    states = np.stack(aug.trajectory["sim_state"].to_numpy()[idx]).copy()
    T_tgt = aug.matrices("T_world_obj")[idx]
    for k in range(len(idx)):  # the object's free joint: position and quat_wxyz, after the robot's joints
        q_xyzw = Rotation.from_matrix(T_tgt[k][:3, :3]).as_quat()
        states[k, 1 + adr : 1 + adr + 7] = np.concatenate([T_tgt[k][:3, 3], np.roll(q_xyzw, 1)])
    H, W = aug.meta["image_size"]
    frames, _, _ = render_states(env, states, CAMERAS, W, H)
    for c in aug.cameras:
        sim = frames[c].seg == LABEL_OBJECT
        ours = aug.frames[c].seg[idx] == LABEL_OBJECT
        inter, union = (sim & ours).sum((1, 2)), (sim | ours).sum((1, 2))
        keep = union >= 20
        assert keep.any(), c
        assert np.median(inter[keep] / union[keep]) >= 0.9, (c, inter[keep] / union[keep])


@pytest.mark.slow
@pytest.mark.parametrize(
    "fault, message",
    [
        ("empty_mesh", "no triangles in the mesh"),
        ("corrupt_mesh", "cannot be read as a mesh"),
        ("point_cloud", "no triangles in the mesh"),
        ("nan_pose", "non-finite"),
        ("missing_camera", "no plate for camera 'wrist'"),
        ("frame_count", "the episode has 330 frames"),
        ("no_pads", "missing array 'pads_world'"),
    ],
)
def test_bad_input_fails_naming_the_file_and_writes_nothing(workflow_run, tmp_path, fault, message):
    import shutil

    wd = workflow_run["dir"] / "results"
    target, poses, plates = tmp_path / "target", tmp_path / "poses", tmp_path / "plates"
    shutil.copytree(wd / "objects" / "rs_can", target)
    shutil.copytree(wd / "poses" / "t000", poses)
    shutil.copytree(wd / "plates" / "t000", plates)
    if fault == "empty_mesh":
        trimesh.Trimesh().export(target / "mesh.glb")
    elif fault == "point_cloud":
        (target / "mesh.glb").unlink()
        trimesh.PointCloud(np.random.default_rng(0).random((50, 3))).export(target / "mesh.glb")
    elif fault == "corrupt_mesh":
        (target / "mesh.glb").write_bytes(b"glTF\x02\x00\x00\x00garbage")
    elif fault == "nan_pose":
        z = dict(np.load(poses / "poses.npz"))
        z["T_world_obj_kinematic"][5, 0, 3] = np.nan
        np.savez(poses / "poses.npz", **z)
    elif fault == "no_pads":
        z = dict(np.load(poses / "poses.npz"))
        del z["pads_world"]
        np.savez(poses / "poses.npz", **z)
    elif fault == "missing_camera":
        (plates / "wrist.npz").unlink()
    elif fault == "frame_count":
        z = dict(np.load(plates / "left.npz"))
        np.savez(plates / "left.npz", **{k: v[:-3] for k, v in z.items()})
    out = tmp_path / "out"
    with pytest.raises((ValueError, FileNotFoundError)) as e:
        augment_episode(wd / "episodes" / "t000", poses, plates, target, 0, SwapParams(), out)
    assert message in str(e.value) and str(tmp_path) in str(e.value), str(e.value)
    assert not out.exists()


@pytest.mark.slow
def test_keep_going_finishes_the_other_swaps(workflow_run, tmp_path):
    """One broken target: its job fails naming the file; with --keep-going the other swap finishes and is valid."""
    import shutil

    import yaml

    from tests.conftest import TEST_CONFIG, run_snakemake

    work = tmp_path / "work"
    shutil.copytree(workflow_run["dir"], work, symlinks=True)
    shutil.rmtree(work / "results" / "augmented")
    (work / "results" / "objects" / "rs_can" / "mesh.glb").write_bytes(b"not a mesh")
    cfg = yaml.safe_load(yaml.safe_dump(TEST_CONFIG))
    cfg["swap"]["targets"] = ["rs_can", "box_0"]
    cfg["swap"].update(rotation_deg=0.0, shift_m=0.0, flip_prob=0.0)  # box_0 into its own episode: it fits
    (work / "config.yaml").write_text(yaml.safe_dump(cfg))
    targets = [f"results/augmented/t000/{t}/0" for t in cfg["swap"]["targets"]]
    out = run_snakemake(work, "--keep-going", *targets, check=False)
    assert out.returncode != 0
    log = (work / "results" / "logs" / "augment" / "t000" / "rs_can" / "0.log").read_text()
    assert "rs_can/mesh.glb: cannot be read as a mesh" in log
    assert not (work / "results" / "augmented" / "t000" / "rs_can" / "0").exists()
    ok = load_episode(work / "results" / "augmented" / "t000" / "box_0" / "0")
    assert ok.meta["object_id"] == "box_0" and (ok.frames["left"].seg == LABEL_OBJECT).any()
    assert json.loads((work / "results" / "augmented" / "t000" / "box_0" / "0" / "qc.json").read_text())["pass"]


def test_penetration_measures_fingers_inside_a_too_wide_target(expert_rollout, object_dir):
    from pose6daug.objects import load_object
    from pose6daug.sim.gripper import grasp_interval, pad_points
    from pose6daug.swap.grasp import penetration_depths

    env, traj = expert_rollout
    onset, release = grasp_interval(traj["gripper_closed"].to_numpy(), traj["gripper_opening_m"].to_numpy())
    states = np.stack(traj["sim_state"].to_numpy())
    T_obj = np.stack(traj["T_world_obj"].to_numpy())
    frames = np.arange(onset + 5, release, 20)
    src = load_object(object_dir).load_mesh()
    pads = pad_points(env, states)
    own = penetration_depths(pads, T_obj, np.asarray(src.vertices), np.asarray(src.faces), frames)
    wide_v, wide_f = _box(0.12, 0.12, float(src.bounds[1][2]))
    wide = penetration_depths(pads, T_obj, wide_v, wide_f, frames)
    assert own.max() < 0.006  # soft contacts only
    assert wide.min() > 0.02  # the closed fingers would be centimetres inside a 12 cm box


def test_the_panda_default_pads_follow_the_simulated_fingers(expert_rollout):
    """The documented default for an episode without a gripper record (the Panda pads about ``T_world_eef`` at the
    recorded opening) lies within 2 mm of the pads MuJoCo poses while the fingers are free.  Closed on the
    object, the fingers' gap is still right, but the pair sits off-centre by up to 6 mm (each finger joint gives
    way on its own; the opening records only their difference): why the recorders write ``gripper.npz``."""
    from pose6daug.sim.gripper import closing_axis_eef, closing_axis_from_pads, default_pads, pad_points

    env, traj = expert_rollout
    states = np.stack(traj["sim_state"].to_numpy())[::10]
    T_eef = np.stack(traj["T_world_eef"].to_numpy())[::10]
    sim = pad_points(env, states)
    pads, axis = default_pads(T_eef, traj["gripper_opening_m"].to_numpy()[::10])
    half = sim.shape[1] // 2
    free = ~traj["gripper_closed"].to_numpy()[::10]
    for side in (slice(0, half), slice(half, None)):  # the same grid of each pad box, as point sets
        gap = np.linalg.norm(pads[:, side, None] - sim[:, None, side], axis=-1).min(-1).max(-1)
        assert gap[free].max() < 2e-3 and gap.max() < 6e-3
    width = np.linalg.norm(pads[:, :half].mean(1) - pads[:, half:].mean(1), axis=-1)
    np.testing.assert_allclose(
        width, np.linalg.norm(sim[:, :half].mean(1) - sim[:, half:].mean(1), axis=-1), atol=5e-4
    )
    env.sim.set_state_from_flattened(states[0])
    env.sim.forward()
    np.testing.assert_allclose(closing_axis_from_pads(sim[0], T_eef[0]), closing_axis_eef(env), atol=1e-4)
    np.testing.assert_allclose(axis, closing_axis_eef(env), atol=1e-4)


def test_the_hand_check_agrees_with_mujocos_collision_of_the_hand(expert_rollout, object_dir):
    """The hand's points (``gripper.npz: hand_eef``, and the Panda default that stands in without one) against
    MuJoCo's own collision of the hand geom with the object: at the grasp the source object is clear of the hand in
    both (MuJoCo: within 1 mm, the grasp is deep); moved toward the palm along the approach axis, what MuJoCo finds
    more than 5 mm inside the hand the check rejects (its depth past the source's by more than 5 mm), and what it passes MuJoCo finds
    at most touching (the check's box is the bounding box of the hand's mesh)."""
    import mujoco

    from pose6daug.objects import load_object
    from pose6daug.sim.gripper import PANDA_HAND_BOX, default_hand, eef_pose, grasp_interval, hand_points_eef
    from pose6daug.swap.grasp import penetration_depths

    env, traj = expert_rollout
    onset, _ = grasp_interval(traj["gripper_closed"].to_numpy(), traj["gripper_opening_m"].to_numpy())
    states = np.stack(traj["sim_state"].to_numpy())
    hand = hand_points_eef(env)
    assert hand is not None
    for points in (hand, default_hand()):  # the same box: the Panda default is the simulated hand
        np.testing.assert_allclose([points.min(0), points.max(0)], PANDA_HAND_BOX, atol=1e-3)
    model, data = env.sim.model._model, env.sim.data._data
    hand_geom = model.geom("gripper0_right_hand_collision").id
    obj_geoms = [
        g for g in range(model.ngeom) if model.geom_bodyid[g] == env.obj_body_id and model.geom_contype[g]
    ]
    src = load_object(object_dir).load_mesh()
    v, f = np.asarray(src.vertices), np.asarray(src.faces)
    env.sim.set_state_from_flattened(states[onset + 5])
    env.sim.forward()
    T_eef, T_obj0 = eef_pose(env), env.T_world_obj()
    toward_palm = -T_eef[:3, 2]  # the approach axis points from the hand to the object
    qadr = model.jnt_qposadr[model.body_jntadr[env.obj_body_id]]
    checked, sim = [], []
    for lift in (0.0, 0.003, 0.01, 0.02, 0.03):
        env.sim.set_state_from_flattened(states[onset + 5])
        data.qpos[qadr : qadr + 3] += lift * toward_palm
        mujoco.mj_forward(model, data)
        T_obj = T_obj0.copy()
        T_obj[:3, 3] += lift * toward_palm
        points = (T_eef[:3, :3] @ hand.T).T + T_eef[:3, 3]
        checked.append(float(penetration_depths(points[None], T_obj[None], v, f, [0])[0]))
        sim.append(min(mujoco.mj_geomDistance(model, data, hand_geom, g, 0.05, None) for g in obj_geoms))
    checked, sim = np.array(checked), np.array(sim)
    assert sim[0] > -1e-3 and checked[0] < 0.01  # the source's own grasp: clear of the hand
    inside = sim < -0.005  # deeper than the bound
    assert inside.any() and not inside.all()
    assert (checked[inside] > checked[0] + 0.005).all()  # what MuJoCo finds in the hand, the check rejects
    assert (sim[checked <= checked[0] + 0.005] > -0.006).all()  # and what it passes is at most touching it


def test_a_rejection_names_a_scale_that_differs_from_its_bound():
    """0.698 printed as 0.70 read "a scale of 0.70 is outside [0.7, 1.3]"."""
    v, f = _box(0.05, 0.05, 0.1)
    _, rec = plan_swap(v, f, _grasp(width=0.0349), FIT, perturbation_rng(0, "e", "t"))
    (reason,) = [r for r in rec["reasons"] if r.startswith("width")]
    assert "0.698" in reason and "below the lower bound 0.7" in reason


def test_pad_gaps_measure_each_pad_from_the_surface():
    from pose6daug.sim.gripper import pad_gaps

    v, f = _box(0.04, 0.04, 0.1)  # faces at x = +-0.02
    pad = np.array([[0.0, 0, 0.05], [0.0, 0.005, 0.06]])
    touching = np.concatenate([pad + [-0.021, 0, 0], pad + [0.0195, 0, 0]])  # 1 mm off, 0.5 mm pressed in
    assert pad_gaps(touching, np.eye(4), v, f) == pytest.approx((0.001, 0.0), abs=1e-6)
    apart = np.concatenate([pad + [-0.12, 0, 0], pad + [0.02, 0, 0]])  # the left pad 10 cm away
    assert pad_gaps(apart, np.eye(4), v, f)[0] == pytest.approx(0.1, abs=1e-6)


def test_a_kinematic_pose_far_from_the_recorded_one_switches_or_rejects(tmp_path):
    from pose6daug.swap.plan import pose_check

    err = np.zeros(50)
    err[40:] = 62.0  # released onto something the kinematic source knows nothing of
    np.savez(tmp_path / "poses.npz", error_mm=err)
    used = pose_check(tmp_path, SwapParams())
    assert used["used"] == "sim" and used["reason"] is None and used["frame_of_max"] == 40
    rejected = pose_check(tmp_path, SwapParams(on_pose_error="reject"))
    assert rejected["used"] == "kinematic" and rejected["reason"].startswith("pose: ")
    assert "62 mm" in rejected["reason"]
    err[:] = 5.0
    np.savez(tmp_path / "poses.npz", error_mm=err)
    assert pose_check(tmp_path, SwapParams())["used"] == "kinematic"


@pytest.mark.slow
def test_the_compatibility_report_predicts_the_swaps_grasp_checks(workflow_run):
    """results/compat says, before any rendering, what the swap's grasp checks then say of the same seed."""
    import json

    wd = workflow_run["dir"] / "results"
    compat = json.loads((wd / "compat" / "t000.json").read_text())
    assert set(compat["targets"]) == {p.name for p in (wd / "objects").iterdir() if p.is_dir()}
    assert compat["fitting"] == [t for t, r in compat["targets"].items() if any(s["fits"] for s in r["seeds"])]
    qc = json.loads((wd / "augmented" / "t000" / "rs_can" / "0" / "qc.json").read_text())
    (seed0,) = [s for s in compat["targets"]["rs_can"]["seeds"] if s["seed"] == 0]
    grasp_checks = {"height", "width", "penetration", "pads", "pose"}
    assert [r for r in qc["reasons"] if r.split(":")[0] in grasp_checks] == seed0["reasons"]
    table = (wd / "report" / "compatibility.md").read_text()
    assert "| t000 |" in table and f"{len(compat['fitting'])}: " in table


def test_the_papers_rescale_keeps_a_target_its_true_size_unless_too_short():
    """rescale_mode: paper scales up vertically only a target too short for the grasp; a tall one keeps its height
    (fit shrinks it into the band), and one wider than the finger gap is rejected (fit narrows it)."""
    paper, fit = SwapParams(rotation_deg=0), SwapParams(rotation_deg=0, rescale_mode="fit")
    tall_v, f = _box(0.05, 0.05, 0.2)
    out, rec = plan_swap(tall_v, f, _grasp(tip_z=0.08), paper, perturbation_rng(0, "e", "t"))
    assert rec["scale_z"] == 1.0 and out[:, 2].max() == pytest.approx(0.2) and not rec["reasons"]
    _, rec = plan_swap(tall_v, f, _grasp(tip_z=0.08), fit, perturbation_rng(0, "e", "t"))
    assert rec["scale_z"] == pytest.approx(0.12 / 0.2)
    short_v, f = _box(0.05, 0.05, 0.05)
    out, rec = plan_swap(short_v, f, _grasp(tip_z=0.08), paper, perturbation_rng(0, "e", "t"))
    assert rec["scale_z"] > 1 and out[:, 2].max() == pytest.approx(0.08 + 0.015)
    wide_v, f = _box(0.075, 0.075, 0.1)
    _, rec = plan_swap(wide_v, f, _grasp(width=0.06), paper, perturbation_rng(0, "e", "t"))
    assert rec["scale_xy"] == 1.0 and any("closed fingers would be 7.5 mm inside" in r for r in rec["reasons"])
    narrow_v, f = _box(0.05, 0.05, 0.1)
    _, rec = plan_swap(narrow_v, f, _grasp(width=0.06), paper, perturbation_rng(0, "e", "t"))
    assert rec["scale_xy"] == 1.0 and not rec["reasons"]  # the pads' gap at grasp onset decides
