# SLURM cluster: snakemake --workflow-profile workflow/profiles/slurm
# Partition and account belong here (or in your own profile), never in config.yaml.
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
set-resources:
  episode:
    mem_mb: 4000
    runtime: 30
