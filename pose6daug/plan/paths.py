"""Every path the workflow writes, in one place: patterns over Snakemake's wildcards (``{ep}``, ``{target}``, ...),
relative to the working directory.  The rules, the Snakefile and :mod:`pose6daug.plan.jobs` name their files
through these; no other module spells a ``results/`` path (``tests/test_paths.py`` checks it).

The layout (DESIGN.md section 3 for what each folder holds)::

    results/objects/{obj}/                 object library entry: canonical mesh, MJCF, info.json, thumbnail
    results/objects/library.json           index of the library
    results/episodes/{ep}/                 source episode (any source kind): frames, cameras, trajectory, preview
    results/poses/{ep}/                    object pose trajectories, grasp interval, errors, finger pads
    results/plates/{ep}/                   background plates: the object erased and filled, per camera
    results/compat/{ep}.json               which library targets fit the episode's grasp, per seed
    results/augmented/{ep}/{target}/{seed}/     the swap's episode (source layout) + augment.json, qc.json
    results/augmented/{ep}/batch_{batch}.json   manifest of one batch job's episodes (swap.per_job > 1)
    results/baselines/{method}/{ep}/{target}/{seed}/  a baseline's episode (MimicGen-style: {seed} = attempt)
    results/ablation/{variant}/{ep}/{target}/{seed}/  a variant of the swap (the ablation)
    results/quality/{method}/{ep}/{target}/{seed}.json  quality of one augmented episode
    results/dataset_parts/{source}/{part}/ part of one dataset source (LeRobot v3.0) + sources.json
    results/datasets/{name}/               LeRobot v3.0 dataset assembled from parts + sources.json
    results/exports/{name}/robomimic.hdf5  a dataset as one robomimic HDF5 file
    results/policies/{policy}/{tseed}/     trained policy: checkpoint, train.json
    results/rollouts/{policy}/{tseed}/{obj}/{rseed}.parquet  per-rollout outcomes
    results/hard/targets.json              the failure-driven choice: hard objects and their pairs
    results/report/                        tables and plots
    results/logs/{rule}/{wildcards}.log    stderr and stdout of each job
    results/benchmarks/{rule}/{wildcards}.tsv  wall time and memory of each job
"""

from __future__ import annotations

RESULTS = "results"

OBJECTS = f"{RESULTS}/objects"
OBJECT = f"{OBJECTS}/{{obj}}"
LIBRARY = f"{OBJECTS}/library.json"
EPISODE = f"{RESULTS}/episodes/{{ep}}"  # what every source kind's rule writes
POSES = f"{RESULTS}/poses/{{ep}}"
PLATES = f"{RESULTS}/plates/{{ep}}"
COMPAT = f"{RESULTS}/compat/{{ep}}.json"
COMPAT_RESCALE = f"{RESULTS}/compat/rescale_{{rescale}}/{{ep}}.json"  # under another rescale mode than swap's
AUGMENTED_ROOT = f"{RESULTS}/augmented/{{ep}}"
BATCH = f"{AUGMENTED_ROOT}/batch_{{batch}}.json"
ABLATION = f"{RESULTS}/ablation/{{variant}}/{{ep}}/{{target}}/{{seed}}"  # the variants' Method.output
QUALITY = f"{RESULTS}/quality/{{method}}/{{ep}}/{{target}}/{{seed}}.json"
PART = f"{RESULTS}/dataset_parts/{{source}}/{{part}}"
DATASET = f"{RESULTS}/datasets/{{name}}"
EXPORT = f"{RESULTS}/exports/{{name}}/robomimic.hdf5"
POLICY = f"{RESULTS}/policies/{{policy}}/{{tseed}}"
ROLLOUT = f"{RESULTS}/rollouts/{{policy}}/{{tseed}}/{{obj}}/{{rseed}}.parquet"
HARD_TARGETS = f"{RESULTS}/hard/targets.json"
REPORT = f"{RESULTS}/report"


def method_folder(output: str, **wildcards) -> str:
    """A method's episode folder (``core.methods.Method.output``, a pattern under ``results/``), filled with
    ``wildcards`` (missing ones stay patterns: ``{ep}``, ``{target}``, ``{seed}``)."""
    pattern = f"{RESULTS}/{output}"
    return pattern.format_map(_Keep(wildcards)) if wildcards else pattern


def report(name: str) -> str:
    """A file of the report folder."""
    return f"{REPORT}/{name}"


def log(rule: str, wildcards: str = "") -> str:
    """The log of one job of ``rule`` (``wildcards``: a pattern such as ``{ep}/{target}/{seed}``; none for a
    rule with one job)."""
    return f"{RESULTS}/logs/{rule}/{wildcards}.log" if wildcards else f"{RESULTS}/logs/{rule}.log"


def benchmark(rule: str, wildcards: str = "") -> str:
    """The benchmark record (wall time, memory) of one job of ``rule``."""
    return f"{RESULTS}/benchmarks/{rule}/{wildcards}.tsv" if wildcards else f"{RESULTS}/benchmarks/{rule}.tsv"


class _Keep(dict):
    """``str.format_map`` mapping that leaves unknown fields as ``{field}``."""

    def __missing__(self, key: str) -> str:
        return f"{{{key}}}"
