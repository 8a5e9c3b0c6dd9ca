"""Pose6DAug: 3D object swapping for multi-view robot demonstrations."""

from pose6daug import runtime as _runtime

__version__ = "0.1.0"

# MuJoCo reads MUJOCO_GL when it is first imported, so the backend is chosen before anything else can import it.
_runtime.configure_gl()

# No network at run time: Hugging Face libraries (lerobot, datasets) read local files only, and nothing is logged
# to a remote service.
_runtime.offline()
