"""Every command line runs through core/cli.py: the same logging, and bad input (a ValueError, a missing file)
exits 2 with one line naming what is wrong, never a traceback; a defect of the code keeps its traceback."""

from __future__ import annotations

import ast
import subprocess
import sys

import pytest

from pose6daug.core import cli
from tests.conftest import REPO

PACKAGE = REPO / "pose6daug"


def command_modules() -> list:
    return sorted(p for p in PACKAGE.rglob("*.py") if 'if __name__ == "__main__":' in p.read_text())


def test_every_command_line_runs_through_the_runner():
    modules = command_modules()
    assert len(modules) >= 20
    for path in modules:
        tree = ast.parse(path.read_text())
        guard = [n for n in tree.body if isinstance(n, ast.If) and "__main__" in ast.unparse(n.test)][-1]
        assert ast.unparse(guard.body[-1]) == "sys.exit(cli.run(main))", path
    configured = [str(p.relative_to(REPO)) for p in PACKAGE.rglob("*.py")
                  if "basicConfig(" in p.read_text() and p != PACKAGE / "core" / "cli.py"]  # fmt: skip
    assert not configured, f"logging is configured by core/cli.py alone: {configured}"


def test_bad_input_exits_2_with_its_message(capsys):
    def bad(argv):
        raise ValueError("trajectory.parquet: column 'action' missing")

    assert cli.run(bad, []) == cli.EXIT_BAD_INPUT
    assert capsys.readouterr().err == "error: trajectory.parquet: column 'action' missing\n"
    assert cli.run(lambda argv: None, []) == 0


def test_a_defect_keeps_its_traceback():
    def broken(argv):
        raise TypeError("a bug")

    with pytest.raises(TypeError, match="a bug"):
        cli.run(broken, [])


@pytest.mark.parametrize(
    "module, args",
    [
        ("pose6daug.swap.poses", ["--episode", "{tmp}/no_episode", "--out", "{tmp}/poses"]),
        ("pose6daug.sources", ["lab", "--spec", "{{}}", "--out", "{tmp}/ep"]),
        ("pose6daug.sources.folder", ["--spec", '{{"episode": "e", "path": "{tmp}/none"}}', "--out", "{tmp}/e"]),
        ("pose6daug.sources.folder", ["--spec", "{{}}", "--out", "{tmp}/e"]),
    ],
)
def test_a_command_line_given_bad_input(module, args, tmp_path):
    proc = subprocess.run([sys.executable, "-m", module, *(a.format(tmp=tmp_path) for a in args)],
                          capture_output=True, text=True, cwd=REPO, timeout=300)  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and proc.stderr.strip().splitlines()[-1].startswith("error: ")
    assert not [p for p in tmp_path.iterdir()], "bad input writes nothing"
