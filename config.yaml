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
  # a 6 x 6 cm placement region and +-17 degrees of yaw: what a handful of demonstrations can cover (the paper
  # preset uses the scene's full region and yaw range)
  geometry:
    region_x: [-0.21, -0.15]
    region_y: [-0.20, -0.14]
    yaw_range: [-0.3, 0.3]
    # the robot's visual meshes decimated to 20k faces: a render pass costs a third as much on CPU (llvmpipe);
    # physics and collision meshes are robosuite's own (benchmarks/bench_render.py)
    robot_visual: lowpoly

render:
  width: 128
  height: 128
  cameras: [left, right, wrist]
  shadows: true
  reflections: false

plates:
  dilate_px: 3
  reprojection_frames: 4
  model_render: true # the robot where the source hid it, the source's shadow out (episodes with a model)

swap:
  targets: [can_1] # the augmentation-quality comparison (results/report/augmentation_quality.md) ...
  episodes: [ep000, ep001] # ... on these source episodes
  seeds: [0]
  pose_source: kinematic
  rotation_deg: 180
  flip_prob: 0.0
  shift_m: 0.02

baselines:
  methods: [mimicgen, edit2d]
  mimicgen:
    attempts: 1 # keeps the default run in minutes on 2 CPU cores; the paper's budget (and the schema default) is 32

quality:
  frame_stride: 8

# Failure-driven target choice: the base policy's rollouts over evaluation.objects pick the hard objects, each
# paired with the source episodes of its category that it fits (up to 2 here), its 2 augmented episodes spread
# over them; the hard_* dataset sources augment for these pairs. The benchmark presets take 20 per hard object
# from every fitting source.
failure_driven:
  include_unseen: true
  pairing: category
  per_object: 2
  episodes_per_object: 2

datasets:
  original: [original]
  swap: [original, hard_pose6daug]
  mimicgen: [original, hard_mimicgen]
  edit2d: [original, hard_edit2d]
dataset_parts:
  per_job: 5 # the source episodes encoded in 4 jobs, each as soon as its 5 episodes exist, beside the rendering

training:
  policy: gr00t_flow
  # absolute end-effector targets (action_space: absolute, the default) and the patchify image encoder: about
  # 50 ms per step on one core; success grows with steps far more than with episodes (README, "Measured")
  params: {image_size: 64, d_model: 64, n_layers: 2, chunk: 16, steps: 8000, batch_size: 32, lr: 0.001, shift_px: 4}
  seeds: [0]
  policies:
    base: {dataset: original} # Tables 1 and 2: the baseline
    # each method's policy: the base policy fine-tuned on the original episodes plus that method's episodes for the
    # hard pairs (the paper fine-tunes GR00T on the augmented data): Table 1 (failure episodes) and Table 2
    # (recovery on the hard objects). Fine-tuning at a tenth of the base's rate, with warm-up and cosine decay: on
    # the original episodes 1e-4 kept every success of the base where 1e-3 is the base's own rate
    # (benchmarks/results/finetune_lr.json)
    swap: {dataset: swap, init: base, params: {steps: 1000, lr: 0.0001, warmup_steps: 100}}
    mimicgen: {dataset: mimicgen, init: base, params: {steps: 1000, lr: 0.0001, warmup_steps: 100}}
    edit2d: {dataset: edit2d, init: base, params: {steps: 1000, lr: 0.0001, warmup_steps: 100}}
    expert: {kind: expert} # the scripted expert behind the rollout interface: the evaluation path's oracle

evaluation:
  base_policy: base
  objects: [rs_can, bottle_0, can_1, jar_3] # seen ID (2), unseen ID, unseen OOD
  seeds: [0]
  params: {n: 4, horizon: 400, replan: 8} # 4 rollouts per (policy, object), at placements every policy shares

# Source episodes: id -> library object and scene seed (4 of each of the 5 seen objects: what a policy needs to
# learn the grasp from the cameras on 2 CPU cores; the swap and the baselines for swap.targets use the first two).
episodes:
  ep000: {object: rs_can, seed: 0}
  ep001: {object: can_0, seed: 1}
  ep002: {object: bottle_0, seed: 2}
  ep003: {object: cup_0, seed: 3}
  ep004: {object: jar_0, seed: 4}
  ep005: {object: rs_can, seed: 5}
  ep006: {object: can_0, seed: 6}
  ep007: {object: bottle_0, seed: 7}
  ep008: {object: cup_0, seed: 8}
  ep009: {object: jar_0, seed: 9}
  ep010: {object: rs_can, seed: 10}
  ep011: {object: can_0, seed: 11}
  ep012: {object: bottle_0, seed: 12}
  ep013: {object: cup_0, seed: 13}
  ep014: {object: jar_0, seed: 14}
  ep015: {object: rs_can, seed: 15}
  ep016: {object: can_0, seed: 16}
  ep017: {object: bottle_0, seed: 17}
  ep018: {object: cup_0, seed: 18}
  ep019: {object: jar_0, seed: 19}
