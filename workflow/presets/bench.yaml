# Preset 'bench': Table 1 and the appendix on one 2-core machine (snakemake --config preset=bench, in its own working
# directory; resumable: rerun the same command after an interruption; Table 2 and the ablation: preset bench_hard).
# The paper's protocol at the scale of a CPU: a base policy that succeeds on its seen objects; selection rollouts of
# the base policy and the scripted expert over a pool of 12 (seen, novel ID, OOD) at placements the evaluation does
# not use pick the hard objects (base success <= 30%; an object the expert cannot do is no target) and Table 1's
# failure objects (those the base never solved there); 20 augmented episodes per method and hard object, spread over
# every source episode it fits (32 MimicGen-style attempts per hard object); each method's policy continued from the
# base on original + that method's episodes at a fine-tuning rate (lower than the base's, warm-up and decay); 3 training seeds; 8 rollouts per (policy, training
# seed, object) at fresh placements every policy shares. Outcome: benchmarks/results/bench/.
objects:
  robosuite_assets: [bottle, can, cereal, lemon, milk, bread]
  procedural: {seed: 0, categories: [bottle, can, box, jar, cup, fruit], per_category: 4, ood_per_category: 1}
scene:
  fps: 20
  horizon: 600
  max_attempts: 5
  geometry:
    region_x: [-0.21, -0.15]
    region_y: [-0.20, -0.14]
    yaw_range: [-0.3, 0.3]
    robot_visual: lowpoly
render: {width: 128, height: 128, cameras: [left, right, wrist], shadows: true, reflections: false}
swap:
  targets: [] # no quality comparison on a fixed pair: the hard pairs' quality is measured (quality.hard_seeds)
  episodes: [ep000]
  seeds: [0]
  renderer: mujoco
  rescale_mode: paper # the paper's: up only when too short for the grasp, else the target's true size
baselines:
  # swap_raycast_paper: the ray caster on the same pairs, for the quality table only (no policy is trained on it)
  methods: [mimicgen, edit2d, swap_raycast_paper]
  mimicgen: {attempts: 32}
quality: {frame_stride: 8, hard_seeds: 2} # the hard pairs measured for both renderers: 2 seeds (attempts) each
failure_driven:
  include_unseen: false
  pairing: category
  per_object: 0 # every source episode of the category that the hard object fits
  episodes_per_object: 20 # spread over those pairs (and the MimicGen-style attempts too)
  selection_seeds: [100]
  expert_policy: expert
datasets:
  original: [original]
  swap: [original, hard_pose6daug]
  mimicgen: [original, hard_mimicgen]
  edit2d: [original, hard_edit2d]
training:
  policy: gr00t_flow
  params: {image_size: 64, d_model: 64, n_layers: 2, chunk: 16, steps: 8000, batch_size: 32, lr: 0.001, shift_px: 4}
  seeds: [0, 1, 2]
  policies:
    base: {dataset: original}
    # fine-tuning at 1e-4 (benchmarks/results/finetune_lr.json: 400 steps at 1e-4 on the original episodes kept the
    # base policy's every success; the base's own 1e-3 cost the seen objects in the earlier bench)
    swap: {dataset: swap, init: base, params: {steps: 2000, lr: 0.0001, warmup_steps: 100}}
    mimicgen: {dataset: mimicgen, init: base, params: {steps: 2000, lr: 0.0001, warmup_steps: 100}}
    edit2d: {dataset: edit2d, init: base, params: {steps: 2000, lr: 0.0001, warmup_steps: 100}}
    # the control: the base policy continued as long on the original episodes alone (what fine-tuning does without
    # augmented episodes)
    base_ft: {dataset: original, init: base, params: {steps: 2000, lr: 0.0001, warmup_steps: 100}}
    expert: {kind: expert} # selection: which pool objects can be done at all; evaluation: the ceiling
evaluation:
  base_policy: base
  # seen (rs_can, bottle_0, cup_0, jar_0), novel in shape or appearance (can_1, can_2, bottle_1, cup_1, jar_1,
  # box_1) and OOD (can_3, jar_3)
  objects: [rs_can, bottle_0, cup_0, jar_0, can_1, can_2, bottle_1, cup_1, jar_1, box_1, can_3, jar_3]
  seeds: [0] # one job of 8 rollouts per (policy, training seed, object)
  params: {n: 8, horizon: 400, replan: 8, videos: 0}
  # declared before the run: Holm-adjusted as one family (comparisons.csv: p_holm); every other row is exploratory
  primary_comparisons:
    - {a: swap, b: edit2d, scope: hard}
    - {a: swap, b: mimicgen, scope: hard}
    - {a: swap, b: base_ft, scope: hard}
    - {a: swap, b: base_ft, scope: failure_objects}
    - {a: swap, b: base, scope: id}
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
