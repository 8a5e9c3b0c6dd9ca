"""The workflow end to end on a tiny real configuration: dry run, run, outputs, caching, replay."""

import json
import re

import numpy as np
import pytest
import yaml

from pose6daug.core.contract import LABEL_OBJECT, LABEL_ROBOT, load_episode
from tests.conftest import TEST_CONFIG, run_snakemake

pytestmark = pytest.mark.slow


def job_counts(dry_run_output: str) -> dict[str, int]:
    table = dry_run_output.split("Job stats:")[1]
    return {
        m.group(1): int(m.group(2)) for m in re.finditer(r"^(\w+)\s+(\d+)$", table, re.M) if m.group(1) != "total"
    }


def test_dry_run_lists_the_expected_jobs(workflow_run):
    assert job_counts(workflow_run["dry_run"]) == {
        "objects": 2,
        "object_library": 1,
        "episode": 1,
        "poses": 1,
        "plates": 1,
        "augment": 1,
        "mimicgen": 2,
        "edit2d": 1,
        "quality": 4,
        "quality_report": 1,
        "dataset": 3,
        "dataset_part": 2,
        "train": 4,  # base, swap, hard_ft and the expert's record
        "rollout": 6,
        "rollout_expert": 2,  # the scripted expert's, at priority 0
        "compat": 1,
        "compat_report": 1,
        "hard_objects": 1,
        "report": 1,
        "all": 1,
    }


def test_second_run_has_nothing_to_do(workflow_run):
    out = run_snakemake(workflow_run["dir"], "-n")
    assert "Nothing to be done" in out.stdout + out.stderr


def test_new_episode_schedules_only_its_job(workflow_run, tmp_path):
    cfg = yaml.safe_load(yaml.safe_dump(TEST_CONFIG))
    cfg["episodes"]["t001"] = {"object": "rs_can", "seed": 1}
    extra = tmp_path / "more.yaml"
    extra.write_text(yaml.safe_dump(cfg))
    out = run_snakemake(workflow_run["dir"], "-n", "--configfile", str(extra))
    assert job_counts(out.stdout + out.stderr) == {
        "episode": 1,
        "poses": 1,
        "plates": 1,
        "augment": 1,
        "mimicgen": 2,
        "edit2d": 1,
        "quality": 4,
        "quality_report": 1,
        "dataset": 3,
        "dataset_part": 2,
        "train": 3,  # base, swap, hard_ft; not the expert, which has no dataset
        "rollout": 6,
        "compat": 1,
        "compat_report": 1,
        "hard_objects": 1,
        "report": 1,
        "all": 1,
    }


def test_new_target_schedules_only_the_new_swap_jobs(workflow_run, tmp_path):
    cfg = yaml.safe_load(yaml.safe_dump(TEST_CONFIG))
    cfg["swap"]["targets"].append("box_0")
    cfg["swap"]["seeds"] = [0, 1]
    extra = tmp_path / "more.yaml"
    extra.write_text(yaml.safe_dump(cfg))
    out = run_snakemake(workflow_run["dir"], "-n", "--configfile", str(extra))
    pairs = json.loads((workflow_run["dir"] / "results" / "hard" / "targets.json").read_text())["pairs"]
    made = any((p["episode"], p["target"]) == ("t000", "box_0") for p in pairs)
    assert job_counts(out.stdout + out.stderr) == {
        "augment": 3 - made,  # t000/box_0/0 exists if the failure-driven pairs made it
        "edit2d": 3,
        "mimicgen": 2,
        "quality": 8,
        "quality_report": 1,
        "dataset": 1,
        "dataset_part": 1,
        "train": 1,
        "rollout": 2,
        "report": 1,
        "all": 1,
    }


