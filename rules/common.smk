# Helpers shared by every rule: config validation, the object library and episode specs, input functions.

import functools
import json
import re
from pathlib import Path

import yaml

from pose6daug.plan.config import ConfigError, validate_config
from pose6daug.objects.library import library_specs

# --config preset=test|paper replaces config.yaml by workflow/presets/<preset>.yaml (the default is config.yaml);
# other --config / --configfile values given with it override the preset's.
PRESET = config.pop("preset", None)
if PRESET is not None:
    _preset = Path(workflow.basedir) / "workflow" / "presets" / f"{PRESET}.yaml"
    if not re.fullmatch(r"[A-Za-z0-9_-]+", str(PRESET)) or not _preset.exists():
        known = sorted(p.stem for p in (Path(workflow.basedir) / "workflow" / "presets").glob("*.yaml"))
        raise WorkflowError(f"config: preset: unknown preset {PRESET!r}; known: {', '.join(known)}")
    _overrides = dict(config)  # --configfile / --config given with the preset win over it, key by key
    config.clear()
    config.update(yaml.safe_load(_preset.read_text()))

    def _merge(base, over):
        for k, v in over.items():
            if isinstance(v, dict) and isinstance(base.get(k), dict):
                _merge(base[k], v)
            else:
                base[k] = v

    _merge(config, _overrides)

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
    batch="[0-9]+",
    attempt="[0-9]+",
    method="pose6daug|mimicgen|edit2d",
    name="[A-Za-z0-9_-]+",
    policy="[A-Za-z0-9_-]+",
    tseed="[0-9]+",
    rseed="[0-9]+",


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
    return json.dumps(
        {k: v for k, v in config["swap"].items() if k not in ("targets", "seeds", "per_job")}, sort_keys=True
    )


PER_JOB = config["swap"]["per_job"]
# swap.per_job > 1: per episode, the (target, seed) list cut into batches; BATCH_OF maps each to its batch number.
_pairs = [(t, s) for t in config["swap"]["targets"] for s in config["swap"]["seeds"]]
BATCHES = [_pairs[k : k + PER_JOB] for k in range(0, len(_pairs), PER_JOB)] if PER_JOB > 1 else []
BATCH_OF = {ts: k for k, b in enumerate(BATCHES) for ts in b}


def batch_manifest(ep, target, seed):
    """The manifest of the batch job that writes (ep, target, seed), or None when it is no batch's."""
    k = BATCH_OF.get((target, int(seed)))
    return None if k is None else f"results/augmented/{ep}/batch_{k}.json"


def augmented_outputs():
    """Every (episode, target, seed) the config asks for: the folders, or the batch manifests that list them."""
    if BATCHES:
        return expand("results/augmented/{ep}/batch_{k}.json", ep=EPISODES, k=range(len(BATCHES)))
    return expand(
        "results/augmented/{ep}/{target}/{seed}", ep=EPISODES, target=config["swap"]["targets"],
        seed=config["swap"]["seeds"],
    )


def get_mimicgen_params(wildcards):
    """JSON of the MimicGen-style settings, with the swap's perturbation ranges."""
    p = {k: v for k, v in config["baselines"]["mimicgen"].items() if k != "attempts"}
    p.update({k: config["swap"][k] for k in ("rotation_deg", "flip_prob", "shift_m")})
    return json.dumps(p, sort_keys=True)


METHOD_DIRS = {
    "pose6daug": "results/augmented/{ep}/{target}/{seed}",
    "mimicgen": "results/baselines/mimicgen/{ep}/{target}/{seed}",
    "edit2d": "results/baselines/edit2d/{ep}/{target}/{seed}",
}


def get_method_output(wildcards):
    """The folder a method wrote for (episode, target, seed or attempt)."""
    return METHOD_DIRS[wildcards.method].format(**wildcards)


def get_method_input(wildcards):
    """What a consumer of that folder depends on: the folder, or the manifest of the batch job that writes it."""
    if wildcards.method == "pose6daug":
        return batch_manifest(wildcards.ep, wildcards.target, wildcards.seed) or get_method_output(wildcards)
    return get_method_output(wildcards)


def get_quality_shared(wildcards):
    """The per-episode stages a method depends on (their CPU time counts toward its cost)."""
    stages = ["results/poses/{ep}"] + ([] if wildcards.method == "mimicgen" else ["results/plates/{ep}"])
    return [s.format(ep=wildcards.ep) for s in stages]


