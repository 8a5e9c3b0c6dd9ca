"""Fingers that close on the target (swap.fingers: retarget): contact along the closing axis, the finger trajectory,
and a swap whose re-drawn robot is MuJoCo's at the new finger joints, where the recorded fingers reject it."""

import json
import types

import numpy as np
import pytest
import trimesh

from pose6daug.core.contract import LABEL_ROBOT, load_episode
from pose6daug.core.settings import SwapParams
from pose6daug.sim.gripper import PANDA_PAD_HALF, _grid, pad_gaps
from pose6daug.swap import fingers


def _pads(gaps, z=0.05):
    """The Panda pads (left at -x, right at +x: the closing axis is -x) about the origin, one frame per gap."""
    g = _grid(4) * PANDA_PAD_HALF
    return np.stack([np.concatenate([g + [-(w / 2 + 0.004), 0, z], g + [w / 2 + 0.004, 0, z]]) for w in gaps])


def _box(x, y=0.03, z=0.1, dx=0.0):
    m = trimesh.creation.box([x, y, z])
    m.apply_translation([dx, 0, z / 2])
    return np.asarray(m.vertices), np.asarray(m.faces)


def test_each_pad_is_moved_until_it_touches_the_hull():
    eye = np.eye(4)[None]
    for width, expected in ((0.04, -0.005), (0.05, 0.0), (0.06, 0.005)):
        np.testing.assert_allclose(fingers.contact_offsets(_pads([0.05]), eye, *_box(width)), [[expected] * 2],
                                   atol=1e-9)  # fmt: skip
    # off centre: the left pad (at -x) closes 1 cm, the right one touches already
    np.testing.assert_allclose(fingers.contact_offsets(_pads([0.05]), eye, *_box(0.04, dx=0.005)), [[-0.01, 0.0]],
                               atol=1e-9)  # fmt: skip
    # above the object: closing never touches it
    assert np.isneginf(fingers.contact_offsets(_pads([0.05], z=0.2), eye, *_box(0.05))).all()


def _trajectory(source_width=0.05):
    """A grasp from the side of a box: open 8 cm, closing over frames 10-14, held 15-29, opening 30-34."""
    opening = np.r_[np.full(10, 0.08), np.linspace(0.08, source_width, 6)[1:], np.full(15, source_width),
                    np.linspace(source_width, 0.08, 6)[1:], np.full(5, 0.08)]  # fmt: skip
    closed = np.zeros(len(opening), bool)
    closed[10:30] = True
    return _pads(opening), opening, closed, 15, 30


@pytest.mark.parametrize("width", [0.04, 0.065])
def test_the_fingers_close_on_the_target_at_its_own_width(width):
    pads, opening, closed, onset, release = _trajectory()
    T = np.broadcast_to(np.eye(4), (len(pads), 4, 4))
    source = fingers.contact_offsets(pads, T, *_box(0.05))
    out = fingers.retarget(pads, opening, closed, onset, release, T, *_box(width), source)
    assert not out["reasons"], out["reasons"]
    held = slice(onset, release)
    np.testing.assert_allclose(out["offsets"][held], (width - 0.05) / 2, atol=1e-9)
    np.testing.assert_allclose(out["opening_m"][held], width, atol=1e-9)
    for t in range(onset, release):  # each pad on the target's surface, neither inside it
        assert max(pad_gaps(out["pads_world"][t], np.eye(4), *_box(width))) < 1e-9
    # never wider than the fingers open; they close, then open, without turning back or jumping
    assert out["opening_m"].max() <= opening.max() + 1e-9
    step = np.diff(out["opening_m"])
    assert (step[: onset - 1] <= 1e-12).all() and (step[release - 1 :] >= -1e-12).all(), step
    assert np.abs(step).max() <= 1.5 * np.abs(np.diff(opening)).max()


def test_the_source_itself_keeps_its_recorded_fingers():
    # the recorded pads 1 mm inside the source on each side, as MuJoCo's soft contacts leave them
    pads, opening, closed, onset, release = _trajectory()
    T = np.broadcast_to(np.eye(4), (len(pads), 4, 4))
    source = fingers.contact_offsets(pads, T, *_box(0.052))
    assert np.allclose(source[onset:release], 0.001)
    out = fingers.retarget(pads, opening, closed, onset, release, T, *_box(0.052), source)
    assert not out["reasons"] and not out["offsets"].any()
    np.testing.assert_array_equal(out["pads_world"], pads)


def test_a_target_wider_than_the_fingers_open_or_beside_them_is_rejected():
    pads, opening, closed, onset, release = _trajectory()
    T = np.broadcast_to(np.eye(4), (len(pads), 4, 4))
    source = fingers.contact_offsets(pads, T, *_box(0.05))
    wide = fingers.retarget(pads, opening, closed, onset, release, T, *_box(0.09), source)
    assert [r.split(":")[0] for r in wide["reasons"]] == ["width"] and "wider than the 8.0 cm" in wide["reasons"][
        0
    ]
    low = fingers.retarget(pads, opening, closed, onset, release, T, *_box(0.05, z=0.02), source)
    assert low["reasons"] and low["reasons"][0].startswith("pads: retargeted, the left and right finger pad")