def test_episode_folder_follows_the_contract(workflow_run):
    ep = load_episode(workflow_run["dir"] / "results" / "episodes" / "t000")
    T = ep.n_frames
    assert ep.meta["success"] and ep.meta["object_id"] == "box_0" and ep.cameras == ["left", "right", "wrist"]
    assert ep.meta["image_size"] == [96, 96] and ep.meta["fps"] == 20 and T > 100
    for cam in ep.cameras:
        f = ep.frames[cam]
        assert f.rgb.dtype == np.uint8 and f.depth_m.dtype == np.float32 and f.rgb.shape == (T, 96, 96, 3)
        assert ep.T_cam_world[cam].shape == (T, 4, 4)
        assert (f.seg == LABEL_ROBOT).any() and (f.seg == LABEL_OBJECT).any()
    closed = ep.trajectory["gripper_closed"].to_numpy()
    onset, release = np.flatnonzero(closed)[[0, -1]]
    assert 0 < onset < release < T - 1 and closed[onset : release + 1].all()  # one grasp interval
    T_obj = ep.matrices("T_world_obj")
    assert np.linalg.norm(T_obj[-1, :3, 3] - T_obj[0, :3, 3]) > 0.2  # the object was carried away
    assert np.abs(T_obj[:onset, :3, 3] - T_obj[0, :3, 3]).max() < 0.002  # static before the grasp
    assert (workflow_run["dir"] / "results" / "episodes" / "t000" / "preview.mp4").stat().st_size > 10_000


