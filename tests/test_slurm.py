"""The test preset's base policy and swap submitted to a real single-node Slurm on localhost through the workflow's
SLURM profile; its outputs equal a local run's.

The test starts munged, slurmctld and slurmd itself with a minimal ``/etc/slurm/slurm.conf`` (the executor plugin
clears ``SLURM_*`` variables, so the configuration must be at Slurm's default path) and afterwards stops them and
removes what it wrote.  It never touches a Slurm it did not start: with an existing slurm.conf or running Slurm
daemons, without root, or without Debian's slurm-wlm and munge, it is skipped and says why.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.conftest import REPO

pytestmark = pytest.mark.slow

SLURM_CONF = Path("/etc/slurm/slurm.conf")
MUNGE_RUN = Path("/run/munge")


def _running(name: str) -> bool:
    return subprocess.run(["pgrep", "-x", name], capture_output=True).returncode == 0


def why_not() -> str | None:
    """The reason a local Slurm cannot be started here, or None."""
    if os.geteuid() != 0:
        return "needs root to start munged, slurmctld and slurmd"
    for b in ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scancel"):
        if shutil.which(b) is None:
            return f"{b} not found (apt-get install slurm-wlm munge)"
    if SLURM_CONF.exists():
        return f"{SLURM_CONF} exists: a Slurm this test did not set up"
    for d in ("slurmctld", "slurmd"):
        if _running(d):
            return f"{d} is already running"
    if not Path("/etc/munge/munge.key").exists():
        return "no /etc/munge/munge.key (the munge package creates it)"
    return None


def slurm_conf(host: str, state: Path) -> str:
    mem_mb = int(open("/proc/meminfo").read().split()[1]) // 1024 - 2048
    return f"""ClusterName=pose6daug-test
SlurmctldHost={host}(127.0.0.1)
AuthType=auth/munge
SlurmUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
MinJobAge=3600
StateSaveLocation={state}/ctld
SlurmdSpoolDir={state}/spool
SlurmctldPidFile={state}/slurmctld.pid
SlurmdPidFile={state}/slurmd.pid
SlurmctldLogFile={state}/slurmctld.log
SlurmdLogFile={state}/slurmd.log
NodeName={host} NodeAddr=127.0.0.1 CPUs={os.cpu_count()} RealMemory={mem_mb} State=UNKNOWN
PartitionName=main Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


@pytest.fixture
def local_slurm(tmp_path_factory):
    reason = why_not()
    if reason:
        print(f"SKIPPED test_slurm: {reason}", file=sys.stderr)
        pytest.skip(reason)
    state = tmp_path_factory.mktemp("slurm")
    (state / "ctld").mkdir()
    (state / "spool").mkdir()
    host = socket.gethostname()
    made_run = not MUNGE_RUN.exists()
    made_etc = not SLURM_CONF.parent.exists()
    procs = {}
    try:
        if made_run:
            MUNGE_RUN.mkdir(parents=True)
            shutil.chown(MUNGE_RUN, "munge", "munge")
        SLURM_CONF.parent.mkdir(parents=True, exist_ok=True)
        SLURM_CONF.write_text(slurm_conf(host, state))
        if not _running("munged"):
            subprocess.run(["runuser", "-u", "munge", "--", "munged", "--force"], check=True)
            procs["munged"] = True
        subprocess.run(["slurmctld", "-c"], check=True)
        subprocess.run(["slurmd"], check=True)
        procs["slurm"] = True
        t0 = time.time()
        while time.time() - t0 < 60:  # the node must register and become idle
            out = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True).stdout
            if out.strip() == "idle":
                break
            time.sleep(1)
        else:
            raise RuntimeError(
                f"slurm node did not come up: {out!r}\n{(state / 'slurmctld.log').read_text()[-2000:]}"
            )
        yield state
    finally:
        subprocess.run(["scancel", "--full", "-u", "root"], capture_output=True)
        for pidfile in ("slurmd.pid", "slurmctld.pid"):
            p = state / pidfile
            if p.exists():
                subprocess.run(["kill", p.read_text().strip()], capture_output=True)
        t0 = time.time()
        while (_running("slurmd") or _running("slurmctld")) and time.time() - t0 < 30:
            time.sleep(0.5)
        if procs.get("munged"):
            subprocess.run(["pkill", "-x", "munged"], capture_output=True)
        SLURM_CONF.unlink(missing_ok=True)
        if made_etc:
            shutil.rmtree(SLURM_CONF.parent, ignore_errors=True)
        if made_run:
            shutil.rmtree(MUNGE_RUN, ignore_errors=True)


