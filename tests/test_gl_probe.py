"""The OpenGL backend is probed where rendering happens, never on ``import pose6daug`` or when the workflow is
planned: in a fresh process without ``MUJOCO_GL``, the package and what the Snakefile imports at parse time start no
child process and leave ``MUJOCO_GL`` unset, while importing a rendering module probes once and sets it; a dry run
of the workflow probes nothing either (the workflow's ``onstart`` probes, once per run)."""

from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys

from tests.conftest import REPO, TEST_CONFIG, run_snakemake, write_config

GL_VARS = ("MUJOCO_GL", "PYOPENGL_PLATFORM", "POSE6DAUG_GL_PROBED_ON")


def snakefile_imports() -> list[str]:
    """The pose6daug modules the Snakefile and its rules import at parse time (top-level import lines)."""
    sources = [REPO / "Snakefile", *sorted((REPO / "rules").glob("*.smk"))]
    pattern = re.compile(r"^(?:from|import)\s+(pose6daug[\w.]*)", re.M)
    return sorted({m for path in sources for m in pattern.findall(path.read_text())})


CHILD = """
import json, os, subprocess, sys

started = []

class Recorder(subprocess.Popen):
    def __init__(self, args, *a, **k):
        started.append(str(args))
        super().__init__(args, *a, **k)

subprocess.Popen = Recorder  # subprocess.run starts its child through it
state = lambda: {"env": {k: os.environ.get(k) for k in %(vars)r}, "started": list(started)}
import pose6daug
for module in %(planning)r:
    __import__(module)
planning = state()
import pose6daug.sim.render
print(json.dumps({"planning": planning, "rendering": state()}))
"""


def test_planning_imports_do_not_probe_and_rendering_does():
    planning = ["pose6daug", *snakefile_imports()]
    assert {"pose6daug.plan.config", "pose6daug.objects.library"} <= set(planning)
    env = {k: v for k, v in os.environ.items() if k not in GL_VARS}
    proc = subprocess.run(
        [sys.executable, "-c", CHILD % {"vars": GL_VARS, "planning": planning}],
        capture_output=True,
        text=True,
        env=env,
        cwd=REPO,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["planning"] == {"env": dict.fromkeys(GL_VARS), "started": []}
    rendering = out["rendering"]
    assert rendering["env"]["MUJOCO_GL"] in ("egl", "osmesa")
    assert rendering["env"]["POSE6DAUG_GL_PROBED_ON"] == socket.gethostname()
    assert len([a for a in rendering["started"] if "mujoco.Renderer" in a]) == 1  # the one probe


def test_a_dry_run_does_not_probe(tmp_path, monkeypatch):
    """The probe renders with mujoco in a child process; a stand-in ``mujoco`` first on the path records any
    import of it, by the probe or by the Snakefile itself."""
    fake = tmp_path / "fake" / "mujoco"
    fake.mkdir(parents=True)
    marker = tmp_path / "mujoco_imported"
    (fake / "__init__.py").write_text(
        f"import sys\nopen({str(marker)!r}, 'a').write(repr(sys.argv) + '\\n')\n"
        "raise ImportError('stand-in mujoco of tests/test_gl_probe.py')\n"
    )
    for k in GL_VARS:
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setenv(
        "PYTHONPATH", os.pathsep.join(filter(None, [str(fake.parent), os.environ.get("PYTHONPATH")]))
    )
    work = tmp_path / "work"
    write_config(work, TEST_CONFIG)
    proc = run_snakemake(work, "-n")
    assert "augment" in proc.stdout  # planned the jobs
    assert not marker.exists(), f"mujoco imported while planning: {marker.read_text()}"