@functools.cache
def method_jobs():
    """(method, episode, target, seed-or-attempt) of every augmented episode the config asks for."""
    targets = config["swap"]["targets"]
    jobs = [("pose6daug", e, t, s) for e in EPISODES for t in targets for s in config["swap"]["seeds"]]
    methods = config["baselines"]["methods"]
    if "mimicgen" in methods:
        attempts = range(config["baselines"]["mimicgen"]["attempts"])
        jobs += [("mimicgen", e, t, a) for e in EPISODES for t in targets for a in attempts]
    if "edit2d" in methods:
        jobs += [("edit2d", e, t, s) for e in EPISODES for t in targets for s in config["swap"]["seeds"]]
    return jobs


def baseline_outputs():
    return [METHOD_DIRS[m].format(ep=e, target=t, seed=s) for m, e, t, s in method_jobs() if m != "pose6daug"]


def quality_outputs():
    if not config["quality"]["enabled"]:
        return []
    return [f"results/quality/{m}/{e}/{t}/{s}.json" for m, e, t, s in method_jobs()]


HARD_TARGETS = "results/hard/targets.json"


def hard_method_jobs(method):
    """(method, episode, target, seed-or-attempt) of the failure-driven pairs (read once checkpoint hard_objects
    has run)."""
    pairs = json.loads(Path(checkpoints.hard_objects.get().output.targets).read_text())["pairs"]
    if method == "mimicgen":
        seeds = range(config["baselines"]["mimicgen"]["attempts"])
    else:
        seeds = config["failure_driven"]["seeds"]
    return [(method, p["episode"], p["target"], s) for p in pairs for s in seeds]


def uses_failure_driven():
    return any(src.startswith("hard_") for srcs in config["datasets"].values() for src in srcs)


def dataset_sources(name):
    """A named dataset's episodes, in order: (the files its job depends on, the entries it is given: episode folders
    or batch manifests, which stand for every folder they list, and the method of each augmented entry)."""
    deps, entries, methods = [], [], {}
    for src in config["datasets"][name]:
        if src == "original":
            deps += [f"results/episodes/{e}" for e in EPISODES]
            entries += [f"results/episodes/{e}" for e in EPISODES]
            continue
        hard = src.startswith("hard_")
        jobs = hard_method_jobs(src[len("hard_") :]) if hard else [j for j in method_jobs() if j[0] == src]
        for m, e, t, s in jobs:
            folder = METHOD_DIRS[m].format(ep=e, target=t, seed=s)
            manifest = batch_manifest(e, t, s) if m == "pose6daug" else None
            entry = manifest if manifest and not hard else folder  # a static source takes whole batches
            if entry not in methods:
                deps.append(manifest or folder)
                entries.append(entry)
                methods[entry] = m
    return list(dict.fromkeys(deps)), entries, methods


def seen_objects(dataset):
    """Objects a dataset's episodes show (before any failure-driven source)."""
    seen = []
    for src in config["datasets"][dataset]:
        if src == "original":
            seen += [e["object"] for e in EPISODES.values()]
        elif not src.startswith("hard_"):
            seen += list(config["swap"]["targets"])
    return sorted(set(seen))


def policy_meta():
    """JSON policy -> {dataset, sources, init} for the report."""
    pols = config["training"]["policies"]
    meta = {p: {"dataset": s["dataset"], "sources": config["datasets"][s["dataset"]], "init": s.get("init")}
            for p, s in pols.items()}  # fmt: skip
    return json.dumps(meta, sort_keys=True)


def get_init(wildcards):
    """The policy a fine-tuning job continues from (same training seed), if any."""
    init = config["training"]["policies"][wildcards.policy].get("init")
    return [f"results/policies/{init}/{wildcards.tseed}"] if init else []


def eval_objects():
    """Objects rolled out: evaluation.objects, else the episodes' objects and the swap targets."""
    objs = config["evaluation"]["objects"]
    if objs:
        return list(objs)
    return list(dict.fromkeys([e["object"] for e in EPISODES.values()] + list(config["swap"]["targets"])))


def rollout_outputs():
    return expand(
        "results/rollouts/{policy}/{tseed}/{obj}/{rseed}.parquet",
        policy=config["training"]["policies"],
        tseed=config["training"]["seeds"],
        obj=eval_objects(),
        rseed=config["evaluation"]["seeds"],
    )
