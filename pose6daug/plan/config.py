"""Load and validate the workflow configuration against ``workflow/schemas/config.schema.yaml``.

Validation fills in defaults and fails with the dotted path of the offending key, e.g.
``config.yaml: render.width: 'big' is not of type 'integer'``.
"""

from __future__ import annotations

import copy
from pathlib import Path

import jsonschema
import yaml

from pose6daug.core.settings import ConfigError
from pose6daug.objects.library import library_specs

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
    validator = _with_defaults(jsonschema.Draft202012Validator)(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: list(map(str, e.absolute_path)))
    if errors:
        lines = []
        for e in errors:
            path = ".".join(map(str, e.absolute_path)) or "<top level>"
            lines.append(f"{source}: {path}: {e.message}")
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(lines))
    _check_references(config, source)
    return config


def _check_references(config: dict, source: str) -> None:

    try:
        known = library_specs(config["objects"])
    except ValueError as e:
        raise ConfigError(f"{source}: {e}") from None
    for t in config["swap"]["targets"]:
        if t not in known:
            raise ConfigError(
                f"{source}: swap.targets: unknown object id {t!r}; known ids: {', '.join(sorted(known))}"
            )
    pols = config["training"]["policies"]
    for name, spec in pols.items():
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
            if p["dataset"] in hard_sets:
                raise ConfigError(
                    f"{source}: training.policies.{ev['base_policy']}: the base policy (or one it continues from) "
                    f"trains on dataset {p['dataset']!r}, built from the base policy's own failures"
                )
            if "init" not in p:
                break
            p = pols[p["init"]]
    for o in ev["objects"]:
        if o not in known:
            raise ConfigError(f"{source}: evaluation.objects: unknown object id {o!r}")
    for ep, spec in config["episodes"].items():
        if spec["object"] not in known:
            raise ConfigError(
                f"{source}: episodes.{ep}.object: unknown object id {spec['object']!r}; "
                f"known ids: {', '.join(sorted(known))}"
            )


def load_config(path: str | Path) -> dict:
    path = Path(path)
    try:
        config = yaml.safe_load(path.read_text()) or {}
    except FileNotFoundError:
        raise ConfigError(f"{path}: file not found") from None
    except yaml.YAMLError as e:
        raise ConfigError(f"{path}: not valid YAML ({e})") from None
    return validate_config(config, source=str(path))
