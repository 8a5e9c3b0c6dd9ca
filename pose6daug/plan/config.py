"""Load and validate the workflow configuration against ``workflow/schemas/config.schema.yaml``.

Validation fills in defaults and fails with the dotted path of the offending key, e.g.
``config.yaml: render.width: 'big' is not of type 'integer'``.
"""

from __future__ import annotations

import copy
from pathlib import Path

import jsonschema
import yaml

from pose6daug.core.methods import source_method
from pose6daug.core.settings import (
    ConfigError,
    MimicGenParams,
    QualityParams,
    RolloutParams,
    SceneParams,
    SwapParams,
)
from pose6daug.learn.policies.registry import POLICIES, get_policy
from pose6daug.objects.library import library_specs
from pose6daug.plan import jobs
from pose6daug.sources.registry import SOURCES

SCHEMA_PATH = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "config.schema.yaml"


def _with_defaults(validator_class):
    validate_properties = validator_class.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for key, sub in properties.items():
                if "default" in sub and key not in instance:
                    instance[key] = copy.deepcopy(sub["default"])
        yield from validate_properties(validator, properties, instance, schema)

    return jsonschema.validators.extend(validator_class, {"properties": set_defaults})


def load_schema(path: str | Path = SCHEMA_PATH) -> dict:
    return yaml.safe_load(Path(path).read_text())


def validate_config(config: dict, source: str = "config", schema: dict | None = None) -> dict:
    """Validate ``config`` in place (defaults filled in); raises :class:`ConfigError` naming the key."""
    schema = schema or load_schema()
    datasets_written = isinstance(config, dict) and "datasets" in config
    validator = _with_defaults(jsonschema.Draft202012Validator)(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: list(map(str, e.absolute_path)))
    if errors:
        lines = []
        for e in (sub for err in errors for sub in _branch_errors(err)):
            path = ".".join(map(str, e.absolute_path)) or "<top level>"
            lines.append(f"{source}: {path}: {e.message}")
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(lines))
    _expand_demos(config, source)
    if not datasets_written:  # the schema's default datasets follow the methods enabled
        config["datasets"] = {
            name: srcs for name, srcs in config["datasets"].items() if not _disabled_methods(config, srcs)
        }
    _check_references(config, source)
    _check_settings(config, source)
    return config


def _expand_demos(config: dict, source: str) -> None:
    """Each ``episodes.<id>: {hdf5, demos: all | [...]}`` becomes one episode ``<id>_<demo>`` per demo (``all``: every
    demo of the file, read now, relative to the working directory), in place and in order."""
    out = {}
    for ep, spec in config["episodes"].items():
        if "demos" not in spec:
            out[ep] = spec
            continue
        from pose6daug.sources.demos import list_demos

        try:
            demos = list_demos(spec["hdf5"]) if spec["demos"] == "all" else list(spec["demos"])
        except (ValueError, FileNotFoundError, OSError) as e:
            raise ConfigError(f"{source}: episodes.{ep}.hdf5: {e}") from None
        rest = {k: v for k, v in spec.items() if k != "demos"}
        for d in demos:
            if not d.replace("_", "").replace("-", "").isalnum():
                raise ConfigError(f"{source}: episodes.{ep}: demo {d!r} cannot be part of an episode id")
            if f"{ep}_{d}" in config["episodes"]:
                raise ConfigError(f"{source}: episodes.{ep}: episode {ep}_{d} is also listed on its own")
            out[f"{ep}_{d}"] = dict(rest, demo=d)
    config["episodes"] = out


def _branch_errors(e) -> list:
    """The errors to report for one validation error: for an entry that fits none of a ``oneOf``'s kinds (an
    episode: expert, folder or HDF5), those of the kind it means (by its keys; else the best match), so that the
    message names the key at fault, not just "not valid under any of the given schemas"."""
    if e.validator != "oneOf" or not e.context:
        return [e]
    by_branch = {}
    for sub in e.context:
        by_branch.setdefault(sub.relative_schema_path[0], []).append(sub)
    if isinstance(e.instance, dict) and len(e.absolute_path) == 2 and e.absolute_path[0] == "episodes":
        # the schema's branches carry their source kind as their title (pose6daug.sources.registry)
        titles = [branch.get("title") for branch in e.schema["oneOf"]]
        kind = jobs.episode_kind(e.instance)
        if kind in titles and (branch := titles.index(kind)) in by_branch:
            return [x for sub in by_branch[branch] for x in _branch_errors(sub)]

    # the branches of the instance's own type (an object given where a camera name or a camera object may go)
    def wrong_type(x) -> bool:
        return x.validator in ("type", "const") and x.absolute_path == e.absolute_path

    fitting = [b for b, subs in by_branch.items() if not any(map(wrong_type, subs))]
    if len(fitting) == 1:
        return [x for sub in by_branch[fitting[0]] for x in _branch_errors(sub)]
    return [jsonschema.exceptions.best_match(e.context)]