def test_replaying_recorded_states_reproduces_the_frames(workflow_run):
    from pose6daug.core.settings import SceneParams
    from pose6daug.sim.episode import render_states
    from pose6daug.sim.scene import CAMERAS, make_env

    wd = workflow_run["dir"]
    ep = load_episode(wd / "results" / "episodes" / "t000")
    env = make_env(wd / "results" / "objects" / "box_0", seed=0, scene=SceneParams.from_dict(ep.meta["scene"]))
    env.reset()
    env.step(np.zeros(env.action_dim))
    idx = [0, ep.n_frames // 3, 2 * ep.n_frames // 3, ep.n_frames - 1]
    states = np.stack(ep.trajectory["sim_state"].to_numpy()[idx])
    frames, K, T_cw = render_states(env, states, CAMERAS, 96, 96)
    for cam in ep.cameras:
        np.testing.assert_array_equal(frames[cam].rgb, ep.frames[cam].rgb[idx])
        np.testing.assert_array_equal(frames[cam].seg, ep.frames[cam].seg[idx])
        np.testing.assert_allclose(frames[cam].depth_m, ep.frames[cam].depth_m[idx], atol=1e-6)
        np.testing.assert_allclose(T_cw[cam], ep.T_cam_world[cam][idx], atol=1e-9)
        np.testing.assert_allclose(K[cam], ep.K[cam])


def test_object_library_index_lists_every_object(workflow_run):
    import json

    index = json.loads((workflow_run["dir"] / "results" / "objects" / "library.json").read_text())
    assert sorted(index) == ["box_0", "rs_can"]
    assert index["rs_can"]["category"] == "can"


def test_unsafe_target_is_refused(workflow_run):
    out = run_snakemake(workflow_run["dir"], "-n", "results/episodes/x;ls", check=False)
    assert out.returncode != 0


def test_default_config_dry_run_lists_the_default_jobs(tmp_path):
    import shutil

    from pose6daug.plan.config import validate_config
    from tests.conftest import REPO

    shutil.copy(REPO / "config.yaml", tmp_path / "config.yaml")
    out = run_snakemake(tmp_path, "-n")
    cfg = yaml.safe_load((REPO / "config.yaml").read_text())
    n_objects = (
        len(cfg["objects"]["robosuite_assets"])
        + len(cfg["objects"]["procedural"]["categories"]) * cfg["objects"]["procedural"]["per_category"]
    )
    swap_eps = cfg["swap"].get("episodes") or list(cfg["episodes"])
    n_swaps = len(swap_eps) * len(cfg["swap"]["targets"]) * len(cfg["swap"]["seeds"])
    n_attempts = len(swap_eps) * len(cfg["swap"]["targets"]) * cfg["baselines"]["mimicgen"]["attempts"]
    n_policies = len(cfg["training"]["policies"]) * len(cfg["training"]["seeds"])
    n_eval_objects = len(cfg["evaluation"]["objects"])
    n_experts = sum(p.get("kind") == "expert" for p in cfg["training"]["policies"].values()) * len(
        cfg["training"]["seeds"]
    )
    assert job_counts(out.stdout + out.stderr) == {
        "objects": n_objects,
        "object_library": 1,
        "episode": len(cfg["episodes"]),
        "poses": len(cfg["episodes"]),  # every episode's, for its compatibility report
        "compat": len(cfg["episodes"]),
        "compat_report": 1,
        "plates": len(swap_eps),
        "augment": n_swaps,
        "mimicgen": n_attempts,
        "edit2d": n_swaps,
        "quality": 2 * n_swaps + n_attempts,
        "quality_report": 1,
        "dataset": len(validate_config(cfg)["datasets"]),
        # the source episodes, dataset_parts.per_job a part; the failure-driven parts join after the checkpoint
        "dataset_part": -(-len(cfg["episodes"]) // cfg["dataset_parts"]["per_job"]),
        "train": n_policies,
        "rollout": (n_policies - n_experts) * n_eval_objects * len(cfg["evaluation"]["seeds"]),
        "rollout_expert": n_experts * n_eval_objects * len(cfg["evaluation"]["seeds"]),
        "hard_objects": 1,  # the checkpoint: the failure-driven jobs join the DAG once it has run
        "report": 1,
        "all": 1,
    }


def test_bad_config_stops_the_workflow_naming_the_key(tmp_path):
    write_config_text = (tmp_path / "config.yaml").write_text
    write_config_text("render:\n  width: huge\nepisodes: {}\n")
    out = run_snakemake(tmp_path, "-n", check=False)
    assert out.returncode != 0 and "render.width: 'huge' is not of type 'integer'" in out.stdout + out.stderr


def test_preset_replaces_config_yaml_and_a_missing_config_is_named(workflow_run, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    out = run_snakemake(empty, "-n", "--config", "preset=test")
    assert job_counts(out.stdout + out.stderr) == job_counts(workflow_run["dry_run"])
    out = run_snakemake(empty, "-n", check=False)
    assert out.returncode != 0 and "no config.yaml in the working directory" in out.stdout + out.stderr
    out = run_snakemake(empty, "-n", "--config", "preset=nope", check=False)
    assert (
        out.returncode != 0
        and "unknown preset 'nope'; known: bench, bench_hard, paper, test" in out.stdout + out.stderr
    )


def test_snakemake_report_shows_tables_plots_contact_sheets_and_videos(workflow_run, tmp_path):
    report = tmp_path / "report.html"
    run_snakemake(workflow_run["dir"], "--report", str(report))
    html = report.read_text()
    for name in ("augmentation_quality.csv", "table1_failure_episodes.csv", "table2_hard_objects.csv",
                 "appendix_all_episodes.csv", "progress_all_episodes.csv", "comparisons.csv", "policies_success.png",
                 "hard_objects.png",
                 "contact_sheet.png",
                 "preview.mp4", "object_library.png"):  # fmt: skip
        assert name in html, name


def test_bench_hard_pairs_the_fit_variant_by_its_own_grasp_checks(tmp_path):
    """bench_hard rescales the paper's way, and its swap_raycast_fit variant fits targets to the grasp: the dry run
    plans every source episode's compatibility under both, before the pairing."""
    from tests.conftest import REPO

    n = len(yaml.safe_load((REPO / "workflow" / "presets" / "bench_hard.yaml").read_text())["episodes"])
    counts = job_counts(
        (out := run_snakemake(tmp_path, "-n", "--config", "preset=bench_hard")).stdout + out.stderr
    )
    assert (counts["compat"], counts["compat_rescale"], counts["hard_objects"]) == (n, n, 1)
    assert "results/compat/rescale_fit/ep019.json" in out.stdout + out.stderr
