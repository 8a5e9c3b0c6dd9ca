# Preset 'test': the whole loop (objects, episodes, swap, baselines, quality, datasets, training, rollouts, report)
# on two objects and one episode; the test suite runs it.  snakemake --config preset=test
objects:
  robosuite_assets:
  - can
  procedural:
    seed: 0
    categories:
    - box
    per_category: 1
    ood_per_category: 0
scene:
  fps: 20
  horizon: 600
  max_attempts: 3
  geometry:
    robot_visual: lowpoly
render:
  width: 96
  height: 96
  cameras:
  - left
  - right
  - wrist
episodes:
  t000:
    object: box_0
    seed: 3
swap:
  targets:
  - rs_can
  seeds:
  - 0
baselines:
  methods:
  - mimicgen
  - edit2d
  mimicgen:
    attempts: 2
quality:
  frame_stride: 6
failure_driven:
  seeds:
  - 0
datasets:
  original:
  - original
  swap:
  - original
  - pose6daug
  hard:
  - hard_pose6daug
training:
  params:
    image_size: 32
    d_model: 32
    n_layers: 1
    chunk: 8
    steps: 20
    batch_size: 8
  policies:
    base:
      dataset: original
    swap:
      dataset: swap
    hard_ft:
      dataset: hard
      init: base
    expert:
      kind: expert
evaluation:
  base_policy: base
  objects:
  - box_0
  - rs_can
  params:
    n: 1
    horizon: 400
