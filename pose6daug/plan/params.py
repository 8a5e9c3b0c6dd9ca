"""The slices of the validated configuration each stage is given (its ``--params``), as pure functions."""

from __future__ import annotations

from pose6daug.core.methods import get_method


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
    """The MimicGen-style settings with the swap's perturbation ranges (both draw the same perturbation)."""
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
