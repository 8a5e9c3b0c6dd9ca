# LeRobot datasets, training and rollouts (rules dataset, train, rollout) for --sdm conda.  Pinned like
# pyproject.toml, with its overrides: lerobot needs numpy >= 2, which robosuite's mink==0.0.5 forbids, so
# learn.post-deploy.sh installs robosuite without its requirements (the others are listed here, mink and the GUI
# opencv-python left out: exactly one cv2, the headless one).
name: pose6daug-learn
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python=3.12
  - pip
  - pip:
      - torch==2.11.*
      - torchvision==0.26.*
      - lerobot[dataset,training]==0.6.1
      - numpy>=2.0,<2.3
      - isal>=1.7
      - mujoco==3.9.0
      - opencv-python-headless>=4.10,<4.14
      - trimesh>=4.4,<5
      - open3d-cpu==0.20.*  # the low-poly robot meshes (scene.geometry.robot_visual); needs Debian's libusb-1.0-0
      - scipy>=1.13
      - pandas>=2.2,<3
      - pyarrow>=17
      - av>=12
      - h5py>=3.11
      - pillow>=10
      # robosuite's requirements but mink and opencv-python (robosuite itself: learn.post-deploy.sh)
      - numba>=0.49.1
      - qpsolvers[quadprog]>=4.3.1
      - pynput
      - termcolor
      - pytest
      - tqdm
