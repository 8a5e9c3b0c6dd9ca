"""robosuite's numba functions must be compiled before the first OpenGL context exists.

Mesa's software rasteriser (llvmpipe) and numba both drive LLVM; when numba compiles (a fresh virtual environment, a
cold cache) after a context was made, every later render of that process comes out wrong (cameras swapped, depth 1e23
or NaN, segmentation all zero).  :func:`ensure_jit_warm` runs one step of a camera-less environment first, which
compiles every jitted function with the argument types the controllers use.  The renderer calls it itself.
"""

from __future__ import annotations

from pose6daug.core.runtime import numba_disabled
from pose6daug.sim.scene import make_env

_jit_warm = False


def ensure_jit_warm() -> None:
    """Compile robosuite's jitted functions in this process, before any renderer exists (see module doc)."""
    global _jit_warm
    if _jit_warm or numba_disabled():
        _jit_warm = True
        return
    env = make_env(object_dir=None, seed=0, horizon=2)
    env.reset()
    env.step([0.0] * env.action_dim)
    env.close()
    _jit_warm = True


def mark_jit_warm() -> None:
    """Record that an environment has already stepped in this process (no renderer existed before)."""
    global _jit_warm
    _jit_warm = True
