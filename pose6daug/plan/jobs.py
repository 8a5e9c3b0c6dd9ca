"""The workflow's job planning as pure functions of the validated configuration.

``rules/common.smk`` wraps these in thin input functions; everything here is plain Python on dicts and lists, so it
is tested without Snakemake (``tests/test_plan.py``).  Paths are relative to the working directory.
"""

from __future__ import annotations

import json
from collections import Counter
from functools import cache

from pose6daug.core.methods import METHODS, Method, get_method, source_method
from pose6daug.plan import paths
from pose6daug.plan.params import (  # noqa: F401  the stages' slices of config, which the rules reach through jobs
    JOB_LIST_KEYS,
    episode_spec,
    init_policy,
    is_expert,
    mimicgen_params,
    policy_meta,
    quality_params,
    repo_id,
    rollout_params,
    section_params,
    swap_params,
    train_dataset,
    train_input_args,
    train_kind,
    train_params,
)
from pose6daug.sources.registry import SOURCES, source_kind


def _key(config: dict) -> str:
    return json.dumps(config, sort_keys=True)


# --- the swap's jobs -------------------------------------------------------------------------------------------
def batches(config: dict) -> list[list[tuple[str, int]]]:
    """``swap.per_job > 1``: per episode, the (target, seed) list cut into batches (empty: one job per episode)."""
    return [
        list(b)
        for b in _batches(
            config["swap"]["per_job"], tuple(config["swap"]["targets"]), tuple(config["swap"]["seeds"])
        )
    ]


@cache
def _batches(per_job: int, targets: tuple, seeds: tuple) -> tuple[tuple[tuple[str, int], ...], ...]:
    if per_job <= 1:
        return ()
    pairs = [(t, s) for t in targets for s in seeds]
    return tuple(tuple(pairs[k : k + per_job]) for k in range(0, len(pairs), per_job))


@cache
def _batch_index(per_job: int, targets: tuple, seeds: tuple) -> dict[tuple[str, int], int]:
    return {ts: k for k, b in enumerate(_batches(per_job, targets, seeds)) for ts in b}


def batch_manifest(config: dict, ep: str, target: str, seed: int | str) -> str | None:
    """The manifest of the batch job that writes (ep, target, seed), or None when no batch writes it."""
    swap = config["swap"]
    k = _batch_index(swap["per_job"], tuple(swap["targets"]), tuple(swap["seeds"])).get((target, int(seed)))
    return None if k is None else paths.BATCH.format(ep=ep, batch=k)


def episode_kind(spec: dict) -> str:
    """The source kind of one ``episodes.<id>`` entry (:data:`pose6daug.sources.registry.SOURCES`)."""
    return source_kind(spec)


def episodes_of_kind(config: dict, kind: str) -> list[str]:
    """The ids of the episodes of one :func:`episode_kind`, in config order."""
    return [e for e, spec in config["episodes"].items() if episode_kind(spec) == kind]


def scene_episodes(config: dict) -> list[str]:
    """The episodes recorded in the project's scene (``Source.in_scene``: the expert's), in config order: their
    objects are library entries, and the simulated baselines and the failure-driven pairs use them."""
    return [e for e, spec in config["episodes"].items() if SOURCES[episode_kind(spec)].in_scene]


def expert_objects(config: dict) -> list[str]:
    """The library objects of the episodes recorded in the project's scene (imported episodes' objects are not in
    the library)."""
    return [config["episodes"][e]["object"] for e in scene_episodes(config)]


def import_spec(config: dict, ep: str) -> dict:
    """What an importer (``python -m pose6daug.sources <kind>``) reads for one episode: its entry, its id, and the
    render settings the project's scene renders with; each importer fills in its own defaults."""
    render = {k: v for k, v in config["render"].items() if k != "cameras"}
    geometry = config["scene"]["geometry"]  # the robot's visual meshes, as the project's scene renders them
    render |= {k: geometry[k] for k in ("robot_visual", "robot_visual_faces") if k in geometry}
    return {**config["episodes"][ep], "episode": ep, "render": render}


def source_input(config: dict, ep: str) -> str:
    """The file or folder an imported episode is made from: the value of its source's key."""
    return config["episodes"][ep][SOURCES[episode_kind(config["episodes"][ep])].key]


