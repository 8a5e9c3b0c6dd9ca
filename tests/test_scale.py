"""Job granularity (swap.per_job): batch jobs write exactly what single jobs write, resume after a crash, and plan
as fewer jobs while any single augmented episode stays a target."""

import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pytest
import yaml

from pose6daug.core.contract import load_episode
from pose6daug.core.settings import SwapParams
from pose6daug.plan.config import load_schema
from pose6daug.swap.augment import augment_batch
from tests.conftest import TEST_CONFIG, run_snakemake

pytestmark = pytest.mark.slow


def test_batch_job_writes_what_the_single_job_writes_and_resumes(workflow_run, tmp_path):
    wd = workflow_run["dir"] / "results"
    params = SwapParams.from_dict(
        {k: v for k, v in TEST_CONFIG["swap"].items() if k not in ("targets", "seeds", "per_job")}
    )
    inputs = (wd / "episodes" / "t000", wd / "poses" / "t000", wd / "plates" / "t000", wd / "objects")
    jobs = [("rs_can", 0), ("rs_can", 1)]
    out, manifest = tmp_path / "aug", tmp_path / "batch_0.json"

    def batch_job(params):
        """The batch job as the workflow runs it, in a process of its own like the single job's."""
        names = ("--episode", "--poses", "--plates", "--objects")
        args = [a for name, v in zip(names, inputs, strict=True) for a in (name, str(v))]
        args += ["--jobs", json.dumps(jobs), "--out-root", str(out), "--manifest", str(manifest)]
        args += ["--params", json.dumps(dataclasses.asdict(params))]
        subprocess.run([sys.executable, "-m", "pose6daug.swap.augment", *args], check=True, capture_output=True)
        return json.loads(manifest.read_text())

    rec = batch_job(params)
    assert [(r["target"], r["seed"], r["reused"]) for r in rec["episodes"]] == [
        ("rs_can", 0, False),
        ("rs_can", 1, False),
    ]
    single, batched = load_episode(wd / "augmented" / "t000" / "rs_can" / "0"), load_episode(out / "rs_can" / "0")
    for c in single.cameras:
        np.testing.assert_array_equal(batched.frames[c].rgb, single.frames[c].rgb)
        np.testing.assert_array_equal(batched.frames[c].seg, single.frames[c].seg)
    assert json.loads((out / "rs_can" / "0" / "qc.json").read_text()) == json.loads(
        (wd / "augmented" / "t000" / "rs_can" / "0" / "qc.json").read_text()
    )
    # a crash after the first episode: its folder is complete (atomic), the second and the manifest are missing
    import shutil

    shutil.rmtree(out / "rs_can" / "1")
    manifest.unlink()
    stamp = (out / "rs_can" / "0" / "augment.json").stat().st_mtime_ns
    rec = batch_job(params)
    assert [r["reused"] for r in rec["episodes"]] == [True, False]
    assert (out / "rs_can" / "0" / "augment.json").stat().st_mtime_ns == stamp
    # other settings: nothing is reused
    other = SwapParams.from_dict({**params.__dict__, "shift_m": 0.0})
    rec = batch_job(other)
    assert [r["reused"] for r in rec["episodes"]] == [False, False]


def test_batch_granularity_plans_fewer_jobs_and_single_episodes_stay_targets(tmp_path):
    cfg = yaml.safe_load(yaml.safe_dump(TEST_CONFIG))
    cfg["swap"].update(seeds=[0, 1, 2, 3], per_job=3)
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    out = run_snakemake(tmp_path, "-n", "results/datasets/swap")
    text = out.stdout + out.stderr
    assert "augment_batch" in text and "results/augmented/t000/batch_1.json" in text
    assert "rule augment:" not in text and "localrule augment:" not in text
    out = run_snakemake(tmp_path, "-n", "results/augmented/t000/rs_can/2")
    text = out.stdout + out.stderr
    assert "augment:" in text and "augment_batch" not in text


def test_dag_benchmark_config_is_the_workflows_shape(tmp_path):
    import sys

    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "benchmarks"))
    from bench_dag import dry_run, synthetic_config

    jobs_seed, _, _ = dry_run(synthetic_config(4, 3, 2, 1))
    jobs_ep, _, peak = dry_run(synthetic_config(4, 3, 2, 6))
    # objects (3 targets + 4 episode objects, of which some shared), library, 3 stages per episode, the dataset,
    # all; then 24 swap jobs and the parts of their 24 folders, or 4 batch jobs and the parts of their 4 manifests
    per_part = load_schema()["properties"]["dataset_parts"]["properties"]["per_job"]["default"]
    parts = lambda n: -(-n // per_part)  # noqa: E731
    assert jobs_seed - jobs_ep == (24 - 4) + (parts(24) - parts(4)) and peak > 0


def test_batch_resume_recomputes_an_episode_whose_inputs_changed(workflow_run, tmp_path):
    """A folder is kept only if it was made from the same episode, poses, plates and target (by content)."""
    import shutil

    import trimesh

    wd = workflow_run["dir"] / "results"
    params = SwapParams.from_dict(
        {k: v for k, v in TEST_CONFIG["swap"].items() if k not in ("targets", "seeds", "per_job")}
    )
    ep = wd / "episodes" / "t000"
    poses, plates, objects = tmp_path / "poses", tmp_path / "plates", tmp_path / "obj"
    shutil.copytree(wd / "poses" / "t000", poses)
    shutil.copytree(wd / "plates" / "t000", plates)
    shutil.copytree(wd / "objects" / "rs_can", objects / "rs_can")
    out, manifest = tmp_path / "aug", tmp_path / "batch_0.json"

    def run():
        rec = augment_batch(ep, poses, plates, objects, [("rs_can", 0)], params, out, manifest)
        return rec["episodes"][0]["reused"]

    def rewrite(path, change=None):
        arrays = dict(np.load(path))
        if change:
            change(arrays)
        with open(path, "wb") as f:
            np.savez(f, **arrays)

    def higher(a):
        a["T_world_obj_kinematic"][:, 2, 3] += 0.001

    def flip_a_bit(a):
        a["rgb"][0, 0, 0, 0] ^= 1

    assert not run()
    # the same contents written again (new mtimes): kept
    rewrite(poses / "poses.npz")
    assert run()
    # poses 1 mm higher: recomputed, then kept
    rewrite(poses / "poses.npz", higher)
    assert not run() and run()
    # one plate pixel changed: recomputed
    rewrite(plates / "left.npz", flip_a_bit)
    assert not run()
    # the target's mesh 1% larger: recomputed
    mesh = trimesh.load(objects / "rs_can" / "mesh.glb", force="mesh", process=False)
    mesh.apply_scale(1.01)
    mesh.export(objects / "rs_can" / "mesh.glb")
    assert not run() and run()
