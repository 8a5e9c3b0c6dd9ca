# The swap, the 2D-editing baseline and the quality measures (rules plates, augment, augment_batch, edit2d, quality)
# for --sdm conda.  Pinned like pyproject.toml, with its overrides: exactly one cv2, the headless one; robosuite
# without mink and opencv-python (swap.post-deploy.sh installs it, its other requirements are listed here).
# open3d-cpu needs Debian's libusb-1.0-0 (scripts/setup_system.sh).
name: pose6daug-swap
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
      - opencv-python-headless>=4.10,<4.14
      - open3d-cpu==0.20.*
      - scikit-image>=0.24
      - trimesh>=4.4,<5
      - scipy>=1.13
      - pandas>=2.2,<3
      - pyarrow>=17
      - av>=12
      - h5py>=3.11
      - pillow>=10
      # robosuite's requirements but mink and opencv-python (robosuite itself: swap.post-deploy.sh)
      - numba>=0.49.1
      - qpsolvers[quadprog]>=4.3.1
      - pynput
      - termcolor
      - pytest
      - tqdm
