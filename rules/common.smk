# Input functions shared by the rules: thin wrappers over pose6daug.plan.jobs (pure, tested planning) and the
# object library's specs.  The configuration was loaded and validated by the Snakefile.

import json
import os
import re
from pathlib import Path

from pose6daug.core.methods import DATASET_SOURCES, HARD_PREFIX, METHODS, VARIANTS
from pose6daug.objects.library import library_specs
from pose6daug.plan import jobs, paths, selection


# Ids become path components and shell words: only letters, digits, '_' and '-'.
wildcard_constraints:
    obj="[A-Za-z0-9_-]+",
    ep="[A-Za-z0-9_-]+",
    target="[A-Za-z0-9_-]+",
    seed="[0-9]+",
    batch="[0-9]+",
    attempt="[0-9]+",
    method="|".join(METHODS),
    name="[A-Za-z0-9_-]+",
    policy="[A-Za-z0-9_-]+",
    tseed="[0-9]+",
    rseed="[0-9]+",
    rescale="fit|paper",


OBJECTS = library_specs(config["objects"])
EPISODES = config["episodes"]
EPISODE_OBJECTS = set(jobs.expert_objects(config))
BATCHES = jobs.batches(config)


def as_json(obj):
    return json.dumps(obj, sort_keys=True)


def episode_ids(kind):
    """A wildcard regex matching exactly the ids of one kind of episode (pose6daug.plan.jobs.episode_kind)."""
    ids = jobs.episodes_of_kind(config, kind)
    return "|".join(re.escape(e) for e in ids) if ids else "(?!)"


def imported_episode_ids():
    """A wildcard regex matching the ids of the episodes made outside the project's scene (every source kind but
    the expert's)."""
    ids = [e for e in EPISODES if e not in jobs.scene_episodes(config)]
    return "|".join(re.escape(e) for e in ids) if ids else "(?!)"


def policy_ids(expert):
    """A wildcard regex matching the expert policies' names (``kind: expert``), or the other policies'."""
    ids = [p for p in config["training"]["policies"] if jobs.is_expert(config, p) == expert]
    return "|".join(re.escape(p) for p in ids) if ids else "(?!)"


def get_object_spec(wildcards):
    """JSON spec of one library object."""
    return as_json(OBJECTS[wildcards.obj])


def get_episode_object_dir(wildcards):
    """Library entry of the object an episode manipulates."""
    return paths.OBJECT.format(obj=EPISODES[wildcards.ep]["object"])


def get_episode_spec(wildcards):
    return as_json(jobs.episode_spec(config, wildcards.ep))


def get_swap_params(wildcards):
    """Section swap's settings, with an ablation variant's ({variant}) or another rescale mode ({rescale}) over them."""
    params = jobs.swap_params(config, getattr(wildcards, "variant", "pose6daug"))
    return as_json(params | ({"rescale_mode": wildcards.rescale} if hasattr(wildcards, "rescale") else {}))


def get_mimicgen_params(wildcards):
    return as_json(jobs.mimicgen_params(config))


def get_method_output(wildcards):
    """The folder a method wrote for (episode, target, seed or attempt)."""
    return jobs.method_folder(wildcards.method, wildcards.ep, wildcards.target, wildcards.seed)


def get_method_input(wildcards):
    """What a consumer of that folder depends on: the folder, or the manifest of the batch job that writes it."""
    return jobs.method_input(config, wildcards.method, wildcards.ep, wildcards.target, wildcards.seed)


def get_quality_shared(wildcards):
    return jobs.shared_stages(wildcards.method, wildcards.ep)


def hard_pairs():
    """The failure-driven (episode, target) pairs (read once checkpoint hard_objects has run)."""
    return json.loads(Path(checkpoints.hard_objects.get().output.targets).read_text())["pairs"]


def get_quality_outputs(wildcards):
    """The quality files the table reads; with quality.hard_seeds, the hard pairs' too (after the checkpoint)."""
    if config["quality"]["hard_seeds"] and jobs.uses_failure_driven(config):
        return jobs.quality_outputs(config, hard_pairs())
    return jobs.quality_outputs(config)


def get_report_rollouts(wildcards):
    """The rollouts the tables read; with evaluation.seen_controls, on the hard objects: after the checkpoint."""
    if not config["evaluation"]["seen_controls"]:
        return jobs.report_rollout_outputs(config)
    hard = json.loads(Path(checkpoints.hard_objects.get().output.targets).read_text())["hard"]
    return jobs.report_rollout_outputs(config, hard)


_SOURCE_PARTS = (
    {}
)  # source -> its parts, planned once for all its part jobs (a failure-driven one after the checkpoint)


def get_part_source(wildcards):
    """(dependencies, entries) of one part of a dataset source; a failure-driven source waits for the checkpoint."""
    src = wildcards.source
    if src not in _SOURCE_PARTS:
        _SOURCE_PARTS[src] = jobs.source_parts(config, src, hard_pairs() if src.startswith(HARD_PREFIX) else None)
    parts = _SOURCE_PARTS[src]
    k = int(wildcards.part)
    if k >= len(parts):
        raise ValueError(
            f"{jobs.part_folder(src, k)}: source {src!r} has {len(parts)} parts (dataset_parts.per_job)"
        )
    return parts[k]


def get_dataset_parts(wildcards):
    """A named dataset's parts, its sources' one after the other, in order (checked against the failure-driven pairs
    once known)."""
    name = wildcards.name
    return jobs.dataset_parts(config, name, hard_pairs() if jobs.is_failure_driven(config, name) else None)


def get_train_dataset(wildcards):
    """The dataset a policy trains on (none for the scripted expert)."""
    return jobs.train_dataset(config, wildcards.policy)


def get_init(wildcards):
    return jobs.init_policy(config, wildcards.policy, wildcards.tseed)