def _check_settings(config: dict, source: str) -> None:
    """Build every stage's settings from its section now, so a bad value fails when the workflow is parsed, not
    hours later in the job that reads it."""
    try:
        SceneParams.from_dict(config["scene"]["geometry"])
        SwapParams.from_dict(jobs.swap_params(config))
        MimicGenParams.from_dict(jobs.mimicgen_params(config))
        QualityParams.from_dict(jobs.quality_params(config))
        rollout = RolloutParams.from_dict({k: v for k, v in jobs.rollout_params(config).items()})
        try:
            policy = get_policy(config["training"]["policy"])
        except ValueError as e:
            raise ConfigError(f"training.policy: {e}") from None
        try:
            # lerobot-train's options are checked whichever type trains: a mistake there fails now too
            POLICIES["lerobot"].check(config["training"]["lerobot_args"], rollout)
            policy.check(jobs.section_params(config), rollout)
        except ValueError as e:  # ConfigError included
            raise ConfigError(str(e)) from None
        for name in config["training"]["policies"]:
            try:
                get_policy(jobs.train_kind(config, name)).check(jobs.train_params(config, name), rollout)
            except ValueError as e:
                raise ConfigError(f"training.policies.{name}.params: {e}") from None
    except ConfigError as e:
        raise ConfigError(f"{source}: {e}") from None
    for name, srcs in config["datasets"].items():
        for src, method in _disabled_methods(config, srcs):
            raise ConfigError(
                f"{source}: datasets.{name}: source {src!r} needs {method!r} in baselines.methods "
                f"(now {config['baselines']['methods']}): add it there, or remove dataset {name!r} and the "
                "policies that train on it"
            )


def _disabled_methods(config: dict, sources: list[str]) -> list[tuple[str, str]]:
    """``(source, method)`` for each of ``sources`` made by a baseline that ``baselines.methods`` leaves out."""
    out = []
    for src in sources:
        method, _ = source_method(src)
        if method is not None and method.baseline and method.name not in config["baselines"]["methods"]:
            out.append((src, method.name))
    return out


def merge(base: dict, over: dict) -> dict:
    """``over`` merged into ``base`` key by key (nested mappings merged, everything else replaced), in place."""
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(base.get(k), dict):
            merge(base[k], v)
        else:
            base[k] = v
    return base


def _read_yaml(path: Path) -> dict:
    try:
        with open(path) as f:  # a stream, so the parser's messages name the file
            return yaml.safe_load(f) or {}
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except yaml.YAMLError as e:  # the message names the line
        raise ConfigError(f"{path}: not valid YAML ({e})") from None


def workflow_config(overrides: dict, workdir: str | Path, presets: str | Path) -> dict:
    """The workflow's configuration: ``config.yaml`` of the working directory, or the preset named by
    ``overrides["preset"]`` (``presets/<preset>.yaml``), with the other overrides (``--config``, ``--configfile``)
    merged over it key by key; validated, defaults filled in."""
    overrides = dict(overrides)
    preset = overrides.pop("preset", None)
    if preset is not None:
        known = sorted(p.stem for p in Path(presets).glob("*.yaml"))
        if str(preset) not in known:
            raise ConfigError(f"config: preset: unknown preset {preset!r}; known: {', '.join(known)}")
        path = Path(presets) / f"{preset}.yaml"
    else:
        path = Path(workdir) / "config.yaml"
        if not path.exists() and not overrides:
            raise ConfigError(
                "no config.yaml in the working directory: add one, or pass --configfile or --config preset=..."
            )
    base = _read_yaml(path) if path.exists() else {}
    return validate_config(merge(base, overrides), source="config")


