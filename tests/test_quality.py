"""Quality metrics: fidelity against the simulator, cross-view consistency, the aggregate table."""

import json
import shutil

import numpy as np
import pandas as pd
import pytest

from pose6daug.core.contract import load_episode
from pose6daug.core.geometry import project_points
from pose6daug.core.settings import QualityParams
from pose6daug.quality.evaluate import evaluate
from pose6daug.quality.measures import cross_view_errors, psnr
from pose6daug.quality.report import write_report

pytestmark = pytest.mark.slow


def _disk(h, w, uv, r=4):
    v, u = np.mgrid[0:h, 0:w]
    return (u - uv[0]) ** 2 + (v - uv[1]) ** 2 <= r**2


def test_cross_view_error_is_zero_for_consistent_masks_and_sees_a_shift(workflow_run):
    ep = load_episode(workflow_run["dir"] / "results" / "episodes" / "t000", frames=False)
    H, W = ep.meta["image_size"]
    frames = np.arange(0, ep.n_frames, 20)
    T_obj = ep.matrices("T_world_obj")
    masks = {c: [] for c in ep.cameras}
    shifted = {c: [] for c in ep.cameras}
    for t in frames:
        p = T_obj[t][:3, 3] + T_obj[t][:3, 2] * 0.03  # a point on the object's axis
        for c in ep.cameras:
            uv, _ = project_points(ep.K[c], ep.T_cam_world[c][t], p[None])
            masks[c].append(_disk(H, W, uv[0]))
            shifted[c].append(_disk(H, W, uv[0] + ([6, 0] if c == "wrist" else [0, 0])))
    masks = {c: np.stack(m) for c, m in masks.items()}
    shifted = {c: np.stack(m) for c, m in shifted.items()}
    e = cross_view_errors(masks, ep.K, ep.T_cam_world, ["left", "right"], "wrist", frames, 10)
    e_shift = cross_view_errors(shifted, ep.K, ep.T_cam_world, ["left", "right"], "wrist", frames, 10)
    ok = np.isfinite(e) & np.isfinite(e_shift)
    assert ok.sum() >= 5
    assert np.median(e[ok]) < 0.5, e  # pixel quantisation of the disks only
    assert np.median(e_shift[ok]) == pytest.approx(6.0, abs=0.6)


def test_psnr_of_identical_and_shifted_images():
    a = np.random.default_rng(0).integers(0, 256, (16, 16, 3), dtype=np.uint8)
    assert psnr(a, a) == float("inf")
    b = np.clip(a.astype(int) + 10, 0, 255).astype(np.uint8)
    assert 25 < psnr(a, b) < 29  # about 20 log10(255 / 10)


@pytest.fixture(scope="module")
def identity_quality(identity_swap):
    res, aug, src, wd = identity_swap
    return evaluate(aug.dir, src.dir, wd / "objects" / "box_0", "pose6daug", QualityParams(frame_stride=6))


def test_identity_swap_is_faithful_to_the_simulator(identity_quality):
    q = identity_quality
    assert q["valid"]
    assert q["renderer"] == "mujoco"
    for c, v in q["fidelity"].items():
        assert v["iou"] > 0.9, (c, v["iou"])
        # MuJoCo draws the target in the episode's own model: the swapped region is the simulator's, the wrist's too
        assert v["psnr_region_db"] >= 25 and v["psnr_target_db"] >= 28, (c, v)
    assert q["physics_replay"]["success"]
    assert q["penetration_m"]["max"] < 0.01


def test_target_at_a_wrong_pose_has_no_overlap(identity_swap, identity_quality, tmp_path):
    res, aug, src, wd = identity_swap
    bad = tmp_path / "wrong_pose"
    shutil.copytree(aug.dir, bad)
    traj = pd.read_parquet(bad / "trajectory.parquet")
    T = np.stack(traj["T_world_obj"].to_numpy()).reshape(-1, 4, 4).copy()
    T[:, 1, 3] += 0.25  # 25 cm to the side: where the frames show no object
    traj["T_world_obj"] = [m.reshape(16).tolist() for m in T]
    traj.to_parquet(bad / "trajectory.parquet", index=False)
    q = evaluate(bad, src.dir, wd / "objects" / "box_0", "pose6daug", QualityParams(frame_stride=6))
    for c, v in q["fidelity"].items():
        assert v["iou"] < 0.1, (c, v["iou"])
        assert v["psnr_region_db"] < identity_quality["fidelity"][c]["psnr_region_db"]


def test_2d_editing_is_less_consistent_across_views_than_the_swap(workflow_run):
    wd = workflow_run["dir"] / "results" / "quality"
    swap = json.loads((wd / "pose6daug/t000/rs_can/0.json").read_text())
    edit = json.loads((wd / "edit2d/t000/rs_can/0.json").read_text())
    e_swap, e_2d = swap["cross_view_px"]["augmented"]["mean"], edit["cross_view_px"]["augmented"]["mean"]
    # The swap's error is the measure's floor (the simulator's own); the 2D edit's is measurably above it.
    assert e_swap < 1.1 * swap["cross_view_px"]["simulator"]["mean"] + 0.5
    assert e_2d > 1.2 * e_swap and e_2d - e_swap > 0.5, (e_2d, e_swap)


