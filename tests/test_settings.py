"""Every settings dataclass and its config section agree (keys, defaults), its hidden constraints fail with the key
named, and the workflow checks all of them when it is parsed."""

from __future__ import annotations

import dataclasses
import json

import pytest

from pose6daug.core.settings import SETTINGS, ConfigError, RolloutParams, SceneParams
from pose6daug.learn.policies.gr00t_flow.configuration_gr00t_flow import Gr00tFlowConfig
from pose6daug.learn.policies.registry import POLICIES
from pose6daug.plan.config import load_schema, validate_config
from pose6daug.plan.jobs import JOB_LIST_KEYS
from tests.conftest import TEST_CONFIG, run_snakemake, write_config

# Keys of a section that plan jobs or switch a stage on, rather than set the stage's dataclass.
SECTION_ONLY = {"swap": set(JOB_LIST_KEYS), "quality": {"enabled", "hard_seeds"}}


def section_schema(path: str) -> dict:
    node = load_schema()
    for key in path.split("."):
        node = node["properties"][key]
    return node


def field_default(f: dataclasses.Field):
    value = f.default_factory() if f.default_factory is not dataclasses.MISSING else f.default
    return json.loads(json.dumps(value))  # tuples as lists, as YAML has them


# every stage's settings and every policy type's configuration
ALL_SETTINGS = SETTINGS + [p.config for p in POLICIES.values() if p.config is not None]


@pytest.mark.parametrize("cls", ALL_SETTINGS, ids=lambda c: c.__name__)
def test_settings_and_schema_do_not_drift(cls):
    schema = section_schema(cls.SECTION)
    assert schema.get("additionalProperties") is False, f"{cls.SECTION}: free-form in the schema"
    props = schema["properties"]
    fields = {f.name: f for f in dataclasses.fields(cls) if f.name not in cls.NOT_IN_SECTION}
    assert set(props) - SECTION_ONLY.get(cls.SECTION, set()) == set(fields), cls.SECTION
    for name, f in fields.items():
        if "default" in props[name]:
            assert props[name]["default"] == field_default(f), (
                f"{cls.SECTION}.{name}: schema default {props[name]['default']!r}, dataclass {field_default(f)!r}"
            )


def test_the_drift_check_sees_a_missing_key():
    @dataclasses.dataclass
    class Extra(RolloutParams):
        new_knob: int = 3

    props = section_schema(Extra.SECTION)["properties"]
    assert {f.name for f in dataclasses.fields(Extra)} - set(Extra.NOT_IN_SECTION) != set(props)


@pytest.mark.parametrize(
    "cls, values, key",
    [
        (Gr00tFlowConfig, {"image_size": 40}, "training.params.image_size"),
        (Gr00tFlowConfig, {"d_model": 30, "n_heads": 4}, "training.params.d_model"),
        (RolloutParams, {"n": 2, "videos": 3}, "evaluation.params.videos"),
        (SceneParams, {"region_x": [0.1, -0.1]}, "scene.geometry.region_x"),
    ],
)
def test_hidden_constraints_name_the_key(cls, values, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        cls.from_dict(values)


@pytest.mark.parametrize(
    "bad, named",
    [
        ({"scene": {"geometry": {"counter_heigth": 0.9}}}, "scene.geometry: Additional properties"),
        ({"training": {"params": {"stpes": 10}}}, "training.params: Additional properties"),
        ({"evaluation": {"params": {"horizn": 10}}}, "evaluation.params: Additional properties"),
        ({"training": {"params": {"image_size": 72}}}, "training.params.image_size: must be a multiple of 16"),
        (
            {"training": {"params": {"chunk": 4}}, "evaluation": {"params": {"replan": 8}}},
            "evaluation.params.replan",
        ),
        ({"datasets": {"d": ["mimicgen"]}, "baselines": {"methods": ["edit2d"]}}, "datasets.d: source 'mimicgen'"),
        (
            {"training": {"lerobot_args": {"output_dir": "/tmp/x"}}},
            "training.lerobot_args.output_dir: set by the workflow",
        ),
    ],
)
def test_validation_checks_every_stage_setting(bad, named):
    with pytest.raises(ConfigError) as e:
        validate_config(bad, source="my.yaml")
    assert named in str(e.value)


def test_a_typo_in_a_stage_setting_fails_the_dry_run(tmp_path):
    """The parse of the Snakefile, not a job hours later, reports a typo in scene.geometry."""
    cfg = {**TEST_CONFIG, "scene": {**TEST_CONFIG.get("scene", {}), "geometry": {"cabinet_wal": 0.02}}}
    write_config(tmp_path, cfg)
    proc = run_snakemake(tmp_path, "-n", check=False)
    assert (
        proc.returncode != 0
        and "scene.geometry" in proc.stderr + proc.stdout
        and "cabinet_wal" in proc.stderr + proc.stdout
    )


def test_default_datasets_follow_the_enabled_methods():
    """With baselines.methods: [edit2d] and no datasets written, the schema's default datasets that need
    MimicGen-style generation are left out; a dataset the user wrote that needs it says how to drop it."""
    cfg = validate_config({"baselines": {"methods": ["edit2d"]}}, source="my.yaml")
    assert "edit2d" in cfg["datasets"] and not any("mimicgen" in s for v in cfg["datasets"].values() for s in v)
    with pytest.raises(ConfigError) as e:
        validate_config({"baselines": {"methods": ["edit2d"]}, "datasets": {"mg": ["mimicgen"]}}, source="my.yaml")
    assert "datasets.mg" in str(e.value) and "remove dataset 'mg'" in str(e.value)
