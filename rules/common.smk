# Helpers shared by every rule: config validation, the object library and episode specs, input functions.

import json

from pose6daug.config import ConfigError, validate_config
from pose6daug.objects.library import library_specs

try:
    validate_config(config, source="config")
except ConfigError as e:
    raise WorkflowError(str(e))


# Ids become path components and shell words: only letters, digits, '_' and '-'.
wildcard_constraints:
    obj="[A-Za-z0-9_-]+",
    ep="[A-Za-z0-9_-]+",
    target="[A-Za-z0-9_-]+",
    seed="[0-9]+",


OBJECTS = library_specs(config["objects"])
EPISODES = config["episodes"]


def get_object_spec(wildcards):
    """JSON spec of one library object."""
    return json.dumps(OBJECTS[wildcards.obj], sort_keys=True)


def get_episode_object_dir(wildcards):
    """Library entry of the object an episode manipulates."""
    return f"results/objects/{EPISODES[wildcards.ep]['object']}"


def get_episode_spec(wildcards):
    """JSON spec of one source episode: only the config slices the recorder reads."""
    ep = EPISODES[wildcards.ep]
    scene = config["scene"]
    spec = {
        "episode": wildcards.ep,
        "object": ep["object"],
        "seed": ep["seed"],
        "fps": scene["fps"],
        "horizon": scene["horizon"],
        "max_attempts": scene["max_attempts"],
        "scene": scene["geometry"],
        "render": config["render"],
    }
    return json.dumps(spec, sort_keys=True)


def get_swap_params(wildcards):
    """JSON of the swap settings (config section swap, without the job list)."""
    return json.dumps({k: v for k, v in config["swap"].items() if k not in ("targets", "seeds")}, sort_keys=True)


def augmented_outputs():
    """Every (episode, target, seed) the config asks for."""
    return expand(
        "results/augmented/{ep}/{target}/{seed}", ep=EPISODES, target=config["swap"]["targets"],
        seed=config["swap"]["seeds"],
    )
