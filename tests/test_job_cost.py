"""Every method is charged for its whole per-episode job, writing included: ``job.json``, the last file of its
output folder, records the CPU seconds from the start of the episode's work to just before it is written."""

import json
import time

import pytest

pytestmark = pytest.mark.slow

BURN_S = 0.4  # extra CPU seconds per frame file written


def _burn(seconds: float) -> None:
    t0 = time.process_time()
    while time.process_time() - t0 < seconds:
        pass


@pytest.fixture
def slow_frame_writer(monkeypatch):
    """The frame writer of every episode folder, made to burn ``BURN_S`` of CPU per camera."""
    import pose6daug.core.contract as contract

    save = contract.save_npz

    def slow_save(*a, **k):
        _burn(BURN_S)
        return save(*a, **k)

    monkeypatch.setattr(contract, "save_npz", slow_save)


def _check_job(folder, method: str, valid: bool, call_cpu: float, frame_files: int) -> dict:
    job = json.loads((folder / "job.json").read_text())
    assert job["method"] == method and job["valid"] is valid and isinstance(job["reasons"], list), job
    assert bool(job["reasons"]) is not valid, job
    # The slow writing is charged, and so is nearly everything else the call spent (what is left out: closing the
    # simulator after job.json, a few tenths of a second on a busy machine).
    assert job["cpu_seconds"] >= frame_files * BURN_S, job
    assert call_cpu - job["cpu_seconds"] < 0.6 + 0.05 * call_cpu, (call_cpu, job)
    # job.json is the last file written.
    others = [p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file() and p.name != "job.json"]
    assert (folder / "job.json").stat().st_mtime_ns >= max(others)
    return job


def _cpu(f, *args):
    t0 = time.process_time()
    res = f(*args)
    return res, time.process_time() - t0


def test_swap_and_2d_edit_are_charged_for_writing(workflow_run, tmp_path, slow_frame_writer):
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
    res, cpu = _cpu(augment_episode, *inputs, SwapParams(), tmp_path / "swap")
    _check_job(tmp_path / "swap", "pose6daug", res["qc"]["pass"], cpu, n_cams)
    _, cpu = _cpu(edit_episode, *inputs, SwapParams(), tmp_path / "edit2d")
    _check_job(tmp_path / "edit2d", "edit2d", True, cpu, n_cams)


def test_mimicgen_attempts_are_charged_alike_valid_or_not(workflow_run, tmp_path, slow_frame_writer, monkeypatch):
    import pose6daug.baselines.mimicgen as mimicgen
    from pose6daug.core.settings import MimicGenParams

    wd = workflow_run["dir"] / "results"
    inputs = (wd / "episodes" / "t000", wd / "poses" / "t000", wd / "objects" / "box_0", 0)
    n_cams = len(json.loads((wd / "episodes" / "t000" / "meta.json").read_text())["cameras"])
    identity = MimicGenParams(action_noise=0.0, rotation_deg=0.0, shift_m=0.0, flip_prob=0.0)
    rec, cpu = _cpu(mimicgen.run_attempt, *inputs, identity, tmp_path / "valid")
    assert rec["valid"]
    _check_job(tmp_path / "valid", "mimicgen", True, cpu, n_cams)
    # A failed attempt (a few steps, then given up) writes no frames, but its job.json all the same.
    execute = mimicgen.execute
    monkeypatch.setattr(
        mimicgen, "execute", lambda env, seg, p, rng, horizon: (execute(env, seg, p, rng, 5)[0], False)
    )
    rec, cpu = _cpu(mimicgen.run_attempt, *inputs, identity, tmp_path / "failed")
    assert not rec["valid"] and not (tmp_path / "failed" / "frames").exists()
    _check_job(tmp_path / "failed", "mimicgen", False, cpu, 0)
