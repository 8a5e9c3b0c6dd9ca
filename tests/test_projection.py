"""The camera convention, proved against the simulator: the canonical mesh, posed with ``T_world_obj`` and ray-cast
(pose6daug.swap.raycast) with ``K`` and ``T_cam_world``, must cover the simulator's object mask, and its depth must
match."""

import numpy as np
import pytest

from pose6daug.core.contract import LABEL_OBJECT
from pose6daug.objects import load_object
from pose6daug.sim import jit
from pose6daug.sim.episode import render_states
from pose6daug.sim.scene import CAMERAS
from pose6daug.swap.raycast import MeshRenderer

SIZE = 128


@pytest.fixture(scope="module")
def rendered(expert_rollout, object_dir):
    env, traj = expert_rollout
    jit.mark_jit_warm()
    phases = traj["phase"].to_numpy()
    picks = {
        "start": 0,
        "descend": int(np.flatnonzero(phases == "descend")[0]),
        "carry": int(np.flatnonzero(phases == "carry")[len(np.flatnonzero(phases == "carry")) // 2]),
        "lift": int(np.flatnonzero(phases == "lift")[-1]),
    }
    idx = list(picks.values())
    frames, K, T_cw = render_states(env, np.stack(traj["sim_state"].to_numpy()[idx]), CAMERAS, SIZE, SIZE)
    return picks, traj, frames, K, T_cw


def test_mesh_projection_matches_simulator_mask_and_depth(rendered, object_dir):
    picks, traj, frames, K, T_cw = rendered
    renderer = MeshRenderer(load_object(object_dir).load_mesh())
    checked = {c: 0 for c in CAMERAS}
    colour_err = []
    ious = []
    for k, frame in enumerate(picks.values()):
        T_world_obj = np.asarray(traj["T_world_obj"].iloc[frame])
        for cam in CAMERAS:
            rgb, depth, seg = frames[cam].rgb[k], frames[cam].depth_m[k], frames[cam].seg[k]
            rgb_mesh, z, hit = renderer.render(K[cam], T_cw[cam][k], T_world_obj, SIZE, SIZE)
            # Pixels where something else (fingers, cabinet) is in front of the object are not the object's.
            occluded = hit & (depth < z - 0.003)
            visible = hit & ~occluded
            if visible.sum() < 30 or occluded.sum() > 0.5 * hit.sum():
                continue
            sim = seg == LABEL_OBJECT
            iou = (visible & sim).sum() / (visible | sim).sum()
            assert iou >= 0.9, f"{cam} frame {frame}: silhouette IoU {iou:.3f}"
            ious.append(iou)
            both = visible & sim
            err = np.abs(depth[both] - z[both])
            assert np.median(err) < 0.001 and np.percentile(err, 95) < 0.01, (cam, frame, np.percentile(err, 95))
            colour_err.append(np.abs(rgb_mesh[both].astype(float) - rgb[both]).mean())
            checked[cam] += 1
    assert all(n >= 1 for n in checked.values()), f"views never checked: {checked}"
    assert np.median(ious) > 0.97
    assert np.median(colour_err) < 40  # texture and lighting close to the simulator's (no shadows, no specular)


def test_wrist_camera_moves_and_fixed_cameras_do_not(rendered):
    picks, traj, frames, K, T_cw = rendered
    assert np.allclose(T_cw["left"], T_cw["left"][0]) and np.allclose(T_cw["right"], T_cw["right"][0])
    moved = np.linalg.norm(T_cw["wrist"][:, :3, 3] - T_cw["wrist"][0, :3, 3], axis=1)
    assert moved.max() > 0.05


def test_mid_motion_wrist_view_sees_the_grasped_object(rendered, object_dir):
    """During the carry the object moves with the gripper: it stays in the wrist image and the mesh projection
    lands on it."""
    picks, traj, frames, K, T_cw = rendered
    k = list(picks).index("carry")
    seg = frames["wrist"].seg[k]
    assert (seg == LABEL_OBJECT).sum() > 50
    renderer = MeshRenderer(load_object(object_dir).load_mesh())
    T_world_obj = np.asarray(traj["T_world_obj"].iloc[picks["carry"]])
    _, _, hit = renderer.render(K["wrist"], T_cw["wrist"][k], T_world_obj, SIZE, SIZE)
    sim = seg == LABEL_OBJECT
    assert (hit & sim).sum() / sim.sum() > 0.9  # every visible object pixel is explained by the posed mesh


def test_segmentation_has_every_label_and_sane_depth(rendered):
    _, _, frames, _, _ = rendered
    for cam in ("left", "right"):
        labels = set(np.unique(frames[cam].seg))
        assert {0, 1, 2, 3} <= labels, (cam, labels)
        d = frames[cam].depth_m
        assert np.all(np.isfinite(d)) and 0.05 < d.min() and d.max() < 20
