"""Shared fixtures: small real configurations, run through the real workflow and simulator."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import pose6daug  # noqa: F401  (chooses MUJOCO_GL before anything imports mujoco)

REPO = Path(__file__).resolve().parent.parent
SNAKEMAKE = [sys.executable, "-m", "snakemake"]

# The 'test' preset: two objects and one episode through the whole loop, in a few minutes.
TEST_CONFIG = yaml.safe_load((REPO / "workflow" / "presets" / "test.yaml").read_text())


def run_snakemake(workdir: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    cmd = SNAKEMAKE + ["--snakefile", str(REPO / "Snakefile"), "--directory", str(workdir), "--cores", "2", *args]
    proc = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ))
    if check and proc.returncode != 0:
        raise AssertionError(
            f"{' '.join(cmd)} failed ({proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
        )
    return proc


def write_config(workdir: Path, config: dict) -> Path:
    workdir.mkdir(parents=True, exist_ok=True)
    path = workdir / "config.yaml"
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


@pytest.fixture(scope="session")
def workflow_run(tmp_path_factory, worker_id):
    """The test config run end to end through Snakemake: returns the working directory.  Under pytest-xdist
    (``make test`` runs two workers) the first worker to ask runs it, in the folder all workers share, and the others
    wait for it and read it; no test writes into it (they copy it)."""
    from filelock import FileLock

    shared = tmp_path_factory.getbasetemp() if worker_id == "master" else tmp_path_factory.getbasetemp().parent
    workdir, done = shared / "workflow_run", shared / "workflow_run.json"
    with FileLock(shared / "workflow_run.lock"):
        if not done.exists():
            write_config(workdir, TEST_CONFIG)
            dry = run_snakemake(workdir, "-n")
            run_snakemake(workdir)
            done.write_text(json.dumps({"dry_run": dry.stdout + dry.stderr}))
    return {"dir": workdir, "dry_run": json.loads(done.read_text())["dry_run"]}


@pytest.fixture(scope="session")
def object_dir(tmp_path_factory):
    """One library entry (a procedural box) built into a temporary folder."""
    from pose6daug.objects.library import build_object, library_specs
    from pose6daug.plan.config import validate_config

    cfg = validate_config({"objects": TEST_CONFIG["objects"]})
    spec = library_specs(cfg["objects"])["box_0"]
    out = tmp_path_factory.mktemp("objects") / "box_0"
    build_object(spec, out)
    return out


@pytest.fixture(scope="session")
def expert_rollout(object_dir):
    """A full scripted-expert rollout (no rendering): the environment and its per-frame table."""
    from pose6daug.sim.episode import simulate
    from pose6daug.sim.expert import ScriptedExpert
    from pose6daug.sim.scene import make_env

    env = make_env(object_dir, seed=5)
    env.reset()
    expert = ScriptedExpert()
    expert.reset(env)
    traj, success = simulate(env, expert, horizon=600)
    assert success, "the scripted expert failed on the test object"
    return env, traj


@pytest.fixture(scope="session")
def identity_swap(workflow_run, tmp_path_factory):
    """The test episode swapped with its own object, unperturbed: (result, augmented, source, results dir)."""
    from pose6daug.core.contract import load_episode
    from pose6daug.core.settings import SwapParams
    from pose6daug.swap.augment import augment_episode

    wd = workflow_run["dir"] / "results"
    out = tmp_path_factory.mktemp("identity") / "aug"
    params = SwapParams(pose_source="sim", rotation_deg=0.0, shift_m=0.0, flip_prob=0.0, rescale=False)
    res = augment_episode(
        wd / "episodes" / "t000",
        wd / "poses" / "t000",
        wd / "plates" / "t000",
        wd / "objects" / "box_0",
        0,
        params,
        out,
    )
    return res, load_episode(out), load_episode(wd / "episodes" / "t000"), wd


def copy_tree(src: Path, dst: Path) -> None:
    shutil.copytree(src, dst, dirs_exist_ok=True)


# Files that take minutes, longest first (from `pytest --durations`): under pytest-xdist (`make test`) each goes to
# a worker as soon as one is free, so they run beside the short ones instead of leaving one worker alone at the end
# (test_slurm mostly waits on the scheduler it starts).
LONG_FIRST = ("test_augment.py", "test_import.py", "test_slurm.py", "test_faults.py", "test_scale.py")


def pytest_collection_modifyitems(config, items):
    rank = {name: i for i, name in enumerate(LONG_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))  # stable: every file keeps its own order
