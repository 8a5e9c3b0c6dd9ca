"""The numba/llvmpipe trap: in a process where numba compiles robosuite's functions after an OpenGL context exists,
renders come out wrong.  The renderer warms numba up first; this runs in a fresh process with a cold numba cache and
creates the renderer *before* anything has stepped, then steps (a rollout's order)."""

import os
import subprocess
import sys

import numpy as np

from pose6daug.core import runtime
from pose6daug.sim import jit
from pose6daug.sim.render import MultiCameraRenderer
from pose6daug.sim.scene import CAMERAS, make_env

CHILD = r"""
import json, sys, numpy as np
import pose6daug
from pose6daug.sim.render import MultiCameraRenderer
from pose6daug.sim.scene import CAMERAS, make_env
env = make_env(sys.argv[1], seed=11)
env.reset()
r = MultiCameraRenderer(env.sim.model._model, CAMERAS, 64, 64)   # before any env.step in this process
env.step(np.zeros(env.action_dim))   # the controllers' numba functions are needed only now
out = r.render(env.sim.data._data)
np.savez(sys.argv[2], **{f"{c}_{k}": v for c, o in out.items() for k, v in zip(("rgb", "depth", "seg"), o)})
"""


def test_first_render_in_a_cold_process_is_right(tmp_path, object_dir):
    out_path = tmp_path / "child.npz"
    env_vars = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba_cache"))  # cold cache: numba compiles
    env_vars.pop("NUMBA_DISABLE_JIT", None)
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, str(object_dir), str(out_path)],
        env=env_vars,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    child = np.load(out_path)

    # Reference: this process, whose numba functions are compiled and which has stepped before rendering.
    env = make_env(object_dir, seed=11)
    env.reset()
    jit.ensure_jit_warm()
    env.step(np.zeros(env.action_dim))
    with MultiCameraRenderer(env.sim.model._model, CAMERAS, 64, 64) as r:
        ref = r.render(env.sim.data._data)
    for cam, (rgb, depth, seg) in ref.items():
        assert (child[f"{cam}_seg"] > 0).any(), f"{cam}: segmentation all background"
        assert np.all(np.isfinite(child[f"{cam}_depth"])) and child[f"{cam}_depth"].max() < 100
        np.testing.assert_array_equal(child[f"{cam}_seg"], seg)
        np.testing.assert_allclose(child[f"{cam}_depth"], depth, atol=1e-5)
        assert np.abs(child[f"{cam}_rgb"].astype(int) - rgb).mean() < 1.0


def test_gl_backend_is_probed_once_per_host(monkeypatch):
    """A job inherits the workflow's probe on the same host, probes again on another, and keeps a user's choice."""
    import socket

    calls = []

    def probe(*a, **k):
        calls.append(a)
        return subprocess.CompletedProcess(a, 1)  # no EGL

    monkeypatch.setattr(runtime.subprocess, "run", probe)
    monkeypatch.setenv("PYOPENGL_PLATFORM", os.environ.get("PYOPENGL_PLATFORM", ""))  # restored afterwards
    monkeypatch.setenv("MUJOCO_GL", "egl")
    monkeypatch.setenv("POSE6DAUG_GL_PROBED_ON", socket.gethostname())
    assert runtime.configure_gl() == "egl" and not calls  # this host's answer: no probe
    monkeypatch.setenv("POSE6DAUG_GL_PROBED_ON", "another-node")
    assert runtime.configure_gl() == "osmesa" and len(calls) == 1  # inherited from the submit host: probe
    assert (
        os.environ["PYOPENGL_PLATFORM"] == "osmesa"
        and os.environ["POSE6DAUG_GL_PROBED_ON"] == socket.gethostname()
    )
    monkeypatch.delenv("POSE6DAUG_GL_PROBED_ON")
    monkeypatch.setenv("MUJOCO_GL", "egl")
    assert runtime.configure_gl() == "egl" and len(calls) == 1  # the user's choice
