"""The source registry against the schema and the rules: one entry per kind of ``episodes.<id>`` entry, each kind a
branch of the schema (by its title) and a rule that Snakemake runs for an episode of that kind with the entry's
module; an entry's kind is known by its key, and the planning follows the registry."""

from __future__ import annotations

import re

import pytest

from pose6daug.plan import jobs
from pose6daug.plan.config import ConfigError, load_schema, validate_config
from pose6daug.sources.registry import SOURCES, get_source, source_kind
from tests.conftest import TEST_CONFIG, run_snakemake, write_config

# one entry of each kind, as a user writes it
EXAMPLES = {
    "expert": {"object": "rs_can", "seed": 0},
    "folder": {"path": "rig/episode_0"},
    "hdf5": {"hdf5": "demos/lift.hdf5", "demo": "demo_1"},
}


def test_the_schema_and_the_registry_name_the_same_kinds():
    branches = load_schema()["properties"]["episodes"]["additionalProperties"]["oneOf"]
    assert [b.get("title") for b in branches] == list(SOURCES)
    assert set(EXAMPLES) == set(SOURCES), "every kind needs an example entry here"


@pytest.mark.parametrize("kind", sorted(SOURCES))
def test_an_entry_is_known_by_its_key(kind):
    assert source_kind(EXAMPLES[kind]) == kind
    assert jobs.episode_kind(EXAMPLES[kind]) == kind


def test_an_unknown_kind_names_the_known_ones():
    with pytest.raises(ValueError, match="unknown episode source 'lab'; known: expert, folder, hdf5"):
        get_source("lab")


def test_a_bad_entry_is_reported_against_the_kind_it_means():
    """An HDF5 entry without its demo: the error names the HDF5 branch's missing key, not "no branch fits"."""
    with pytest.raises(ConfigError) as e:
        validate_config({"episodes": {"x": {"hdf5": "d.hdf5"}}})
    assert "episodes.x" in str(e.value) and "demo" in str(e.value), e.value


def test_each_kind_is_made_by_its_rule_with_its_module(tmp_path):
    """Snakemake's own plan for one episode of each kind: the registry's rule, running the registry's module,
    writing plan.paths.EPISODE."""
    (tmp_path / "rig" / "episode_0").mkdir(parents=True)
    (tmp_path / "demos").mkdir()
    (tmp_path / "demos" / "lift.hdf5").write_bytes(b"")  # only its path is read when the DAG is planned
    episodes = {f"e_{k}": v for k, v in EXAMPLES.items()}
    cfg = {**TEST_CONFIG, "episodes": episodes, "swap": {**TEST_CONFIG["swap"], "episodes": []}}
    write_config(tmp_path, cfg)
    out = run_snakemake(tmp_path, "-n", "-p", "--forceall", *(f"results/episodes/{e}" for e in episodes)).stdout
    jobs_ = re.findall(r"^rule (\w+):\n(.*?)(?=^rule |\Z)", out, re.S | re.M)
    made = {}
    for rule, body in jobs_:
        m = re.search(r"output: results/episodes/(\w+)", body)
        if m:
            made[m.group(1)] = (rule, body)
    for kind, source in SOURCES.items():
        rule, body = made[f"e_{kind}"]
        assert rule == source.rule, (kind, rule)
        command = f"python -m {source.module} " if source.in_scene else f"python -m pose6daug.sources {kind} "
        assert command in body, (kind, body)


@pytest.mark.parametrize("kind", sorted(k for k, s in SOURCES.items() if not s.in_scene))
def test_the_import_command_runs_the_kinds_module(kind, monkeypatch):
    """``python -m pose6daug.sources <kind>`` hands its arguments to the main of the kind's module, and an unknown
    kind exits 2 naming the known ones."""
    import importlib

    from pose6daug.core import cli
    from pose6daug.sources.__main__ import main

    seen = []
    monkeypatch.setattr(importlib.import_module(SOURCES[kind].module), "main", lambda argv: seen.append(argv) or 0)
    assert cli.run(main, [kind, "--spec", "{}", "--out", "x"]) == 0
    assert seen == [["--spec", "{}", "--out", "x"]]
    assert cli.run(main, ["lab", "--out", "x"]) == cli.EXIT_BAD_INPUT
