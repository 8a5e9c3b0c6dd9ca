"""Every rule of the workflow, as Snakemake parses it, declares what DESIGN.md asks of a rule (log, benchmark,
threads, resources with ``mem_mb`` and ``runtime``, conda), and quotes every parameter it puts on a command line
(``{params.x:q}``)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.conftest import REPO, TEST_CONFIG, run_snakemake, write_config
from tests.workflow_rules import NO_JOB, job_rules, workflow_rules

REQUIRED = ("log", "benchmark", "threads", "resources", "conda")


def _where(rule: str) -> str:
    return f"{Path(workflow_rules()[rule]['snakefile']).relative_to(REPO)}: rule {rule}"


def test_the_api_sees_the_rules_the_command_line_lists(tmp_path):
    """The rules read through Snakemake's API are those ``snakemake --list-rules`` lists."""
    write_config(tmp_path, TEST_CONFIG)
    out = run_snakemake(tmp_path, "--list-rules").stdout
    listed = {line.split()[0] for line in out.splitlines() if line and not line[0].isspace()}
    assert set(workflow_rules()) == listed


def test_the_rules_without_a_job_run_nothing():
    """The rules left out of the checks below (``NO_JOB``) exist and run no command, so they have nothing to log,
    benchmark or install."""
    for rule, why in NO_JOB.items():
        r = workflow_rules()[rule]
        assert not r["runs"] and r["shell"] is None and r["conda"] is None, f"rule {rule} ({why}) runs a job"


@pytest.mark.parametrize("rule", sorted(job_rules()))
def test_every_rule_declares_log_benchmark_threads_resources_and_conda(rule):
    """Each directive is declared, the benchmark goes to ``results/benchmarks/{rule}/...``, the resources hold
    ``mem_mb`` and ``runtime``, and the conda env is a file of ``envs/``."""
    r = workflow_rules()[rule]
    missing = [k for k in REQUIRED if r[k] in (None, [])]
    assert not missing, f"{_where(rule)} declares no {', '.join(missing)}"
    assert re.fullmatch(rf"results/benchmarks/{rule}(/.*)?\.tsv", r["benchmark"]), (
        f"{_where(rule)}: {r['benchmark']}"
    )
    for key in ("mem_mb", "runtime"):
        assert key in r["resources"], f"{_where(rule)} has no resource {key}"
    assert re.fullmatch(r"\.\./envs/[\w.-]+\.ya?ml", r["conda"]), f"{_where(rule)}: conda {r['conda']}"
    assert Path(r["conda_file"]).parent == REPO / "envs" and Path(r["conda_file"]).is_file(), r["conda_file"]


def test_training_declares_a_gpu_resource():
    """The training rule asks for a GPU resource (0 by default), so a cluster profile can set it."""
    assert "gpu" in workflow_rules()["train"]["resources"]


@pytest.mark.parametrize("rule", sorted(r for r, d in job_rules().items() if d["shell"]))
def test_every_parameter_on_a_command_line_is_quoted(rule):
    """Every ``{params.x}`` of a shell command is formatted with ``:q``, so a value with spaces or quotes stays
    one word."""
    fields = re.findall(r"\{(params\.\w+)(:[^}]*)?\}", workflow_rules()[rule]["shell"])
    unquoted = [f for f, spec in fields if not spec.endswith("q")]
    assert not unquoted, f"{_where(rule)} puts {unquoted} on its command line unquoted (use {{x:q}})"
