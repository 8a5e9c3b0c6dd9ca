"""The slices of the validated configuration each stage is given (its ``--params``), as pure functions."""

from __future__ import annotations

from pathlib import Path

from pose6daug.core.methods import get_method
from pose6daug.learn.policies.registry import get_policy
from pose6daug.plan import paths


def episode_spec(config: dict, ep: str) -> dict:
    """What the recorder reads for one source episode."""
    spec, scene = config["episodes"][ep], config["scene"]
    return {
        "episode": ep,
        "object": spec["object"],
        "seed": spec["seed"],
        "fps": scene["fps"],
        "horizon": scene["horizon"],
        "max_attempts": scene["max_attempts"],
        "expert_noise": scene["expert_noise"],
        "scene": scene["geometry"],
        "render": config["render"],
    }


JOB_LIST_KEYS = ("targets", "seeds", "per_job", "episodes")  # swap keys that plan jobs rather than set the swap


def swap_params(config: dict, method: str = "pose6daug") -> dict:
    """Section swap's settings (not its job lists), with an ablation variant's over them."""
    return {k: v for k, v in config["swap"].items() if k not in JOB_LIST_KEYS} | dict(get_method(method).swap)


def mimicgen_params(config: dict) -> dict:
    """The MimicGen-style settings with the swap's perturbation ranges (the same ranges; the swap's default draw keeps to the poses its grasp checks pass)."""
    p = {k: v for k, v in config["baselines"]["mimicgen"].items() if k != "attempts"}
    return p | {k: config["swap"][k] for k in ("rotation_deg", "flip_prob", "shift_m")}


def quality_params(config: dict) -> dict:
    """Section quality's measurement settings (not the keys that plan its jobs)."""
    return {k: v for k, v in config["quality"].items() if k not in ("enabled", "hard_seeds")}


def rollout_params(config: dict) -> dict:
    """Rollouts render as the episodes were rendered, in the episodes' scene, plus evaluation.params."""
    render = {k: config["render"][k] for k in ("width", "height", "shadows", "reflections")}
    return (
        render
        | {"fps": config["scene"]["fps"], "scene": config["scene"]["geometry"]}
        | config["evaluation"]["params"]
    )


# --- training: what rule train passes ------------------------------------------------------------------------
def is_expert(config: dict, policy: str) -> bool:
    """Whether a policy is the scripted expert (``kind: expert``: no dataset, no training)."""
    return config["training"]["policies"][policy].get("kind") == "expert"


def policy_meta(config: dict) -> dict:
    """policy -> {kind, dataset, sources, init}, for the report (the expert: no dataset, no sources)."""
    return {
        p: {
            "kind": s.get("kind", "trained"),
            "dataset": s.get("dataset"),
            "sources": config["datasets"][s["dataset"]] if s.get("dataset") else [],
            "init": s.get("init"),
        }
        for p, s in config["training"]["policies"].items()
    }


def train_dataset(config: dict, policy: str) -> list[str]:
    """The dataset folder a policy trains on: none for the scripted expert."""
    name = config["training"]["policies"][policy].get("dataset")
    return [paths.DATASET.format(name=name)] if name else []


def repo_id(dataset_dir: str) -> str:
    """The LeRobot repo id of a dataset folder (:data:`paths.DATASET`): ``pose6daug/<name>``."""
    return f"pose6daug/{Path(dataset_dir).name}"


def section_params(config: dict) -> dict:
    """training.policy's parameters: the section of ``training`` its type reads (training.params for gr00t_flow,
    training.lerobot_args for lerobot:<type>)."""
    key = get_policy(config["training"]["policy"]).params_key
    return config["training"][key] if key else {}


def train_params(config: dict, policy: str) -> dict:
    """What rule train passes as ``--params``: nothing for the expert; else training.policy's parameters, with the
    policy's own ``params`` over them where its type takes them (gr00t_flow)."""
    if is_expert(config, policy):
        return {}
    params = section_params(config)
    if get_policy(config["training"]["policy"]).overrides:
        params = {**params, **config["training"]["policies"][policy].get("params", {})}
    return params


def init_policy(config: dict, policy: str, tseed: int | str) -> list[str]:
    """The policy a fine-tuning job continues from (same training seed), if any."""
    init = config["training"]["policies"][policy].get("init")
    return [paths.POLICY.format(policy=init, tseed=tseed)] if init else []


def train_kind(config: dict, policy: str) -> str:
    """What rule train passes as ``--policy``, a type of :mod:`pose6daug.learn.policies.registry`: ``expert`` for the
    scripted expert, else training.policy."""
    return "expert" if is_expert(config, policy) else config["training"]["policy"]


def train_input_args(dataset: list[str], init: list[str]) -> list[str]:
    """Rule train's command-line words for its inputs: ``--dataset D --repo-id R`` and ``--init P``, each if
    there is one."""
    words = ["--dataset", dataset[0], "--repo-id", repo_id(dataset[0])] if dataset else []
    return words + (["--init", init[0]] if init else [])