def _check_references(config: dict, source: str) -> None:
    try:
        known = library_specs(config["objects"])
    except ValueError as e:
        raise ConfigError(f"{source}: {e}") from None
    for e in config["swap"]["episodes"]:
        if e not in config["episodes"]:
            raise ConfigError(
                f"{source}: swap.episodes: unknown episode {e!r}; known: {', '.join(sorted(config['episodes']))}"
            )
    for t in config["swap"]["targets"]:
        if t not in known:
            raise ConfigError(
                f"{source}: swap.targets: unknown object id {t!r}; known ids: {', '.join(sorted(known))}"
            )
    pols = config["training"]["policies"]
    for name, spec in pols.items():
        if spec.get("init") and pols.get(spec["init"], {}).get("kind") == "expert":
            raise ConfigError(
                f"{source}: training.policies.{name}.init: {spec['init']!r} is the scripted expert, not a trained "
                "policy to continue from"
            )
        if spec.get("kind") == "expert":
            continue
        if spec["dataset"] not in config["datasets"]:
            raise ConfigError(
                f"{source}: training.policies.{name}.dataset: unknown dataset {spec['dataset']!r}; "
                f"known: {', '.join(sorted(config['datasets']))}"
            )
        seen, p = {name}, spec
        while "init" in p:
            if p["init"] not in pols:
                raise ConfigError(f"{source}: training.policies.{name}.init: unknown policy {p['init']!r}")
            if p["init"] in seen:
                raise ConfigError(f"{source}: training.policies.{name}.init: a cycle through {p['init']!r}")
            seen.add(p["init"])
            p = pols[p["init"]]
    ev = config["evaluation"]
    if ev["base_policy"] and ev["base_policy"] not in pols:
        raise ConfigError(f"{source}: evaluation.base_policy: unknown policy {ev['base_policy']!r}")
    hard_sets = [n for n, srcs in config["datasets"].items() if any(s.startswith("hard_") for s in srcs)]
    if hard_sets and not ev["base_policy"]:
        raise ConfigError(
            f"{source}: datasets.{hard_sets[0]}: failure-driven sources need evaluation.base_policy (whose rollouts "
            "choose the hard objects)"
        )
    if ev["base_policy"]:
        p = pols[ev["base_policy"]]
        while True:
            if p.get("dataset") in hard_sets:
                raise ConfigError(
                    f"{source}: training.policies.{ev['base_policy']}: the base policy (or one it continues from) "
                    f"trains on dataset {p['dataset']!r}, built from the base policy's own failures"
                )
            if "init" not in p:
                break
            p = pols[p["init"]]
    fd = config["failure_driven"]
    if fd["episodes_per_object"] and list(fd["seeds"]) != [0]:
        raise ConfigError(
            f"{source}: failure_driven.episodes_per_object: {fd['episodes_per_object']} episodes per hard object "
            f"spread over its pairs, and failure_driven.seeds {fd['seeds']} per pair: set one of them"
        )
    if shared := sorted(set(fd["selection_seeds"]) & set(ev["seeds"])):
        raise ConfigError(
            f"{source}: failure_driven.selection_seeds: seeds {shared} are evaluation.seeds too; the selection "
            "rollouts must be at placements the evaluation does not use"
        )
    ab = ev["ablation"]
    for arm in [*ab["arms"], *([ab["control"]] if ab["control"] else [])]:
        if arm not in pols:
            raise ConfigError(
                f"{source}: evaluation.ablation: unknown policy {arm!r}; known: {', '.join(sorted(pols))}"
            )
    if ab["arms"] and not ab["control"]:
        raise ConfigError(f"{source}: evaluation.ablation.control: the arms need a control policy")
    for o in ev["seen_controls"]:
        if o not in known:
            raise ConfigError(f"{source}: evaluation.seen_controls: unknown object id {o!r}")
    if ev["seen_controls"] and not fd["selection_seeds"]:
        raise ConfigError(
            f"{source}: evaluation.seen_controls: needs failure_driven.selection_seeds (the hard objects are chosen "
            "on selection rollouts, then every policy is evaluated on them at evaluation.seeds)"
        )
    if fd["expert_policy"] and pols.get(fd["expert_policy"], {}).get("kind") != "expert":
        raise ConfigError(
            f"{source}: failure_driven.expert_policy: {fd['expert_policy']!r} is not a policy of kind expert in "
            "training.policies"
        )
    for k, c in enumerate(ev["primary_comparisons"]):
        for side in ("a", "b"):
            if c[side] not in pols:
                raise ConfigError(
                    f"{source}: evaluation.primary_comparisons[{k}].{side}: unknown policy {c[side]!r}; "
                    f"known: {', '.join(sorted(pols))}"
                )
    for o in ev["objects"]:
        if o not in known:
            raise ConfigError(f"{source}: evaluation.objects: unknown object id {o!r}")
    for ep, spec in config["episodes"].items():
        if SOURCES[jobs.episode_kind(spec)].in_scene and spec["object"] not in known:
            raise ConfigError(
                f"{source}: episodes.{ep}.object: unknown object id {spec['object']!r}; "
                f"known ids: {', '.join(sorted(known))}"
            )


def load_config(path: str | Path) -> dict:
    return validate_config(_read_yaml(Path(path)), source=str(path))