def failed_logs(wd: Path, state: Path) -> str:
    """The rule and Slurm logs that mention an error, and the Slurm daemons' log tails: what a failure needs."""
    parts = []
    for log in sorted((wd / "results" / "logs").rglob("*.log")) + sorted(
        (wd / ".snakemake" / "slurm_logs").rglob("*.log")
    ):
        text = log.read_text(errors="replace")
        if any(w in text for w in ("Error", "Traceback", "error:", "Killed", "CANCELLED")):
            parts.append(f"\n--- {log.relative_to(wd)}\n{text[-4000:]}")
    for name in ("slurmctld.log", "slurmd.log"):
        if (state / name).exists():
            parts.append(f"\n--- {name}\n{(state / name).read_text(errors='replace')[-3000:]}")
    return "".join(parts)


# The base policy of the test preset and a swap: objects (a group job), episode, poses, plates, the swap (a group
# job), a dataset part, a dataset and a training, each through sbatch.  The rollouts, the checkpoint and what
# follows it are more jobs of the same executor, left to the local run: on this Slurm every job costs about 35 s
# (the plugin's status checks at 2, 14, 36 s after a submission, and Snakemake's start in the job).
TARGETS = ["results/policies/base/0", "results/augmented/t000/rs_can/0"]


def test_test_preset_through_slurm_equals_the_local_run(workflow_run, local_slurm, tmp_path):
    wd = tmp_path / "w"
    wd.mkdir()
    cmd = [sys.executable, "-m", "snakemake", "--snakefile", str(REPO / "Snakefile"), "--directory", str(wd),
           "--workflow-profile", str(REPO / "workflow" / "profiles" / "slurm"), "--config", "preset=test",
           "--slurm-no-account", "--slurm-status-command", "squeue", "--slurm-init-seconds-before-status-checks", "2",
           "--jobs", "4", "--cores", "2", "--latency-wait", "5", *TARGETS]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=1500)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-5000:] + failed_logs(wd, local_slurm)
    text = proc.stdout + proc.stderr
    assert "Job " in text and "has been submitted with SLURM jobid" in text  # really went through sbatch
    ref, got = workflow_run["dir"] / "results", wd / "results"
    for rel in (
        "augmented/t000/rs_can/0/frames/wrist.npz",
        "plates/t000/left.npz",
        "episodes/t000/frames/left.npz",
    ):
        with np.load(ref / rel) as a, np.load(got / rel) as b:
            for key in a.files:
                np.testing.assert_array_equal(a[key], b[key], err_msg=f"{rel}:{key}")
    from pose6daug.learn.policies.gr00t_flow.modeling_gr00t_flow import Gr00tFlowPolicy

    _, a = Gr00tFlowPolicy.from_checkpoint(ref / "policies" / "base" / "0" / "checkpoint.pt")
    _, b = Gr00tFlowPolicy.from_checkpoint(got / "policies" / "base" / "0" / "checkpoint.pt")
    assert all((t == b["state_dict"][k]).all() for k, t in a["state_dict"].items())
    data = "datasets/original/data/chunk-000/file-000.parquet"  # what the training read
    pd.testing.assert_frame_equal(pd.read_parquet(ref / data), pd.read_parquet(got / data))
