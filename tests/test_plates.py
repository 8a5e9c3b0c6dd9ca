"""Background plates: untouched outside the hole, and inside it close to the scene rendered without the object."""

import numpy as np
import pytest

from pose6daug.core.contract import LABEL_OBJECT, LABEL_ROBOT, load_episode
from pose6daug.core.io_utils import read_json
from pose6daug.swap.plates import INPAINT, KEPT, REPROJECTION, TEMPORAL, nearest_clean_frame, splat

pytestmark = pytest.mark.slow


def test_nearest_clean_frame_picks_the_closest_in_time():
    clean = np.array([1, 0, 0, 0, 1, 0], bool)[:, None, None]
    assert nearest_clean_frame(clean)[:, 0, 0].tolist() == [0, 0, 0, 4, 4, 4]
    assert nearest_clean_frame(np.zeros((3, 1, 1), bool))[:, 0, 0].tolist() == [-1, -1, -1]


def test_splat_keeps_the_nearest_point():
    K = np.array([[10.0, 0, 2], [0, 10.0, 2], [0, 0, 1]])
    pts = np.array([[0.0, 0, 2.0], [0.0, 0, 1.0]])
    rgb, z, hit = splat(
        pts, np.array([[255, 0, 0], [0, 255, 0]], np.uint8), K, np.eye(4), 5, 5, densify_iterations=0
    )
    assert hit[2, 2] and z[2, 2] == pytest.approx(1.0) and rgb[2, 2].tolist() == [0, 255, 0]
    assert hit.sum() == 1


def _render_without_object(wd, ep, frames_idx):
    from pose6daug.core.settings import SceneParams
    from pose6daug.sim.episode import render_states
    from pose6daug.sim.scene import CAMERAS, make_env

    env = make_env(
        wd / "results" / "objects" / ep.meta["object_id"], seed=0, scene=SceneParams.from_dict(ep.meta["scene"])
    )
    env.reset()
    env.step(np.zeros(env.action_dim))
    states = np.stack(ep.trajectory["sim_state"].to_numpy()[frames_idx]).copy()
    # Move the object out of every view: the qpos of its free joint follows the robot's in the state vector.
    env.sim.set_state_from_flattened(states[0])
    adr = env.sim.model.get_joint_qpos_addr(env.obj.joints[0])[0]
    states[:, 1 + adr : 1 + adr + 3] = [5.0, 5.0, -5.0]
    frames, _, _ = render_states(env, states, CAMERAS, *ep.meta["image_size"][::-1])
    return frames


def test_plates_match_the_scene_without_the_object(workflow_run):
    wd = workflow_run["dir"]
    ep = load_episode(wd / "results" / "episodes" / "t000")
    plates = {c: np.load(wd / "results" / "plates" / "t000" / f"{c}.npz") for c in ep.cameras}
    idx = np.linspace(0, ep.n_frames - 1, 6).round().astype(int)
    truth = _render_without_object(wd, ep, idx)
    for c in ep.cameras:
        p = plates[c]
        hole, method = p["hole"], p["method"]
        assert (method[~hole] == KEPT).all() and (method[hole] != KEPT).all()
        np.testing.assert_array_equal(p["rgb"][~hole], ep.frames[c].rgb[~hole])  # untouched outside the hole
        assert hole[ep.frames[c].seg == LABEL_OBJECT].all()
        h = hole[idx]
        gt = truth[c].rgb.astype(float)
        err_plate = np.abs(p["rgb"][idx].astype(float) - gt)[h].mean()
        err_orig = np.abs(ep.frames[c].rgb[idx].astype(float) - gt)[h].mean()
        assert err_plate < 15 and err_plate < 0.35 * err_orig, (c, err_plate, err_orig)
        # where the object hid the robot (the fingers behind it), the plate shows the robot, rendered at its state
        robot = h & (truth[c].seg == LABEL_ROBOT)
        if robot.sum() >= 20:
            assert (p["seg"][idx][robot] == LABEL_ROBOT).mean() > 0.9, c
            assert np.abs(p["rgb"][idx].astype(float) - gt)[robot].mean() < 10, c
    restored = read_json(wd / "results" / "plates" / "t000" / "plates.json")["model_render"]
    assert restored["wrist"]["robot_restored_pixels"] > 0
    fixed = [c for c in ep.cameras if c != "wrist"]
    for c in fixed:  # the object moves away, so the fixed views fill almost everything from other frames
        assert (plates[c]["method"] == TEMPORAL).sum() > 0.9 * plates[c]["hole"].sum()
    wrist = plates["wrist"]["method"]
    assert (wrist == TEMPORAL).sum() == 0 and (wrist == REPROJECTION).sum() > 0.8 * (wrist != KEPT).sum()
    assert ((wrist == INPAINT).sum() + (wrist == REPROJECTION).sum()) == (wrist != KEPT).sum()


