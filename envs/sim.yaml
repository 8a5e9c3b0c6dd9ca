# Simulation, object library and episode recording (rules objects, object_library, episode) for --sdm conda.
# Pinned like pyproject.toml / uv.lock.  This env holds no lerobot, so robosuite's own requirements can stay:
# robosuite 1.5.2 pins mink==0.0.5 (numpy < 2) and the GUI opencv-python; both are harmless here, as nothing in
# these rules imports cv2 or lerobot.  The project package is imported from the working directory (python -m).
name: pose6daug-sim
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.12
  - pip
  - pip:
      - mujoco==3.9.0
      - robosuite==1.5.2
      - trimesh>=4.4,<5
      - scipy>=1.13
      - pandas>=2.2,<3
      - pyarrow>=17
      - av>=12
      - h5py>=3.11
      - pillow>=10
      - jsonschema>=4.22
      - pyyaml>=6
