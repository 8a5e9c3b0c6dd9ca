"""The swap: identity swap reproduces the recording, rigid coupling, support, grasp compatibility, determinism."""

import cv2
import numpy as np
import pytest
import trimesh

from pose6daug.augment import GraspGeometry, SwapParams, augment_episode, perturbation_rng, plan_swap
from pose6daug.episode_io import load_episode
from pose6daug.geometry import inv_T
from pose6daug.poses import load_poses
from pose6daug.render import LABEL_OBJECT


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


def test_height_is_brought_into_the_grasp_band():
    v, f = _box(0.05, 0.05, 0.05)  # too short for fingertips 8 cm up
    out, rec = plan_swap(v, f, _grasp(tip_z=0.08), SwapParams(rotation_deg=0), perturbation_rng(0, "e", "t"))
    assert (
        0.08 + 0.015 - 1e-9 <= out[:, 2].max() <= 0.08 + 0.04 + 1e-9 and rec["scale_z"] > 1 and not rec["reasons"]
    )
    out, rec = plan_swap(v, f, _grasp(tip_z=0.3), SwapParams(rotation_deg=0), perturbation_rng(0, "e", "t"))
    assert any(r.startswith("height") for r in rec["reasons"])  # would need a 6.3x stretch


def test_a_target_wider_than_the_grasp_is_rescaled_or_rejected():
    wide_v, f = _box(0.075, 0.075, 0.1)
    out, rec = plan_swap(wide_v, f, _grasp(width=0.06), SwapParams(rotation_deg=0), perturbation_rng(0, "e", "t"))
    assert rec["scale_xy"] == pytest.approx(0.06 / 0.075) and rec["target_width_m"] == pytest.approx(0.06)
    assert np.ptp(out[:, 0]) == pytest.approx(0.06)
    huge_v, f = _box(0.2, 0.2, 0.1)
    out, rec = plan_swap(huge_v, f, _grasp(width=0.06), SwapParams(rotation_deg=0), perturbation_rng(0, "e", "t"))
    assert any(r.startswith("width") for r in rec["reasons"])


@pytest.fixture(scope="module")
def identity_swap(workflow_run, tmp_path_factory):
    wd = workflow_run["dir"] / "results"
    out = tmp_path_factory.mktemp("identity") / "aug"
    params = SwapParams(pose_source="sim", rotation_deg=0.0, shift_m=0.0, flip_prob=0.0, rescale=False)
    res = augment_episode(
        wd / "episodes" / "t000",
        wd / "poses" / "t000",
        wd / "plates" / "t000",
        wd / "objects" / "box_0",
        wd / "objects" / "box_0",
        0,
        params,
        out,
    )
    return res, load_episode(out), load_episode(wd / "episodes" / "t000"), wd


@pytest.mark.slow
def test_identity_swap_reproduces_the_recorded_frames(identity_swap):
    res, aug, src, wd = identity_swap
    assert res["qc"]["pass"], res["qc"]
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
        wd / "objects" / "box_0",
        0,
        SwapParams(),
        again,
    )
    rerun = load_episode(again)
    for c in aug.cameras:
        np.testing.assert_array_equal(rerun.frames[c].rgb, aug.frames[c].rgb)
        np.testing.assert_array_equal(rerun.frames[c].seg, aug.frames[c].seg)


def test_schema_defaults_and_swap_params_agree():
    from dataclasses import asdict

    from pose6daug.config import validate_config

    schema = {k: v for k, v in validate_config({})["swap"].items() if k not in ("targets", "seeds")}
    params = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(SwapParams()).items()}
    assert schema == params