def _one_view_episode(depth, seg, supports=()):
    """A one-frame, one-camera episode (nothing to fill from but the frame itself: every hole pixel is inpainted)."""
    import pandas as pd

    from pose6daug.core.contract import CameraFrames, Episode

    H, W = depth.shape
    K = np.array([[40.0, 0, W / 2], [0, 40.0, H / 2], [0, 0, 1]])
    T_cam_world = np.eye(4)[None]  # looking along world +z
    meta = {"cameras": ["cam"], "image_size": [H, W], "supports": list(supports)}
    rgb = np.full((1, H, W, 3), 128, np.uint8)
    frames = {"cam": CameraFrames(rgb, depth[None].astype(np.float32), seg[None].astype(np.uint8))}
    return Episode(None, meta, {"cam": K}, {"cam": T_cam_world}, frames, pd.DataFrame({"frame": [0]}))


def test_plate_depth_is_never_inpainted_into_negative_metres():
    """Inpainting metres (OpenCV's Telea) beside the robot, which stands near the camera, extrapolates to
    negative depths that would show through any target; a hole's depth comes from the geometry behind it."""
    from pose6daug.core.contract import LABEL_FIXTURE, LABEL_ROBOT
    from pose6daug.swap.plates import compute_plates

    H = W = 32
    depth = np.tile(np.linspace(1.0, 0.07, W), (H, 1))  # a steep background, then the robot at the left
    seg = np.full((H, W), LABEL_FIXTURE)
    depth[:, :10], seg[:, :10] = 0.05, LABEL_ROBOT
    depth[8:24, 12:26], seg[8:24, 12:26] = 0.3, LABEL_OBJECT
    plate = compute_plates(_one_view_episode(depth, seg), dilate_px=1)["plates"]["cam"]
    hole = plate["hole"][0]
    assert (plate["method"][0][hole] == INPAINT).all()
    d = plate["depth"][0]
    assert np.isfinite(d).all() and (d > 0).all()
    # the nearest scene pixel's depth: the background around the hole, never the robot's
    ring = ~hole & (seg != LABEL_ROBOT) & (np.abs(np.arange(W) - 19)[None] < 10)
    assert d[hole].min() >= depth[ring].min() - 1e-6 and d[hole].max() <= depth[ring].max() + 1e-6


def test_plate_depth_of_a_hole_on_a_support_is_the_support_plane():
    from pose6daug.core.contract import LABEL_FIXTURE
    from pose6daug.swap.plates import compute_plates

    H = W = 24
    depth = np.full((H, W), 1.0)  # the camera looks down +z at a plane 1 m away (world z = 1)
    seg = np.full((H, W), LABEL_FIXTURE)
    depth[6:18, 6:18], seg[6:18, 6:18] = 0.8, LABEL_OBJECT
    support = {"x": [-5.0, 5.0], "y": [-5.0, 5.0], "z": 1.0}
    plate = compute_plates(_one_view_episode(depth, seg, [support]), dilate_px=1)["plates"]["cam"]
    np.testing.assert_allclose(plate["depth"][0], 1.0, atol=1e-6)


def test_lost_to_plate_counts_target_pixels_hidden_where_the_source_was():
    from pose6daug.core.contract import LABEL_FIXTURE, LABEL_ROBOT
    from pose6daug.swap.composite import lost_to_plate

    tgt = np.zeros((10, 10), bool)
    tgt[2:8, 2:8] = True  # interior: 4 x 4
    src = np.zeros_like(tgt)
    src[2:8, 2:5] = True
    seg = np.full(tgt.shape, LABEL_FIXTURE)
    nearer = np.ones_like(tgt)
    assert lost_to_plate(tgt, seg, src, nearer) == (16, 0)
    nearer[:, 3] = False  # a wrong plate depth in one column of the source's pixels: 4 interior pixels lost
    assert lost_to_plate(tgt, seg, src, nearer) == (16, 4)
    seg[:, 3] = LABEL_ROBOT  # the robot in front is no loss
    assert lost_to_plate(tgt, seg, src, nearer) == (16, 0)


