"""Crash recovery: kill -9 one running job, then the whole scheduler at a random point; every output left behind is
valid, a rerun recomputes no finished job, and the final results (the test preset's trained policies and what they
need) equal an uninterrupted run's."""

from __future__ import annotations

import json
import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.conftest import REPO, TEST_CONFIG, run_snakemake, write_config

pytestmark = pytest.mark.slow


# The trained policies of the test preset and everything they need (objects, episode, plates, swaps, datasets, the
# base policy's rollouts and the checkpoint hard_objects): the baselines, quality, the other rollouts and the report
# are more jobs of the same kinds.
TARGETS = ["results/policies/swap/0", "results/policies/hard_ft/0"]


def _start(workdir: Path, log: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"), "--directory", str(workdir),
           "--cores", "2", "--rerun-incomplete", *TARGETS]  # fmt: skip
    return subprocess.Popen(cmd, stdout=log.open("w"), stderr=subprocess.STDOUT, start_new_session=True)


def _session_procs(sid: int, needle: str) -> list[int]:
    """Processes of session ``sid`` whose command line contains ``needle``."""
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            if (
                os.getsid(int(d.name)) == sid
                and needle in (d / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            ):
                pids.append(int(d.name))
        except (OSError, ProcessLookupError):
            continue
    return pids


def _wait(cond, proc: subprocess.Popen, timeout: float, what: str):
    t0 = time.time()
    while time.time() - t0 < timeout:
        v = cond()
        if v:
            return v
        if proc.poll() is not None:
            raise AssertionError(f"snakemake ended ({proc.returncode}) before {what}")
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


JOB = re.compile(
    r"^(?:local)?(?:rule|checkpoint) \w+:\n(?:    .*\n)*?    output: (.*)\n(?:    .*\n)*?    jobid: (\d+)$", re.M
)


def finished_outputs(log_text: str) -> set[str]:
    """Outputs of the jobs Snakemake's log reports finished."""
    outputs = {jid: [o.strip() for o in out.split(",")] for out, jid in JOB.findall(log_text)}
    done = re.findall(r"^Finished jobid: (\d+)", log_text, re.M)
    return {o for jid in done for o in outputs.get(jid, [])}


def check_outputs_valid(results: Path) -> int:
    """Load every output that exists with the loader its consumers use; returns how many were checked."""
    from pose6daug.core.contract import load_episode
    from pose6daug.learn.policies.gr00t_flow.modeling_gr00t_flow import Gr00tFlowPolicy
    from pose6daug.objects import load_object

    n = 0
    for d in sorted((results / "objects").glob("[!.]*/")):
        load_object(d)
        n += 1
    for pattern in ("episodes/[!.]*/", "augmented/*/*/[!.]*/", "baselines/edit2d/*/*/[!.]*/"):
        for d in sorted(results.glob(pattern)):
            load_episode(d)
            n += 1
    for p in sorted(results.rglob("*.json")):
        if "/." not in str(p):
            json.loads(p.read_text())
            n += 1
    for p in sorted((results / "rollouts").rglob("[!.]*.parquet")) if (results / "rollouts").exists() else []:
        pd.read_parquet(p)
        n += 1
    for p in sorted((results / "policies").glob("*/*/checkpoint.pt")) if (results / "policies").exists() else []:
        Gr00tFlowPolicy.from_checkpoint(p)
        n += 1
    return n


def _mtimes(results: Path, paths: set[str]) -> dict[str, int]:
    out = {}
    for p in paths:
        f = results.parent / p
        if f.exists():
            out[p] = max(
                [f.stat().st_mtime_ns] + [g.stat().st_mtime_ns for g in f.rglob("*")]
                if f.is_dir()
                else [f.stat().st_mtime_ns]
            )
    return out


def test_kill_9_a_job_then_the_scheduler_and_rerun(workflow_run, tmp_path):
    wd = tmp_path / "w"
    write_config(wd, TEST_CONFIG)
    results = wd / "results"

    # 1. kill -9 the base policy's training job while it runs: Snakemake stops with an error, nothing half-written
    proc = _start(wd, tmp_path / "run1.log")
    base = "--out results/policies/base/0"  # its shell and its Python process: both die, as on a failing node
    pids = _wait(
        lambda: set(_session_procs(proc.pid, "pose6daug.learn.train")) & set(_session_procs(proc.pid, base)),
        proc,
        900,
        "the base policy's training job",
    )
    for pid in pids:
        os.kill(pid, signal.SIGKILL)
    assert proc.wait(timeout=600) != 0
    assert not (results / "policies" / "base" / "0").exists()
    check_outputs_valid(results)

    # 2. rerun; kill -9 the scheduler and its jobs at a random point (after k more finished jobs)
    k = random.Random(os.environ.get("POSE6DAUG_FAULT_SEED", "0")).randint(2, 6)
    log2 = tmp_path / "run2.log"
    proc = _start(wd, log2)
    _wait(
        lambda: len(re.findall(r"^Finished jobid", log2.read_text(), re.M)) >= k, proc, 900, f"{k} finished jobs"
    )
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    assert check_outputs_valid(results) > 0
    done = finished_outputs((tmp_path / "run1.log").read_text()) | finished_outputs(log2.read_text())
    stamps = _mtimes(results, done)
    assert stamps, "no finished outputs recorded"

    # 3. rerun to the end (the killed scheduler left its lock: --unlock, as Snakemake says): finished jobs are not
    # recomputed, results equal the uninterrupted run's
    run_snakemake(wd, "--unlock")
    run_snakemake(wd, "--rerun-incomplete", *TARGETS)
    assert _mtimes(results, set(stamps)) == stamps
    ref = workflow_run["dir"] / "results"
    for rel in ("augmented/t000/rs_can/0/frames/left.npz", "plates/t000/wrist.npz"):
        with np.load(ref / rel) as a, np.load(results / rel) as b:
            for key in a.files:
                np.testing.assert_array_equal(a[key], b[key], err_msg=f"{rel}:{key}")
    for rel in ("datasets/swap/data/chunk-000/file-000.parquet",):
        pd.testing.assert_frame_equal(pd.read_parquet(ref / rel), pd.read_parquet(results / rel))
    from pose6daug.learn.policies.gr00t_flow.modeling_gr00t_flow import Gr00tFlowPolicy

    for pol in ("base", "swap", "hard_ft"):
        _, a = Gr00tFlowPolicy.from_checkpoint(ref / "policies" / pol / "0" / "checkpoint.pt")
        _, b = Gr00tFlowPolicy.from_checkpoint(results / "policies" / pol / "0" / "checkpoint.pt")
        for name, t in a["state_dict"].items():
            assert (t == b["state_dict"][name]).all(), f"{pol}: {name}"
    cols = ["object_id", "success", "steps", "final_object_xyz"]
    rollouts = sorted((ref / "rollouts" / "base").rglob("*.parquet"))
    assert rollouts and sorted((results / "rollouts").rglob("*.parquet")) == [
        results / p.relative_to(ref) for p in rollouts
    ]
    for p in rollouts:
        got = pd.read_parquet(results / p.relative_to(ref))[cols]
        pd.testing.assert_frame_equal(pd.read_parquet(p)[cols], got)
    assert (ref / "hard" / "targets.json").read_text() == (results / "hard" / "targets.json").read_text()
