# Pose6DAug default configuration: a few minutes on 2 CPU cores.
# Every key is documented (type, default, bounds) in workflow/schemas/config.schema.yaml and checked on load.

objects:
  robosuite_assets: [bottle, can, cereal, lemon, milk, bread]
  procedural:
    seed: 0
    categories: [bottle, can, box, jar, cup, fruit]
    per_category: 4
    ood_per_category: 1
  density_kg_m3: 400
  mass_range_kg: [0.05, 0.5]
  friction: [1.2, 0.01, 0.002]

scene:
  fps: 20
  horizon: 600
  max_attempts: 5

render:
  width: 128
  height: 128
  cameras: [left, right, wrist]
  shadows: true
  reflections: false

plates:
  dilate_px: 3
  reprojection_frames: 4

swap:
  targets: [jar_3, can_3]
  seeds: [0]
  pose_source: kinematic
  rotation_deg: 180
  flip_prob: 0.0
  shift_m: 0.02

baselines:
  methods: [mimicgen, edit2d]
  mimicgen:
    attempts: 2 # keeps the default run in minutes on 2 CPU cores; the paper's budget (and the schema default) is 32

quality:
  frame_stride: 4

training:
  policy: groot_style
  params: {image_size: 64, d_model: 64, n_layers: 2, chunk: 16, steps: 300, batch_size: 16, lr: 0.001}
  seeds: [0]
  policies:
    base: {dataset: original}
    swap: {dataset: swap}
    swap_ft: {dataset: swap_only, init: base}

evaluation:
  base_policy: base
  seeds: [0]
  params: {n: 2, horizon: 400, replan: 8}

# Source episodes: id -> library object and scene seed.
episodes:
  ep000: {object: rs_can, seed: 0}
  ep001: {object: bottle_0, seed: 1}
  ep002: {object: box_1, seed: 2}
  ep003: {object: cup_0, seed: 3}
