"""The tables and the failure-driven choice read exactly the rollout files of the current config.

A rollout table left in ``results/rollouts`` by an earlier config (another object, training seed, rollout seed or
policy) must change nothing: the rules ``hard_objects`` and ``report`` declare exactly
``pose6daug.plan.jobs.rollout_outputs`` as inputs, and the commands they run read those files and no other.  The
commands are taken from a Snakemake dry run of the test preset and run as Snakemake would run them, on hand-made
rollout tables (no policy is trained)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from pose6daug.plan import jobs, paths, selection
from pose6daug.plan.config import workflow_config
from tests.conftest import REPO, TEST_CONFIG, run_snakemake, write_config
from tests.test_metrics import write_rollout

PRESETS = REPO / "workflow" / "presets"

# Outcomes per (policy, object) of the test preset's rollout files (1 training seed, 1 rollout seed); rs_can is
# unseen by the base policy (hard whatever its rate), box_0 is hard at 25% and would not be at the stale seed's 100%.
OUTCOMES = {
    ("base", "box_0"): [1, 0, 0, 0],
    ("base", "rs_can"): [1, 1, 0],
    ("swap", "box_0"): [1, 1, 0, 0],
    ("swap", "rs_can"): [1, 1, 1],
    ("hard_ft", "box_0"): [1, 1, 1, 0],
    ("hard_ft", "rs_can"): [0, 1, 1],
    ("expert", "box_0"): [1, 1],
    ("expert", "rs_can"): [1, 0],
}
STALE = {
    "results/rollouts/base/1/box_0/0.parquet": [1, 1, 1, 1],  # a training seed no longer configured
    "results/rollouts/base/0/rs_can/5.parquet": [0, 0, 0, 0, 0, 0],  # a rollout seed no longer configured
    "results/rollouts/base/0/jar_9/0.parquet": [1, 1],  # an object no longer in the pool
    "results/rollouts/swap/0/box_0/3.parquet": [0, 0, 0, 0],
    "results/rollouts/old/0/box_0/0.parquet": [1, 1, 1, 1],  # a policy no longer configured
}
OUTPUTS = [
    "results/hard/targets.json",
    "results/report/policies.md",
    "results/report/table1_failure_episodes.csv",
    "results/report/table2_hard_objects.csv",
    "results/report/appendix_all_episodes.csv",
    "results/report/progress_all_episodes.csv",
]


def make_workdir(wd: Path, stale: bool) -> dict:
    write_config(wd, TEST_CONFIG)
    cfg = workflow_config({}, wd, PRESETS)
    files = jobs.rollout_outputs(cfg)
    assert sorted((Path(f).parts[2], Path(f).parts[4]) for f in files) == sorted(OUTCOMES)
    for f in files:
        write_rollout(wd / f, OUTCOMES[Path(f).parts[2], Path(f).parts[4]])
    if stale:
        for f, outcomes in STALE.items():
            write_rollout(wd / f, outcomes, seed=int(Path(f).stem))
    for f in selection.pairing_compat_outputs(cfg):  # every pool object fits every episode's grasp
        (wd / f).parent.mkdir(parents=True, exist_ok=True)
        (wd / f).write_text(
            json.dumps({"episode": Path(f).stem, "fitting": jobs.eval_objects(cfg), "targets": {}})
        )
    return cfg


def planned_jobs(wd: Path) -> dict[str, dict]:
    """Rule -> {input: [...], shell: str} of the report's jobs in a dry run."""
    out = run_snakemake(wd, "-n", "-p", "results/report/policies.md").stdout
    found = {}
    for block in out.split("\n\n"):
        head = re.search(r"^(?:local)?(?:rule|checkpoint) (hard_objects|report):$", block, re.M)
        if head:
            inputs = re.search(r"^    input: (.*)$", block, re.M).group(1).split(", ")
            shell = re.search(r"^Shell command: (.*)$", block, re.M).group(1)
            found[head.group(1)] = {"input": inputs, "shell": shell}
    assert set(found) == {"hard_objects", "report"}, out[-3000:]
    return found


def run_like_snakemake(wd: Path, shell: str) -> None:
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    prefix = "set -euo pipefail; mkdir -p results/logs results/hard results/report; "
    proc = subprocess.run(["bash", "-c", prefix + shell], cwd=wd, env=env, capture_output=True, text=True)
    logs = "\n".join(p.read_text()[-2000:] for p in (wd / "results" / "logs").glob("*.log"))
    assert proc.returncode == 0, f"{shell[:300]}\n{proc.stderr[-2000:]}\n{logs}"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The report's two jobs planned and run on the configured rollout files, with and without stale ones."""
    out = {}
    for stale in (False, True):
        wd = tmp_path_factory.mktemp("stale" if stale else "clean")
        cfg = make_workdir(wd, stale)
        planned = planned_jobs(wd)
        run_like_snakemake(wd, planned["hard_objects"]["shell"])
        run_like_snakemake(wd, planned["report"]["shell"])
        out[stale] = {"dir": wd, "cfg": cfg, "planned": planned}
    return out


