# Simulation, object library and episodes (rules objects, object_library, episode, poses, mimicgen) for --sdm conda.
# Pinned like pyproject.toml, with its overrides: robosuite 1.5.2 pins mink==0.0.5 (numpy < 2) and the GUI
# opencv-python, so sim.post-deploy.sh installs robosuite without its requirements and the rest of them are listed
# here.  The project package is imported from the working directory (python -m).
name: pose6daug-sim
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.12
  - pip
  - pip:
      - numpy>=2.0,<2.3
      - isal>=1.7
      - mujoco==3.9.0
      - trimesh>=4.4,<5
      - open3d-cpu==0.20.*  # the low-poly robot meshes (scene.geometry.robot_visual); needs Debian's libusb-1.0-0
      - scipy>=1.13
      - pandas>=2.2,<3
      - pyarrow>=17
      - av>=12
      - h5py>=3.11
      - pillow>=10
      # robosuite's requirements but mink and opencv-python (robosuite itself: sim.post-deploy.sh)
      - numba>=0.49.1
      - qpsolvers[quadprog]>=4.3.1
      - pynput
      - termcolor
      - pytest
      - tqdm
