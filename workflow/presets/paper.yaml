# Preset 'paper': the paper's protocol, for a cluster (snakemake --config preset=paper --workflow-profile
# workflow/profiles/slurm).  Selection rollouts of the base and the expert at their own placements pick the hard
# objects; 16 augmented episodes per (episode, hard object) pair, 32 MimicGen-style attempts per pair, quality on
# every frame, 3 training seeds. Table 1: policies trained on the original plus a method's episodes; Table 2: the
# base fine-tuned 1.5K steps at 1e-5 on a method's hard episodes alone, beside the control base_ft. 200 rollouts
# per (policy, seed): 20 on each of 10 objects, so 20 per hard object.
# Days of CPU time on one machine; sized for many parallel jobs.
objects:
  robosuite_assets: [bottle, can, cereal, lemon, milk, bread]
  procedural: {seed: 0, categories: [bottle, can, box, jar, cup, fruit], per_category: 4, ood_per_category: 1}
scene: {fps: 20, horizon: 600, max_attempts: 5}
render: {width: 128, height: 128, cameras: [left, right, wrist]}
swap:
  targets: [bottle_3, can_3, box_3, jar_3, cup_3, fruit_3]
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]
baselines:
  methods: [mimicgen, edit2d]
  mimicgen: {attempts: 32}
quality: {frame_stride: 1}
failure_driven:
  include_unseen: true
  pairing: category
  per_object: 0
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]
  selection_seeds: [100] # the selection's placements, disjoint from the evaluation's
  expert_policy: expert
datasets:
  original: [original]
  swap: [original, hard_pose6daug]
  mimicgen: [original, hard_mimicgen]
  edit2d: [original, hard_edit2d]
  swap_only: [hard_pose6daug]
  mimicgen_only: [hard_mimicgen]
  edit2d_only: [hard_edit2d]
training:
  policy: gr00t_flow
  params: {image_size: 96, d_model: 256, n_layers: 4, chunk: 16, steps: 30000, batch_size: 64, lr: 0.0003}
  seeds: [0, 1, 2]
  policies:
    base: {dataset: original}
    swap: {dataset: swap}
    mimicgen: {dataset: mimicgen}
    edit2d: {dataset: edit2d}
    # Table 2, as the paper: the base fine-tuned for 1.5K steps at 1e-5 on each method's hard episodes alone, beside
    # the control base_ft (as long, as slow, on the original episodes)
    swap_ft: {dataset: swap_only, init: base, params: {steps: 1500, lr: 0.00001, warmup_steps: 150}}
    mimicgen_ft: {dataset: mimicgen_only, init: base, params: {steps: 1500, lr: 0.00001, warmup_steps: 150}}
    edit2d_ft: {dataset: edit2d_only, init: base, params: {steps: 1500, lr: 0.00001, warmup_steps: 150}}
    base_ft: {dataset: original, init: base, params: {steps: 1500, lr: 0.00001, warmup_steps: 150}}
    expert: {kind: expert} # selection: which pool objects can be done at all; evaluation: the ceiling
evaluation:
  base_policy: base
  objects: [rs_can, bottle_0, box_1, cup_0, can_2, jar_2, fruit_2, bottle_3, can_3, box_3] # seen, unseen ID, OOD
  seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]  # 10 jobs x n = 20 rollouts per (policy, object)
  params: {n: 2, horizon: 600, replan: 8}
  # declared before the run: Holm-adjusted as one family (comparisons.csv: p_holm, the placement the unit)
  primary_comparisons:
    - {a: swap, b: edit2d, scope: failure}
    - {a: swap, b: mimicgen, scope: failure}
    - {a: swap_ft, b: base_ft, scope: hard}
    - {a: swap_ft, b: edit2d_ft, scope: hard}
    - {a: swap_ft, b: mimicgen_ft, scope: hard}
episodes:
  ep000: {object: rs_can, seed: 0}
  ep001: {object: bottle_0, seed: 1}
  ep002: {object: box_1, seed: 2}
  ep003: {object: cup_0, seed: 3}
  ep004: {object: jar_0, seed: 4}
  ep005: {object: can_1, seed: 5}
  ep006: {object: fruit_0, seed: 6}
  ep007: {object: bottle_2, seed: 7}
