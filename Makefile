# Pose6DAug: `make run` sets up (if needed) and runs the default workflow; `make test` sets up and runs the tests.
# Set-up happens once: a second `make` finds .venv/.installed newer than uv.lock and installs nothing.

SHELL := /bin/bash
VENV := .venv
STAMP := $(VENV)/.installed
CORES ?= 2
# Python 3.12: from PATH, else pyenv's or Debian's install.
PYTHON312 ?= $(shell for p in python3.12 $$HOME/.pyenv/versions/3.12*/bin/python3.12 /usr/local/bin/python3.12 /usr/bin/python3.12; do \
	command -v $$p >/dev/null 2>&1 && $$p -c 'import sys; assert sys.version_info[:2] == (3, 12)' 2>/dev/null && { command -v $$p; break; }; done)
export PATH := $(CURDIR)/$(VENV)/bin:$(PATH)
export UV_PYTHON_DOWNLOADS := never
# Byte-compile the installed packages once: with PYTHONDONTWRITEBYTECODE set (as on CI) every job would otherwise
# recompile its imports (about 4 s per job).
export UV_COMPILE_BYTECODE := 1

.PHONY: setup system run bench test lint dry-run benchmark clean

setup: system $(STAMP)

# Debian packages (scripts/setup_system.sh): checked on every make, quietly; installed when missing and run as root.
system:
	@bash scripts/setup_system.sh

$(STAMP): pyproject.toml uv.lock
	@test -n "$(PYTHON312)" || { echo "error: Python 3.12 not found (install python3.12 or set PYTHON312=/path/to/python3.12)"; exit 1; }
	command -v uv >/dev/null 2>&1 || python3 -m pip install --quiet "uv==0.13.14"
	uv sync --frozen --extra test --python "$(PYTHON312)"
	touch $(STAMP)

# PRESET=test|paper runs workflow/presets/<preset>.yaml instead of config.yaml.
run: setup
	snakemake --cores $(CORES) $(if $(PRESET),--config preset=$(PRESET))

# A bench preset (PRESET=bench, the default, or bench_hard) in <preset>_run/ (resumable), its report copied to
# benchmarks/results/<preset>/ with run.json.
bench: setup
	bash scripts/run_bench.sh $(or $(PRESET),bench) $(or $(PRESET),bench)_run $(CORES)

dry-run: setup
	snakemake -n

# The style checks CI runs before the tests: ruff (lint and format), snakefmt and Snakemake's own linter.
lint: setup
	ruff check .
	ruff format --check .
	snakefmt --check Snakefile rules
	snakemake --lint

test: setup
	python -m pytest -n $(CORES) --dist loadfile

benchmark: setup
	python benchmarks/bench_foundation.py

clean:
	rm -rf results .snakemake
