"""The workflow's rules as Snakemake itself reads them: its API loads the Snakefile (``include:`` files, ``use rule``
inheritance, ``checkpoint`` and all) and each rule's directives are read from the parsed rule, as declared.

Loading a workflow changes the working directory and sets up Snakemake's logging, so it happens in a child
process (``python -m tests.workflow_rules WORKDIR OUT``) that writes one JSON record per rule."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from functools import cache
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

# Rules that run no program of their own, and so have no log, benchmark, resources or environment to declare.
NO_JOB = {
    "all": "the default target: it lists the workflow's final outputs as its input and runs nothing",
}


def _paths(io) -> list[str]:
    """The paths of a parsed ``log:`` directive (positional and named)."""
    return [str(p) for p in list(io.paths) + list(io.kwpaths.values())]


def describe(rule) -> dict:
    """One parsed rule: its directives as declared (``None`` where a directive is absent)."""
    info = rule.ruleinfo
    snakefile = Path(str(rule.snakefile))
    conda = info.conda_env
    return {
        "snakefile": str(snakefile.resolve()),
        "runs": not rule.norun,
        "shell": rule.shellcmd,
        "conda": conda if conda is None or isinstance(conda, str) else repr(conda),
        "conda_file": str((snakefile.parent / conda).resolve()) if isinstance(conda, str) else None,
        "threads": info.threads if info.threads is None or isinstance(info.threads, int) else repr(info.threads),
        "resources": None if info.resources is None else sorted(info.resources[1]),
        "log": None if info.log is None else _paths(info.log),
        "benchmark": None if info.benchmark is None else str(info.benchmark.paths),
    }


def _dump(workdir: Path, out: Path) -> None:
    from snakemake.api import SnakemakeApi
    from snakemake.settings.types import OutputSettings, Quietness, ResourceSettings

    with SnakemakeApi(OutputSettings(quiet={Quietness.ALL})) as api:
        workflow = api.workflow(
            resource_settings=ResourceSettings(), snakefile=REPO / "Snakefile", workdir=workdir
        )._workflow
        out.write_text(json.dumps({r.name: describe(r) for r in workflow.rules}, indent=1))


@cache
def workflow_rules() -> dict[str, dict]:
    """rule name -> its parsed directives (see ``describe``), for the workflow loaded with the test config."""
    from tests.conftest import TEST_CONFIG, write_config

    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        write_config(workdir, TEST_CONFIG)
        out = workdir / "rules.json"
        env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
        proc = subprocess.run(
            [sys.executable, "-m", "tests.workflow_rules", str(workdir), str(out)],
            cwd=REPO,
            env=env,
            capture_output=True,
            text=True,
        )
        if proc.returncode != 0:
            raise AssertionError(
                f"Snakemake could not load the workflow:\n{proc.stdout[-4000:]}\n{proc.stderr[-4000:]}"
            )
        return json.loads(out.read_text())


def job_rules() -> dict[str, dict]:
    """The rules that run a job: every rule but the ``NO_JOB`` ones."""
    return {name: r for name, r in workflow_rules().items() if name not in NO_JOB}


if __name__ == "__main__":
    _dump(Path(sys.argv[1]), Path(sys.argv[2]))