def test_relight_scales_only_the_scene_surface_the_model_shows():
    """Differential rendering: the plate is scaled by the ratio of two renders only where it shows the model's scene
    (scene label, the same depth); the robot, and a surface the model does not have, keep their colour."""
    from pose6daug.core.contract import LABEL_FIXTURE
    from pose6daug.swap.mjrender import _ratio, relight

    rgb = np.full((2, 3, 3), 200, np.uint8)
    depth = np.array([[1.0, 1.0, 1.0], [1.0, 2.0, 1.0]], np.float32)
    seg = np.array([[LABEL_FIXTURE, LABEL_FIXTURE, LABEL_ROBOT], [0, LABEL_FIXTURE, LABEL_FIXTURE]], np.uint8)
    lit, shadowed = np.full((2, 3, 3), 159, np.uint8), np.full((2, 3, 3), 79, np.uint8)  # half the light
    out = relight(rgb, depth, seg, _ratio(shadowed, lit), np.ones((2, 3), np.float32))
    assert out[0, 0].tolist() == [100] * 3 and out[1, 0].tolist() == [100] * 3 and out[1, 2].tolist() == [100] * 3
    assert out[0, 2].tolist() == [200] * 3  # the robot
    assert out[1, 1].tolist() == [200] * 3  # a surface 1 m behind the model's
    assert (_ratio(np.zeros((1, 1, 3), np.uint8), np.full((1, 1, 3), 255, np.uint8)) == 1).all()  # no shadow's


def test_a_light_that_casts_shadows_puts_the_targets_shadow_on_the_scene(workflow_run):
    """Differential rendering in the episode's own model: with its light made to cast shadows, the scene under the
    target darkens by the ratio of the scene with the target over the scene alone, and nowhere on the target; with
    shadows off (or robosuite's lights, which cast none) nothing is relit."""
    from pose6daug.objects.library import load_mesh_file
    from pose6daug.swap.mjrender import MODEL_FILE, ModelRenderer, render_target

    wd = workflow_run["dir"] / "results"
    ep = load_episode(wd / "episodes" / "t000")
    aug = wd / "augmented" / "t000" / "rs_can" / "0"
    xml = (wd / "plates" / "t000" / MODEL_FILE).read_text()
    assert 'castshadow="false"' in xml
    mesh, T = load_mesh_file(aug / "object_mesh.glb"), load_episode(aug, frames=False).matrices("T_world_obj")
    lit = ModelRenderer(ep, xml.replace('castshadow="false"', 'castshadow="true"'), mesh)
    try:
        rgb, depth, mask, ratio, scene_depth = render_target(lit, 0, T[0], ["left"])["left"]
    finally:
        lit.close()
    shade = ratio.mean(-1)
    assert mask.any() and (shade[mask] == 1).all()
    dark = (shade < 0.9) & ~mask
    assert dark.sum() >= 5 and np.isfinite(scene_depth[dark]).all()
    ys, xs = np.nonzero(mask)
    dy, dx = np.nonzero(dark)
    assert abs(np.median(dx) - np.median(xs)) < 20 and abs(np.median(dy) - np.median(ys)) < 20  # beside the target
    plain = ModelRenderer(ep, xml, mesh)
    try:
        assert render_target(plain, 0, T[0], ["left"])["left"][3] is None
    finally:
        plain.close()


def test_a_loss_to_the_plate_rejects_past_a_share_and_a_floor_of_pixels():
    """3 of a far view's 20 interior pixels hidden (15%, a boundary's noise) is no rejection, nor 5 of 600; 12 of
    100 is, at its frame, and the record says by how many pixels."""
    from pose6daug.core.settings import SwapParams
    from pose6daug.swap.augment import plate_loss

    params = SwapParams()  # 1% and at least 4 pixels
    interior = np.array([20, 20, 600, 100])
    assert plate_loss(interior, np.array([3, 0, 5, 0]), params)["past_bound_px"] <= 0
    out = plate_loss(interior, np.array([3, 0, 5, 12]), params)
    assert (out["frame"], out["lost_px"], out["interior_px"], out["past_bound_px"]) == (3, 12, 100, 8)
    share_only = plate_loss(interior, np.array([3, 0, 5, 0]), SwapParams(min_lost_to_plate_px=0))
    assert share_only["frame"] == 0 and share_only["past_bound_px"] > 0  # without the floor, 15% is a rejection
