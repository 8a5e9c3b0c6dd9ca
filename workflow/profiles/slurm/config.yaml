# SLURM cluster: snakemake --workflow-profile workflow/profiles/slurm [--config preset=paper]
# Partition and account belong here (slurm_partition / slurm_account under default-resources) or on the command
# line (--slurm-no-account on clusters without accounting), never in config.yaml. Needs the
# snakemake-executor-plugin-slurm package (installed with pose6daug).
executor: slurm
jobs: 100
retries: 2
latency-wait: 60
rerun-incomplete: true
printshellcmds: true
default-resources:
  mem_mb: 2000
  runtime: 30
  cpus_per_task: 1
# Per rule, over the rules' own values (DESIGN.md: mem_mb, runtime in minutes, gpu for training).
set-resources:
  objects: {mem_mb: 1000, runtime: 10}
  episode: {mem_mb: 3000, runtime: 30}
  poses: {mem_mb: 2000, runtime: 10}
  plates: {mem_mb: 3000, runtime: 20}
  augment: {mem_mb: 3000, runtime: 10}
  augment_batch: {mem_mb: 3000, runtime: 600}
  mimicgen: {mem_mb: 3000, runtime: 20}
  edit2d: {mem_mb: 3000, runtime: 10}
  quality: {mem_mb: 4000, runtime: 20}
  dataset: {mem_mb: 8000, runtime: 120}
  # GPU clusters: gpu: 1 (the plugin asks for --gpus); more cpus_per_task with training.params.threads
  train: {mem_mb: 8000, runtime: 240, cpus_per_task: 2, gpu: 0}
  rollout: {mem_mb: 3000, runtime: 60}
# Seconds-long jobs go out in groups, so that the cluster never sees thousands of tiny jobs: each group job runs
# up to group-components independent jobs of its rule (e.g. all seeds of an episode and target). Rollouts are not
# grouped: the base policy's feed the failure-driven checkpoint, which the fine-tuned policies' depend on.
# Pass --cores <cores of a node>: a group job's members that would not fit one node then run in series.
groups:
  objects: objects
  augment: swap
  edit2d: edit2d
  mimicgen: mimicgen
  quality: quality
group-components:
  objects: 10
  swap: 16
  edit2d: 16
  mimicgen: 16
  quality: 16
