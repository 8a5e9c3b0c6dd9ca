#!/usr/bin/env bash
# Run by Snakemake in the new environment (--sdm conda): robosuite without its mink==0.0.5 and opencv-python pins,
# as pyproject.toml's [tool.uv] override-dependencies does; its other requirements are in the env file.
set -euo pipefail
python -m pip install --no-deps robosuite==1.5.2
