"""The inputs of the failure-driven choice (checkpoint ``hard_objects``): the selection rollouts of the base policy
and the scripted expert, the compatibility reports it pairs from and the seeds they plan, and what the checkpoint is
passed; pure functions of the validated configuration, as :mod:`pose6daug.plan.jobs`."""

from __future__ import annotations

import json

from pose6daug.plan import paths
from pose6daug.plan.jobs import (
    enabled_methods,
    eval_objects,
    policy_seen_objects,
    rescale_mode,
    rollout_outputs,
    scene_episodes,
)


def selection_seeds(config: dict) -> list[int]:
    """The rollout seeds that choose the hard objects: failure_driven.selection_seeds, else evaluation.seeds."""
    return list(config["failure_driven"]["selection_seeds"] or config["evaluation"]["seeds"])


def compat_seeds(config: dict) -> list[int]:
    """The perturbation seeds the compatibility report plans: the failure-driven pairs' (what the pairing reads; a
    change of swap.seeds must not re-plan the pairs); with ``episodes_per_object`` N, the seeds a pair may get
    (0 .. N - 1), or with grasp-aware perturbations seed 0 alone: a pair with a feasible pose fits at every seed,
    each drawing among them."""
    fd = config["failure_driven"]
    if not fd["episodes_per_object"]:
        return sorted({int(s) for s in fd["seeds"]})
    return [0] if config["swap"]["perturbation"] == "feasible" else list(range(fd["episodes_per_object"]))


def pairing_compat_outputs(config: dict) -> list[str]:
    """The compatibility reports the failure-driven pairing reads: those of the episodes it pairs from (the
    expert's)."""
    return [paths.COMPAT.format(ep=e) for e in scene_episodes(config)]


def pairing_rescale_compat(config: dict) -> dict[str, list[str]]:
    """The compatibility reports the pairing reads under the rescale modes other than section swap's that an
    enabled method uses (an ablation variant's, rule ``compat_rescale``): mode -> the reports."""
    own = config["swap"]["rescale_mode"]
    modes = sorted({rescale_mode(config, m) for m in enabled_methods(config)} - {own})
    return {k: [paths.COMPAT_RESCALE.format(rescale=k, ep=e) for e in scene_episodes(config)] for k in modes}


def base_rollout_outputs(config: dict) -> list[str]:
    """The base policy's selection rollout files (what the failure-driven choice reads, :func:`selection_seeds`);
    none without a base policy."""
    base = config["evaluation"]["base_policy"]
    return rollout_outputs(config, [base], selection_seeds(config)) if base else []


def expert_selection_outputs(config: dict) -> list[str]:
    """The scripted expert's selection rollouts (failure_driven.expert_policy): which pool objects can be done."""
    expert = config["failure_driven"]["expert_policy"]
    return rollout_outputs(config, [expert], selection_seeds(config)) if expert else []


def hard_objects_params(config: dict, objects: dict) -> dict[str, str]:
    """What checkpoint hard_objects passes as JSON (``objects``: the library's specs): the pool, the base policy's
    seen objects, each pool object's category, and the category of each episode recorded in the project's scene
    (the failure-driven pairs are made, and their MimicGen-style episodes executed, there)."""
    pool = eval_objects(config)
    episodes = {e: objects[config["episodes"][e]["object"]]["category"] for e in scene_episodes(config)}
    return {
        "pool": json.dumps(pool),
        "seen": json.dumps(policy_seen_objects(config, config["evaluation"]["base_policy"])),
        "categories": json.dumps({o: objects[o]["category"] for o in pool}, sort_keys=True),
        "episodes": json.dumps(episodes),
    }