def test_an_episode_without_states_or_model_keeps_its_recorded_fingers(tmp_path):
    import pandas as pd

    folder = types.SimpleNamespace(dir=tmp_path, meta={}, trajectory=pd.DataFrame({"action": [0]}))
    assert "no simulator states" in fingers.unsupported(folder)
    states = types.SimpleNamespace(dir=tmp_path, meta={}, trajectory=pd.DataFrame({"sim_state": [0]}))
    assert "no model" in fingers.unsupported(states)
    (tmp_path / "source_model.xml").write_text("<mujoco><worldbody><body><joint type='hinge'/>"
                                               "<geom name='g0_finger1_pad_collision'/></body></worldbody></mujoco>")  # fmt: skip
    assert "below a slide joint" in fingers.unsupported(states)
    scene = types.SimpleNamespace(dir=tmp_path / "x", meta={"scene": {"fps": 20}}, trajectory=states.trajectory)
    assert fingers.unsupported(scene) is None


@pytest.fixture(scope="module")
def wide_swap(workflow_run, tmp_path_factory):
    """The test episode's own box, 25% wider across the fingers: rejected by width with the recorded fingers,
    swapped with retargeted ones."""
    from pose6daug.objects import load_object
    from pose6daug.objects.library import entry_from_mesh
    from pose6daug.swap.augment import augment_episode

    wd = workflow_run["dir"] / "results"
    tmp = tmp_path_factory.mktemp("fingers")
    base = load_object(wd / "objects" / "box_0")
    mesh = base.load_mesh()
    mesh.apply_scale([1.25, 1.25, 1.0])
    entry_from_mesh(mesh, base, "box_wide", tmp / "box_wide")
    params = SwapParams(pose_source="sim", rotation_deg=0.0, shift_m=0.0, flip_prob=0.0, rescale=False)
    args = (wd / "episodes" / "t000", wd / "poses" / "t000", wd / "plates" / "t000", tmp / "box_wide", 0)
    recorded = augment_episode(*args, SwapParams(**{**params.__dict__, "fingers": "recorded"}), tmp / "recorded")
    retarget = augment_episode(*args, params, tmp / "retarget")
    return recorded["qc"], retarget["qc"], tmp / "retarget", wd


@pytest.mark.slow
def test_a_wider_target_is_grasped_at_its_own_width(wide_swap):
    recorded, qc, out, wd = wide_swap
    assert "width" in recorded["rejected_by"], recorded["reasons"]
    assert qc["pass"], qc["reasons"]
    assert qc["physics"]["run"] and qc["physics"]["success"]
    aug, src = load_episode(out, frames=False), load_episode(wd / "episodes" / "t000", frames=False)
    np.testing.assert_array_equal(np.stack(aug.trajectory["action"]), np.stack(src.trajectory["action"]))
    assert "unchanged" in aug.meta["fingers"]["actions"]
    onset, release = qc["grasp"]["onset"], qc["grasp"]["release"]
    held = slice(onset, release)
    widened = (
        aug.trajectory["gripper_opening_m"].to_numpy()[held] - src.trajectory["gripper_opening_m"].to_numpy()[held]
    )
    assert widened.min() > 0.008, widened  # 25% of a box about 5 cm across
    # the written pads touch the target over the grasp, as the recorded ones touched the source
    mesh = trimesh.load(out / "object_mesh.glb", force="mesh")
    with np.load(out / "gripper.npz") as z:
        pads = z["pads_world"]
    T = aug.matrices("T_world_obj")
    for t in range(onset, release, 10):
        assert max(pad_gaps(pads[t], T[t], mesh.vertices, mesh.faces)) < 1e-3
    # the fingers the frames show are those the physics replay closed on the target
    assert qc["fingers"]["replay_error_mm"]["median"] < 1.5, qc["fingers"]["replay_error_mm"]


@pytest.mark.slow
def test_the_redrawn_robot_is_mujocos_at_the_new_finger_joints(wide_swap, tmp_path):
    """The written frames' robot against MuJoCo's render of the scene at the written (retargeted) states: the
    same pixels, where the source's recorded fingers differ in the wrist view."""
    from pose6daug.quality.simulator import simulator_reference, target_env

    _, qc, out, wd = wide_swap
    aug, src = load_episode(out), load_episode(wd / "episodes" / "t000")
    frames = np.arange(qc["grasp"]["onset"], qc["grasp"]["release"], 12)
    env, _ = target_env(aug, out, wd / "objects" / "box_0", tmp_path)
    try:
        ref = simulator_reference(env, aug, frames)
    finally:
        env.close()
    for c in aug.cameras:
        ours, sim = aug.frames[c].seg[frames] == LABEL_ROBOT, ref[c][2] == LABEL_ROBOT
        theirs = src.frames[c].seg[frames] == LABEL_ROBOT
        assert (ours != sim).sum() <= 0.01 * sim.sum(), (c, (ours != sim).sum(), sim.sum())
        if c == "wrist":
            assert (theirs != sim).sum() > 5 * max((ours != sim).sum(), 1), (
                (theirs != sim).sum(),
                (ours != sim).sum(),
            )
    assert json.loads((out / "qc.json").read_text())["fingers"]["robot_repainted_px"]["wrist"] > 0


def test_the_ablation_swaps_the_same_pairs_with_the_recorded_fingers():
    from pose6daug.plan import jobs
    from pose6daug.plan.config import validate_config

    cfg = validate_config({"episodes": {"e0": {"object": "rs_can", "seed": 0}}, "swap": {"targets": ["can_1"]},
                           "baselines": {"methods": ["swap_fingers_recorded"]}})  # fmt: skip
    assert jobs.swap_params(cfg, "swap_fingers_recorded")["fingers"] == "recorded"
    assert jobs.swap_params(cfg)["fingers"] == "retarget"
    assert {m for m, *_ in jobs.method_jobs(cfg)} == {"pose6daug", "swap_fingers_recorded"}
    assert jobs.method_folder("swap_fingers_recorded", "e0", "can_1", 0).startswith("results/ablation/")