@pytest.mark.parametrize("stale", [False, True])
def test_the_rules_declare_exactly_the_configured_rollouts(runs, stale):
    cfg, planned = runs[stale]["cfg"], runs[stale]["planned"]
    assert sorted(planned["hard_objects"]["input"]) == sorted(
        jobs.rollout_outputs(cfg, ["base"]) + selection.pairing_compat_outputs(cfg)
    )
    assert sorted(planned["report"]["input"]) == sorted(jobs.rollout_outputs(cfg) + [paths.HARD_TARGETS])


@pytest.mark.parametrize("output", OUTPUTS)
def test_stale_rollouts_change_nothing(runs, output):
    clean, stale = (runs[s]["dir"] / output for s in (False, True))
    assert stale.read_text() == clean.read_text()


def test_the_tables_are_those_of_the_configured_rollouts(runs):
    wd = runs[True]["dir"] / "results"
    info = json.loads((wd / "hard" / "targets.json").read_text())
    assert info["policy"] == "base" and info["hard"] == ["box_0", "rs_can"]
    assert info["objects"]["box_0"]["success"] == 0.25 and info["objects"]["box_0"]["rollouts"] == 4
    assert info["objects"]["rs_can"]["reasons"] == ["never seen in training"]
    appendix = pd.read_csv(wd / "report" / "appendix_all_episodes.csv").set_index("policy")
    assert set(appendix.index) == {"base", "swap", "hard_ft", "expert"}
    assert appendix.loc["expert", "id_mean"] == pytest.approx((1.0 + 0.5) / 2)
    t1 = pd.read_csv(wd / "report" / "table1_failure_episodes.csv").set_index("policy")
    assert "expert" not in t1.index  # trained on nothing: no row in the tables about training data
    assert appendix.loc["base", "rollouts"] == 7
    assert appendix.loc["base", "id_mean"] == pytest.approx((0.25 + 2 / 3) / 2)
    t1 = pd.read_csv(wd / "report" / "table1_failure_episodes.csv").set_index("policy")
    assert t1.loc["base", "failure_episodes"] == 4  # box_0 rollouts 1-3, rs_can rollout 2
    assert t1.loc["swap", "failure_success_mean"] == pytest.approx(2 / 4)  # box_0 rollout 1, rs_can rollout 2
    t2 = pd.read_csv(wd / "report" / "table2_hard_objects.csv").set_index("object_id")
    assert list(t2.index) == ["box_0", "rs_can", "all hard objects"]
    assert t2.loc["box_0", "recovery_hard_ft_mean"] == pytest.approx(0.75 - 0.25)


def test_the_scripts_read_only_what_they_are_given(tmp_path, monkeypatch):
    from io import StringIO

    from pose6daug.report import __main__ as report
    from pose6daug.report import hard_objects

    root = tmp_path / "results" / "rollouts"
    base = [write_rollout(root / "base" / "0" / o / "0.parquet", [1, 0]) for o in ("a", "b")]
    other = write_rollout(root / "other" / "0" / "a" / "0.parquet", [1, 1])
    meta = json.dumps({"base": {"dataset": "original", "sources": ["original"], "init": None}})
    args = ["--base", "base", "--policies", meta, "--out-dir", str(tmp_path / "report")]
    with pytest.raises(ValueError, match=r"policies \['other'\] that --policies does not list"):
        report.main(["--rollouts", *map(str, base + [other]), *args])
    with pytest.raises(FileNotFoundError, match="rollout tables missing.*nope.parquet"):
        report.main(["--rollouts", str(base[0]), str(root / "base" / "0" / "c" / "nope.parquet"), *args])
    # '-' reads the list from stdin, one path per line (how the rules pass thousands of files)
    monkeypatch.setattr("sys.stdin", StringIO("\n".join(map(str, base)) + "\n"))
    assert report.main(["--rollouts", "-", *args]) == 0
    assert pd.read_csv(tmp_path / "report" / "appendix_all_episodes.csv")["rollouts"].tolist() == [4]
    hard = ["--threshold", "0.3", "--seen", "[]", "--categories", '{"a": "x", "b": "x"}']
    hard += ["--episodes", '{"e": "x"}', "--out", str(tmp_path / "targets.json")]
    with pytest.raises(ValueError, match="several policies"):
        hard_objects.main(["--rollouts", *map(str, base + [other]), "--pool", '["a", "b"]', *hard])
    with pytest.raises(ValueError, match=r"objects \['b'\] that are not in --pool"):
        hard_objects.main(["--rollouts", *map(str, base), "--pool", '["a"]', *hard])
    with pytest.raises(FileNotFoundError, match=r"no rollouts of pool objects \['c'\]"):
        hard_objects.main(["--rollouts", *map(str, base), "--pool", '["a", "b", "c"]', *hard])
