# Preset 'bench_hard': Table 2 and the ablation, by the paper's protocol, on one 2-core machine (snakemake --config
# preset=bench_hard, in its own working directory; resumable: rerun the same command after an interruption).
# - A base policy (3 training seeds) on the expert's episodes of 5 seen objects.
# - Selection: the base policy and the scripted expert rolled out on a pool of 10 objects at selection placements
#   (failure_driven.selection_seeds, disjoint from the evaluation's). Hard: base success <= 30% there; an object the
#   expert never does is reported as undoable and is not a target.
# - Each method augments the hard objects' pairs (20 episodes per hard object, spread over every source episode it
#   fits; 16 MimicGen-style attempts per hard object) and the base policy is
#   fine-tuned on those episodes alone, briefly (400 steps, 5% of the base's 8000) at a lower learning rate with
#   warm-up and cosine decay; the control base_ft is fine-tuned as long on the original episodes.
# - Evaluation at fresh placements: the hard objects and two seen objects (what fine-tuning costs).
# - The ablation's arms: the swap today (ray caster, fit-to-grasp rescale), the paper's rescale, the MuJoCo renderer
#   with the paper's rescale (the default, pose6daug), the appearance ceiling (the simulator's render of the swapped
#   scene), 2D editing and MimicGen-style; exploratory, declared after the first run: the swap's episodes fine-tuned
#   together with the original ones (swap_mix). Outcome: benchmarks/results/bench_hard/.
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
  targets: [] # no quality comparison on the fixed pair: the hard pairs' quality is measured (quality.hard_pairs)
  episodes: [ep000]
  seeds: [0]
  renderer: mujoco
  rescale_mode: paper
baselines:
  methods: [mimicgen, edit2d, swap_raycast_fit, swap_raycast_paper, swap_simulator_paper]
  mimicgen: {attempts: 16}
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
  hard_swap: [hard_pose6daug]
  hard_mimicgen: [hard_mimicgen]
  hard_edit2d: [hard_edit2d]
  hard_raycast_fit: [hard_swap_raycast_fit]
  hard_raycast_paper: [hard_swap_raycast_paper]
  hard_simulator: [hard_swap_simulator_paper]
  hard_swap_mix: [original, hard_pose6daug] # exploratory: the swap's episodes with the original ones
training:
  policy: gr00t_flow
  params: {image_size: 64, d_model: 64, n_layers: 2, chunk: 16, steps: 8000, batch_size: 32, lr: 0.001, shift_px: 4}
  seeds: [0, 1, 2]
  policies:
    base: {dataset: original}
    # fine-tuning: 5% of the base's steps at 1e-5 (benchmarks/results/finetune_lr.json: on hard-pair episodes alone
    # every rate from 1e-3 to 1e-5 cost the base policy success on hard and seen objects; 1e-5 cost the least)
    base_ft: {dataset: original, init: base, params: {steps: 400, lr: 0.00001, warmup_steps: 40}}
    swap: {dataset: hard_swap, init: base, params: {steps: 400, lr: 0.00001, warmup_steps: 40}}
    swap_raycast_fit: {dataset: hard_raycast_fit, init: base, params: {steps: 400, lr: 0.00001, warmup_steps: 40}}
    swap_raycast_paper: {dataset: hard_raycast_paper, init: base, params: {steps: 400, lr: 0.00001, warmup_steps: 40}}
    swap_simulator: {dataset: hard_simulator, init: base, params: {steps: 400, lr: 0.00001, warmup_steps: 40}}
    edit2d: {dataset: hard_edit2d, init: base, params: {steps: 400, lr: 0.00001, warmup_steps: 40}}
    mimicgen: {dataset: hard_mimicgen, init: base, params: {steps: 400, lr: 0.00001, warmup_steps: 40}}
    # exploratory, added after the first run: does keeping the original episodes in the mix stop the forgetting?
    swap_mix: {dataset: hard_swap_mix, init: base, params: {steps: 400, lr: 0.00001, warmup_steps: 40}}
    expert: {kind: expert}
evaluation:
  base_policy: base
  # the pool: seen (rs_can, bottle_0, cup_0, jar_0), novel in shape or appearance (can_1, can_2, bottle_1, cup_1)
  # and OOD (can_3, jar_3)
  objects: [rs_can, bottle_0, cup_0, jar_0, can_1, can_2, bottle_1, cup_1, can_3, jar_3]
  seen_controls: [rs_can, bottle_0]
  ablation:
    control: base_ft
    arms:
      base: the base policy, not fine-tuned
      base_ft: "the control: fine-tuned on its own original episodes"
      swap_raycast_fit: "the earlier default: ray caster, fit-to-grasp rescale"
      swap_raycast_paper: "ray caster, the paper's rescale"
      swap: "MuJoCo renderer, the paper's rescale (pose6daug)"
      swap_simulator: "appearance ceiling: the simulator's render of the swapped scene, the paper's rescale"
      edit2d: per-view 2D editing
      mimicgen: "MimicGen-style: new trajectories executed in physics"
      swap_mix: "exploratory: the swap's episodes with the original ones in the fine-tuning data"
  seeds: [0]
  params: {n: 8, horizon: 400, replan: 8, videos: 0}
  # declared before the run: Holm-adjusted as one family (comparisons.csv: p_holm); every other row is exploratory
  primary_comparisons:
    - {a: swap, b: edit2d, scope: hard}
    - {a: swap, b: mimicgen, scope: hard}
    - {a: swap, b: base_ft, scope: hard}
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
