"""Pose6DAug: 3D object swapping for multi-view robot demonstrations.

The package reads as the workflow's DAG; each subpackage is one stage and imports only from the layers below it
(``tests/test_layout.py`` checks this):

    core       geometry, settings, file I/O, the episode contract and its labels, process set-up
    objects    the object library (rule objects, object_library)
    sim        the Counter-to-Cabinet scene, scripted expert, simulator rendering, gripper geometry
    sources    where episodes come from: the expert's recordings, HDF5 demos, episode folders (rules episode,
               import_episode)
    swap       poses, plates, perturbation, grasp checks, ray casting, compositing (rules poses, plates, augment)
    baselines  MimicGen-style generation and per-view 2D editing (rules mimicgen, edit2d)
    quality    augmentation quality (rules quality, quality_report)
    learn      LeRobot datasets, the policy types, training, rollouts (rules dataset, train, rollout)
    report     failure-driven target choice and the paper's tables (rules hard_objects, report)
    plan       configuration and the workflow's job planning, read by the Snakefile
"""

from pose6daug.core import runtime as _runtime

__version__ = "0.1.0"

# No network at run time: Hugging Face libraries (lerobot, datasets) read local files only, and nothing is logged
# to a remote service.  robosuite gets the project's macro settings and a quiet logger before anything imports it.
# The OpenGL backend is chosen where rendering happens (pose6daug.sim, the object library's drop test), not here.
_runtime.offline()
_runtime.robosuite_settings()
