# One machine: snakemake --workflow-profile workflow/profiles/local
cores: 2
printshellcmds: true
rerun-incomplete: true
keep-going: false
latency-wait: 5
default-resources:
  mem_mb: 2000
  runtime: 30
