"""Process set-up for simulation and offscreen rendering on machines without a GPU.

``MUJOCO_GL`` must name a backend that works here before MuJoCo is imported. :func:`configure_gl` keeps a user's
choice, else probes EGL in a child process (a failed EGL initialisation can leave the parent unusable) and falls back
to OSMesa.  It is called where rendering happens (``pose6daug.sim`` modules and the object library's drop test), never
on ``import pose6daug``: planning the workflow renders nothing.  The other half of the set-up, compiling robosuite's
jitted functions before any OpenGL context exists, is :mod:`pose6daug.sim.jit`.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import socket
import subprocess
import sys
import types
from pathlib import Path

# A real render, not only a context: on some Mesa set-ups an EGL context is made but every image comes out black.
_EGL_PROBE = (
    'import mujoco; m = mujoco.MjModel.from_xml_string(\'<mujoco><worldbody><light pos="0 0 3"/>'
    '<geom type="box" size=".2 .2 .2" rgba="1 0 0 1"/></worldbody></mujoco>\');'
    "r = mujoco.Renderer(m, 32, 32); r.update_scene(mujoco.MjData(m)); img = r.render(); r.close();"
    "raise SystemExit(0 if img[..., 0].max() > 50 else 1)"
)


def configure_gl() -> str:
    """Choose ``MUJOCO_GL`` (and ``PYOPENGL_PLATFORM``) before mujoco is imported; returns the backend.

    A ``MUJOCO_GL`` the user set is kept.  Otherwise EGL is probed (about 0.5 s) and the answer is exported with the
    host it holds for (``POSE6DAUG_GL_PROBED_ON``): the workflow probes once at start and its local jobs inherit
    the answer, while a job on another host (a cluster node) probes again.
    """
    host = socket.gethostname()
    backend = os.environ.get("MUJOCO_GL")
    probed_on = os.environ.get("POSE6DAUG_GL_PROBED_ON")
    if not backend or (probed_on is not None and probed_on != host):
        env = dict(os.environ, MUJOCO_GL="egl", PYOPENGL_PLATFORM="egl")
        try:  # a driver that hangs in EGL initialisation counts as no EGL
            ok = subprocess.run([sys.executable, "-c", _EGL_PROBE], env=env, capture_output=True, timeout=120)
            backend = "egl" if ok.returncode == 0 else "osmesa"
        except subprocess.TimeoutExpired:
            backend = "osmesa"
        os.environ.update(MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend, POSE6DAUG_GL_PROBED_ON=host)
    os.environ.setdefault("PYOPENGL_PLATFORM", backend)
    return backend


def numba_disabled() -> bool:
    return os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0")


def offline() -> None:
    """Keep Hugging Face libraries and wandb off the network (a value the user set wins)."""
    for key, value in (("HF_HUB_OFFLINE", "1"), ("HF_DATASETS_OFFLINE", "1"), ("WANDB_MODE", "disabled")):
        os.environ.setdefault(key, value)


# robosuite's settings for the project, as its private macro file would hold them (``robosuite.macros_private``):
# no console handler of robosuite's own, so that its records reach a job's log once, through the job's logging
ROBOSUITE_MACROS = {"CONSOLE_LOGGING_LEVEL": None, "FILE_LOGGING_LEVEL": None}
# what ``import robosuite`` says of optional packages the project does not use (robosuite_models' robots, the mink
# whole-body IK for humanoids)
ROBOSUITE_OPTIONAL = ("Could not import robosuite_models", "Could not load the mink-based whole-body IK")


def robosuite_settings() -> None:
    """robosuite's macro settings and logger, before robosuite is first imported: the project's private macros
    (unless the installed robosuite has a ``macros_private.py`` of its own, which wins), its logger at WARNING,
    without its notices of optional packages.  robosuite's real warnings (a joint limit reached, a controller
    config) still reach the log."""
    if "robosuite" in sys.modules or (spec := importlib.util.find_spec("robosuite")) is None:
        return
    if not any((Path(p) / "macros_private.py").exists() for p in spec.submodule_search_locations or ()):
        macros = types.ModuleType("robosuite.macros_private")
        macros.__dict__.update(ROBOSUITE_MACROS)
        sys.modules[macros.__name__] = macros
    logger = logging.getLogger("robosuite_logs")
    logger.setLevel(logging.WARNING)
    logger.addFilter(lambda record: not str(record.msg).startswith(ROBOSUITE_OPTIONAL))
