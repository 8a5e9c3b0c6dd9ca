"""Every method is charged for its whole per-episode job, writing included: ``job.json``, the last file of its
output folder, records the CPU seconds from the start of the episode's work to just before it is written.

The accounting is checked on a clock the test controls (``time.process_time`` made to advance only when a frame
file is written or the simulator executes), so the figure must equal exactly what happened between the start and
``job.json``, on any machine however busy.  What the real clocks leave out (process start, imports, closing the
simulator after ``job.json``) is measured by ``benchmarks/bench_job_cost.py``, which prints it."""

import json
import time

import pytest

pytestmark = pytest.mark.slow


@pytest.fixture
def clock(monkeypatch):
    """``time.process_time`` as a counter: +1 for every frame file written (``contract.save_npz``), +10 for every
    execution of MimicGen-style segments in the simulator; nothing else moves it."""
    import pose6daug.baselines.mimicgen as mimicgen
    import pose6daug.core.contract as contract

    ticks = {"t": 0.0, "frames": 0}
    monkeypatch.setattr(time, "process_time", lambda: ticks["t"])
    save, execute = contract.save_npz, mimicgen.execute

    def counted_save(*a, **k):
        ticks["t"] += 1.0
        ticks["frames"] += 1
        return save(*a, **k)

    def counted_execute(*a, **k):
        ticks["t"] += 10.0
        return execute(*a, **k)

    monkeypatch.setattr(contract, "save_npz", counted_save)
    monkeypatch.setattr(mimicgen, "execute", counted_execute)
    return ticks


def _check_job(folder, method: str, valid: bool, charged: float) -> dict:
    job = json.loads((folder / "job.json").read_text())
    assert job["method"] == method and job["valid"] is valid and isinstance(job["reasons"], list), job
    assert bool(job["reasons"]) is not valid, job
    assert job["cpu_seconds"] == charged, (job, charged)
    # job.json is the last file written.
    others = [p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file() and p.name != "job.json"]
    assert (folder / "job.json").stat().st_mtime_ns >= max(others)
    return job


def test_swap_and_2d_edit_are_charged_for_writing(workflow_run, tmp_path, clock):
    from pose6daug.baselines.edit2d import edit_episode
    from pose6daug.core.settings import SwapParams
    from pose6daug.swap.augment import augment_episode

    wd = workflow_run["dir"] / "results"
    inputs = (
        wd / "episodes" / "t000",
        wd / "poses" / "t000",
        wd / "plates" / "t000",
        wd / "objects" / "rs_can",
        0,
    )
    n_cams = len(json.loads((wd / "episodes" / "t000" / "meta.json").read_text())["cameras"])
    start = clock["t"]
    res = augment_episode(*inputs, SwapParams(), tmp_path / "swap")
    assert clock["frames"] >= n_cams  # one frame file per camera at least
    _check_job(tmp_path / "swap", "pose6daug", res["qc"]["pass"], clock["t"] - start)
    start = clock["t"]
    edit_episode(*inputs, SwapParams(), tmp_path / "edit2d")
    _check_job(tmp_path / "edit2d", "edit2d", True, clock["t"] - start)
    assert clock["t"] - start >= n_cams


def test_mimicgen_attempts_are_charged_alike_valid_or_not(workflow_run, tmp_path, clock, monkeypatch):
    import pose6daug.baselines.mimicgen as mimicgen
    from pose6daug.core.settings import MimicGenParams

    wd = workflow_run["dir"] / "results"
    inputs = (wd / "episodes" / "t000", wd / "poses" / "t000", wd / "objects" / "box_0", 0)
    identity = MimicGenParams(action_noise=0.0, rotation_deg=0.0, shift_m=0.0, flip_prob=0.0)
    start = clock["t"]
    rec = mimicgen.run_attempt(*inputs, identity, tmp_path / "valid")
    assert rec["valid"]
    job = _check_job(tmp_path / "valid", "mimicgen", True, clock["t"] - start)
    assert job["cpu_seconds"] >= 10 + 1  # the simulation and the frames
    # A failed attempt (a few steps, then given up) writes no frames, but its simulation is charged all the same.
    execute = mimicgen.execute
    monkeypatch.setattr(
        mimicgen, "execute", lambda env, seg, p, rng, horizon: (execute(env, seg, p, rng, 5)[0], False)
    )
    start = clock["t"]
    rec = mimicgen.run_attempt(*inputs, identity, tmp_path / "failed")
    assert not rec["valid"] and not (tmp_path / "failed" / "frames").exists()
    _check_job(tmp_path / "failed", "mimicgen", False, 10.0)
    assert clock["t"] - start == 10.0