def swap_episodes(config: dict) -> list[str]:
    """The source episodes ``swap.targets`` apply to: ``swap.episodes``, else every episode."""
    return list(config["swap"]["episodes"] or config["episodes"])


def augmented_outputs(config: dict) -> list[str]:
    """Every swap the config asks for: the episode folders, or the manifests of the batches that write them."""
    if bs := batches(config):
        return [paths.BATCH.format(ep=e, batch=k) for e in swap_episodes(config) for k in range(len(bs))]
    return [method_folder("pose6daug", e, t, s) for e in swap_episodes(config) for t in config["swap"]["targets"] for s in config["swap"]["seeds"]]  # fmt: skip


# --- every method's jobs ---------------------------------------------------------------------------------------
def method_folder(method: str, ep: str, target: str, seed: int | str) -> str:
    """The episode folder a method writes for (episode, target, seed or attempt)."""
    return paths.method_folder(get_method(method).output, ep=ep, target=target, seed=seed)


def method_seeds(config: dict, method: Method, failure_driven: bool = False) -> list[int]:
    """What ``{seed}`` ranges over for a method: augmentation seeds, or MimicGen-style attempt numbers."""
    if method.seeds == "baselines.mimicgen.attempts":
        return list(range(config["baselines"]["mimicgen"]["attempts"]))
    return list(config["failure_driven"]["seeds"] if failure_driven else config["swap"]["seeds"])


def enabled_methods(config: dict) -> list[Method]:
    return [m for m in METHODS.values() if not m.baseline or m.name in config["baselines"]["methods"]]


@cache
def _method_jobs(key: str) -> tuple[tuple[str, str, str, int], ...]:
    config = json.loads(key)
    return tuple(
        (m.name, e, t, s)
        for m in enabled_methods(config)
        for e in swap_episodes(config)
        # a simulated baseline executes in the project's scene: for the expert's episodes only
        if not m.simulated or SOURCES[episode_kind(config["episodes"][e])].in_scene
        for t in config["swap"]["targets"]
        for s in method_seeds(config, m)
    )


def method_jobs(config: dict) -> list[tuple[str, str, str, int]]:
    """(method, episode, target, seed-or-attempt) of every augmented episode the config asks for."""
    return list(_method_jobs(_key(config)))


def method_input(config: dict, method: str, ep: str, target: str, seed: int | str) -> str:
    """What a consumer of a method's episode folder depends on: the folder, or the batch manifest that writes it."""
    m = get_method(method)
    return (m.batched and batch_manifest(config, ep, target, seed)) or method_folder(method, ep, target, seed)


def baseline_outputs(config: dict) -> list[str]:
    return [method_folder(m, e, t, s) for m, e, t, s in method_jobs(config) if METHODS[m].baseline]


def quality_outputs(config: dict, pairs: list[dict] | None = None) -> list[str]:
    """The quality files: every method's episodes for swap.targets and, with quality.hard_seeds and the
    failure-driven ``pairs``, the first that many seeds of every hard pair."""
    q = config["quality"]
    if not q["enabled"]:
        return []
    todo = list(method_jobs(config))
    if q["hard_seeds"] and pairs:
        for m in enabled_methods(config):
            for p, seeds in hard_pair_seeds(config, pairs, m):
                todo += [(m.name, p["episode"], p["target"], s) for s in seeds[: q["hard_seeds"]]]
    return list(dict.fromkeys(paths.QUALITY.format(method=m, ep=e, target=t, seed=s) for m, e, t, s in todo))


def shared_stages(method: str, ep: str) -> list[str]:
    """The per-episode stage outputs a method depends on (their CPU time counts toward its cost)."""
    stages = {"poses": paths.POSES, "plates": paths.PLATES}
    return [stages[stage].format(ep=ep) for stage in get_method(method).shared]


def rescale_mode(config: dict, method: Method) -> str:
    """The rescale mode a method's grasp checks use, and so its failure-driven pairs: an ablation variant's own,
    else section swap's (the baselines are paired as the swap is)."""
    return dict(method.swap).get("rescale_mode", config["swap"]["rescale_mode"])


def method_pairs(config: dict, pairs: list[dict], method: Method) -> list[dict]:
    """The failure-driven pairs paired under a method's rescale mode (``rescale_modes``; without it: every mode's)."""
    mode = rescale_mode(config, method)
    return [p for p in pairs if mode in p.get("rescale_modes", [mode])]