def test_report_counts_every_attempt_and_its_yield(workflow_run, tmp_path):
    wd = workflow_run["dir"] / "results"
    table = pd.read_csv(wd / "report" / "augmentation_quality.csv").set_index("method")
    assert set(table.index) == {"pose6daug", "mimicgen", "edit2d"}
    valid = [
        json.loads((wd / f"baselines/mimicgen/t000/rs_can/{a}/attempt.json").read_text())["valid"] for a in (0, 1)
    ]
    assert table.loc["mimicgen", "attempted"] == 2 and table.loc["mimicgen", "valid"] == sum(valid)
    assert table.loc["mimicgen", "yield"] == pytest.approx(sum(valid) / 2)
    assert table.loc["edit2d", "yield"] == 1.0
    rows = [json.loads(p.read_text()) for p in sorted((wd / "quality").rglob("*.json"))]
    again = write_report(rows, tmp_path / "again")
    assert pd.DataFrame(again).set_index("method")["valid"].to_dict() == table["valid"].to_dict()
    md = (wd / "report" / "augmentation_quality.md").read_text()
    assert "per-view 2D editing (stands in for VACE)" in md and "by construction" in md


def test_the_quality_table_counts_the_episodes_each_check_rejected(tmp_path):
    from pose6daug.quality.report import write_report

    def row(valid, rejected_by):
        return {"method": "pose6daug", "source_episode": "e", "valid": valid, "method_cpu_seconds": 1.0,
                "rejected_by": rejected_by, "fidelity": {}, "cross_view_px": {}}  # fmt: skip

    rows = [row(True, []), row(False, ["plate", "width"]), row(False, ["width"]), row(False, ["labels"])]
    (table,) = write_report(rows, tmp_path / "q")
    assert table["rejected_by"] == "labels 1, plate 1, width 2" and table["valid"] == 1
    assert "labels 1, plate 1, width 2" in (tmp_path / "q.md").read_text()


def test_the_simulator_variant_is_the_reference_itself(identity_swap, tmp_path):
    """The ablation's appearance ceiling (swap.renderer: simulator) renders the whole scene as the quality stage's
    reference does: the swapped region matches it to the last few grey levels."""
    from dataclasses import replace

    from pose6daug.core.settings import SwapParams
    from pose6daug.plan.jobs import swap_params
    from pose6daug.swap.augment import augment_episode

    res, aug, src, wd = identity_swap
    params = replace(SwapParams.from_dict(swap_params({"swap": {}}, "swap_simulator_paper")), rotation_deg=0.0)
    assert params.renderer == "simulator" and params.rescale_mode == "paper"
    out = tmp_path / "sim"
    augment_episode(
        src.dir, wd / "poses" / "t000", wd / "plates" / "t000", wd / "objects" / "box_0", 0, params, out
    )
    q = evaluate(out, src.dir, wd / "objects" / "box_0", "pose6daug", QualityParams(frame_stride=6))
    assert q["renderer"] == "simulator"
    for c, v in q["fidelity"].items():
        assert v["psnr_region_db"] >= 40, (c, v["psnr_region_db"])


def test_the_quality_table_has_a_row_per_renderer_with_target_and_plate_apart_and_the_scales(tmp_path):
    def row(renderer, target_db, plate_db, scale_z):
        view = {"iou": 1.0, "psnr_region_db": min(target_db, plate_db), "psnr_target_db": target_db,
                "psnr_plate_db": plate_db, "psnr_frame_db": 40.0, "ssim_region": 1.0, "ssim_frame": 1.0,
                "temporal_change": {"abs_error": 0.0}}  # fmt: skip
        return {"method": "pose6daug", "source_episode": "results/episodes/e0", "valid": True, "renderer": renderer,
                "episode": "results/augmented/e0/can_1/0", "method_cpu_seconds": 1.0, "rejected_by": [],
                "fidelity": {"left": view, "wrist": view}, "cross_view_px": {},
                "scales": {"scale_z": scale_z, "scale_xy": 1.0}}  # fmt: skip

    rows = [row("mujoco", 40.0, 30.0, 1.0), row("raycast", 16.0, 30.0, 1.2), row("mujoco", 38.0, 28.0, 1.1)]
    table = {r["renderer"]: r for r in write_report(rows, tmp_path / "q")}
    assert set(table) == {"mujoco", "raycast"} and table["mujoco"]["valid"] == 2
    assert table["mujoco"]["psnr_target_db"] == 39.0 and table["raycast"]["psnr_plate_db"] == 30.0
    assert table["raycast"]["psnr_region_db_by_view"] == "left 16.0, wrist 16.0"
    # a camera identical to the simulator's in every episode is named so, not dropped from the column
    same = row("mujoco", float("inf"), float("inf"), 1.0)
    same["fidelity"] = {
        "left": {**same["fidelity"]["left"]},
        "wrist": {**same["fidelity"]["wrist"], "psnr_region_db": 34.0},
    }
    assert write_report([same], tmp_path / "s")[0]["psnr_region_db_by_view"] == "left identical, wrist 34.0"
    md = (tmp_path / "q.md").read_text()
    assert "| pose6daug | e0 | can_1 | 3 | 3 | 1.00-1.20 | 1.00-1.00 |" in md
    assert "renderer" in pd.read_csv(tmp_path / "q.csv").columns
