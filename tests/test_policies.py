"""The policy registry against the schema and the code: every type the config can name is in the registry and the
other way round, an unknown name fails listing the known ones (at parse time, without torch), each type's model
has lerobot's policy interface, and training and rollouts find a type only through the registry."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from pose6daug.learn.policies.base import Policy
from pose6daug.learn.policies.registry import POLICIES, get_policy
from pose6daug.plan.config import ConfigError, load_schema, validate_config
from tests.conftest import REPO


def config_names(p) -> list[str]:
    """How the config names a type: ``training.policy`` (a variant after a colon), or ``kind: expert``."""
    return [f"{p.name}:act"] if p.variants else [p.name]


def test_the_schema_takes_exactly_the_registrys_trainable_types():
    pattern = load_schema()["properties"]["training"]["properties"]["policy"]["pattern"]
    for p in POLICIES.values():
        for name in config_names(p):
            assert bool(re.fullmatch(pattern, name)) == p.needs_dataset, (name, pattern)
    assert not re.fullmatch(pattern, "groot_style") and not re.fullmatch(pattern, "lerobot:")
    kinds = load_schema()["properties"]["training"]["properties"]["policies"]["additionalProperties"]
    assert "expert" in str(kinds) and not POLICIES["expert"].needs_dataset


def test_an_unknown_type_names_the_known_ones():
    with pytest.raises(
        ValueError, match=r"unknown policy type 'diffusion'; known: gr00t_flow, lerobot:<type>, expert"
    ):
        get_policy("diffusion")
    with pytest.raises(ValueError, match="unknown policy type 'gr00t_flow:big'"):
        get_policy("gr00t_flow:big")
    assert get_policy("lerobot:act") is POLICIES["lerobot"]


def test_a_bad_policy_setting_fails_when_the_config_is_checked():
    with pytest.raises(ConfigError, match=r"training\.params\.d_model"):
        validate_config({"training": {"params": {"d_model": 30, "n_heads": 4}}})


def test_the_registry_and_the_config_check_import_no_torch():
    code = "import sys, pose6daug.plan.config, pose6daug.learn.policies.registry; print('torch' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, check=True)
    assert out.stdout.strip() == "False"


def test_each_model_has_lerobots_policy_interface():
    from pose6daug.learn.policies.gr00t_flow.modeling_gr00t_flow import Gr00tFlowPolicy

    assert issubclass(Gr00tFlowPolicy, Policy)
    for p in POLICIES.values():
        assert callable(p.train) and callable(p.runner) and p.description


def test_training_and_rollouts_dispatch_only_through_the_registry():
    """No policy type's name is compared with in train.py or rollout.py: they look it up."""
    for module in ("train", "rollout"):
        text = (REPO / "pose6daug" / "learn" / f"{module}.py").read_text()
        for name in POLICIES:
            assert not re.search(rf"==\s*['\"]{name}|['\"]{name}['\"]\s*==|startswith\(['\"]{name}", text), (
                module,
                name,
            )