def hard_pair_seeds(config: dict, pairs: list[dict], method: Method) -> list[tuple[dict, list[int]]]:
    """Each failure-driven pair the method augments, with its seeds (attempts, for MimicGen-style): with
    ``failure_driven.episodes_per_object`` N, a hard object's n pairs get seeds 0 .. ceil(N / n) - 1 each (N over
    its sources, every fitting one up to ``per_object``; MimicGen-style's ``baselines.mimicgen.attempts`` then
    count per hard object too, spread the same way); else every pair ``failure_driven.seeds`` (or every attempt)."""
    mine = method_pairs(config, pairs, method)
    if not config["failure_driven"]["episodes_per_object"]:
        return [(p, method_seeds(config, method, True)) for p in mine]
    budget = len(method_seeds(config, method, True)) if method.seeds == "baselines.mimicgen.attempts" else (
        config["failure_driven"]["episodes_per_object"]
    )  # fmt: skip
    n = Counter(p["target"] for p in mine)
    return [(p, list(range(-(-budget // n[p["target"]])))) for p in mine]


def hard_method_jobs(config: dict, pairs: list[dict], method: str) -> list[tuple[str, str, str, int]]:
    """(method, episode, target, seed-or-attempt) of the failure-driven pairs the method augments (``pairs``)."""
    m = get_method(method)
    return [
        (m.name, p["episode"], p["target"], s) for p, seeds in hard_pair_seeds(config, pairs, m) for s in seeds
    ]


# --- datasets --------------------------------------------------------------------------------------------------
def is_failure_driven(config: dict, dataset: str) -> bool:
    """Whether a dataset has failure-driven sources (and so waits for checkpoint hard_objects)."""
    return any(source_method(src)[1] for src in config["datasets"][dataset])


def uses_failure_driven(config: dict) -> bool:
    return any(is_failure_driven(config, name) for name in config["datasets"])


# Datasets are assembled (rule dataset) from parts: small LeRobot datasets of a dataset source's episodes (rule
# dataset_part, a few episodes each), encoded once for every dataset that lists the source (e.g. ``original`` in
# every dataset of config.yaml).


def _source_items(config: dict, source: str, pairs: list[dict] | None) -> list[tuple[str, str, str | None]]:
    """(entry, the file it depends on, its method) of each entry of one dataset source, in order."""
    method, hard = source_method(source)
    if method is None:
        return [(f, f, None) for f in (paths.EPISODE.format(ep=e) for e in config["episodes"])]
    if hard and pairs is None:
        raise ValueError(f"dataset source {source!r} needs the failure-driven pairs")
    jobs = (
        hard_method_jobs(config, pairs, method.name)
        if hard
        else [j for j in method_jobs(config) if j[0] == method.name]
    )
    items: dict[str, tuple[str, str]] = {}
    for m, e, t, s in jobs:
        folder = method_folder(m, e, t, s)
        manifest = batch_manifest(config, e, t, s) if method.batched else None
        entry = manifest if manifest and not hard else folder  # a static source takes whole batches
        items.setdefault(entry, (manifest or folder, m))
    return [(entry, dep, m) for entry, (dep, m) in items.items()]


def source_entries(
    config: dict, source: str, pairs: list[dict] | None = None
) -> tuple[list[str], list[str], dict]:
    """One dataset source's episodes, in order: (the files they depend on, the entries: episode folders or batch
    manifests, which stand for every folder they list, and the method of each augmented entry).  ``pairs``: the
    failure-driven pairs, needed for a ``hard_*`` source."""
    items = _source_items(config, source, pairs)
    return list(dict.fromkeys(d for _, d, _ in items)), [e for e, _, _ in items], {e: m for e, _, m in items if m}


def source_parts(config: dict, source: str, pairs: list[dict] | None = None) -> list[tuple[list[str], list[str]]]:
    """One dataset source's parts (rule ``dataset_part``), in order: (the files a part depends on, its entries), the
    source's entries cut into runs of ``dataset_parts.per_job``, each encoded by its own job as soon as its
    episodes exist (0: one part for the whole source).  A source with no entry has one, empty, part."""
    items = _source_items(config, source, pairs)
    n = config["dataset_parts"]["per_job"] or max(1, len(items))
    runs = [items[k : k + n] for k in range(0, len(items), n)] or [[]]
    return [(list(dict.fromkeys(d for _, d, _ in run)), [e for e, _, _ in run]) for run in runs]


def part_folder(source: str, k: int) -> str:
    """The folder of a source's ``k``-th part."""
    return paths.PART.format(source=source, part=k)


def dataset_sources(config: dict, name: str, pairs: list[dict] | None = None) -> tuple[list[str], list[str], dict]:
    """A named dataset's episodes, in order: its sources' :func:`source_entries` one after the other (an entry two
    of its sources share is refused: the dataset takes each source's part whole)."""
    deps, entries, methods, owner = [], [], {}, {}
    for src in config["datasets"][name]:
        try:
            d, e, m = source_entries(config, src, pairs)
        except ValueError as err:
            raise ValueError(f"datasets.{name}: {err}") from None
        if shared := [x for x in e if x in owner]:
            raise ValueError(
                f"datasets.{name}: sources {owner[shared[0]]!r} and {src!r} both hold {shared[0]} ({len(shared)} "
                "shared); a dataset takes each source's part whole: list one of them"
            )
        owner |= dict.fromkeys(e, src)
        deps, entries, methods = deps + d, entries + e, methods | m
    return list(dict.fromkeys(deps)), entries, methods


def dataset_parts(config: dict, name: str, pairs: list[dict] | None = None) -> list[str]:
    """The parts a named dataset is assembled from, in its order: its sources' :func:`source_parts` one after the
    other (``pairs``: the failure-driven pairs, which a ``hard_*`` source needs; they also check that no two of the
    dataset's sources share an episode)."""
    dataset_sources(config, name, pairs)
    return [
        part_folder(src, k)
        for src in config["datasets"][name]
        for k in range(len(source_parts(config, src, pairs)))
    ]


def seen_objects(config: dict, dataset: str) -> list[str]:
    """Objects a dataset's episodes show (before any failure-driven source)."""
    seen = []
    for src in config["datasets"][dataset]:
        method, hard = source_method(src)
        if method is None:
            seen += expert_objects(config)
        elif not hard:
            seen += list(config["swap"]["targets"])
    return sorted(set(seen))


# --- training and evaluation (what rule train passes: plan.params) ------------------------------------------
def policy_seen_objects(config: dict, policy: str) -> list[str]:
    """Objects a policy's training data shows (of the dataset it, or the policy it continues from, trains on):
    none for the scripted expert, which is trained on nothing."""
    pols, seen = config["training"]["policies"], set()
    while policy:
        if pols[policy].get("dataset"):
            seen |= set(seen_objects(config, pols[policy]["dataset"]))
        policy = pols[policy].get("init")
    return sorted(seen)


def eval_objects(config: dict) -> list[str]:
    """Objects rolled out: evaluation.objects, else the episodes' objects and the swap targets."""
    if objs := config["evaluation"]["objects"]:
        return list(objs)
    return list(dict.fromkeys(expert_objects(config) + list(config["swap"]["targets"])))


def rollout_outputs(
    config: dict, policies: list[str] | None = None, rseeds: list[int] | None = None, objects=None
) -> list[str]:
    """Every rollout file the config asks for (of ``policies``, default all; at ``rseeds``, default
    evaluation.seeds; of ``objects``, default :func:`eval_objects`).  The scripted expert, which no training seed
    changes, is rolled out under the first training seed only."""
    tseeds = config["training"]["seeds"]
    return [
        paths.ROLLOUT.format(policy=p, tseed=ts, obj=o, rseed=rs)
        for p in (config["training"]["policies"] if policies is None else policies)
        for ts in (tseeds[:1] if is_expert(config, p) else tseeds)
        for o in (eval_objects(config) if objects is None else objects)
        for rs in (config["evaluation"]["seeds"] if rseeds is None else rseeds)
    ]


def report_rollout_outputs(config: dict, hard: list[str] | None = None) -> list[str]:
    """What the tables read: every policy at evaluation.seeds on the pool, or, with evaluation.seen_controls, on
    the hard objects (``hard``, known after the selection) and those seen objects."""
    controls = config["evaluation"]["seen_controls"]
    if not controls:
        return rollout_outputs(config)
    return rollout_outputs(config, objects=list(dict.fromkeys([*(hard or []), *controls])))
