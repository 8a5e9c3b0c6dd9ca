"""The workflow's planning, as pure Python: which jobs a configuration asks for, and where their outputs go."""

from __future__ import annotations

import copy

import pytest
import yaml

from pose6daug.core.methods import DATASET_SOURCES, METHODS, get_method
from pose6daug.plan import jobs, selection
from pose6daug.plan.config import ConfigError, load_schema, validate_config, workflow_config
from tests.conftest import REPO, TEST_CONFIG

PRESETS = REPO / "workflow" / "presets"


def config(**over) -> dict:
    base = {
        "episodes": {"e0": {"object": "rs_can", "seed": 0}, "e1": {"object": "box_0", "seed": 1}},
        "swap": {"targets": ["jar_0", "can_1"], "seeds": [0, 1, 2]},
        "baselines": {"methods": ["mimicgen"], "mimicgen": {"attempts": 2}},
        "datasets": {"original": ["original"], "swap": ["original", "pose6daug"]},
    }
    for k, v in over.items():
        base[k] = {kk: vv for kk, vv in {**base.get(k, {}), **v}.items() if vv is not None}
    return validate_config(base)


def test_the_registry_and_the_schema_name_the_same_methods():
    schema = load_schema()["properties"]
    assert schema["baselines"]["properties"]["methods"]["items"]["enum"] == [
        m.name for m in METHODS.values() if m.baseline
    ]
    assert schema["datasets"]["additionalProperties"]["items"]["enum"] == DATASET_SOURCES
    with pytest.raises(ValueError, match="known: pose6daug, mimicgen, edit2d"):
        get_method("vace")


def test_method_jobs_cover_every_pair_seed_and_attempt():
    cfg = config()
    found = jobs.method_jobs(cfg)
    swaps = [j for j in found if j[0] == "pose6daug"]
    mimic = [j for j in found if j[0] == "mimicgen"]
    assert len(swaps) == 2 * 2 * 3 and len(mimic) == 2 * 2 * 2
    assert not [j for j in found if j[0] == "edit2d"]  # not in baselines.methods
    assert ("mimicgen", "e1", "can_1", 1) in mimic and ("pose6daug", "e0", "jar_0", 2) in swaps
    assert jobs.baseline_outputs(cfg)[0] == "results/baselines/mimicgen/e0/jar_0/0"


def test_batches_cut_the_pairs_in_order_and_every_swap_has_one_manifest():
    cfg = config(swap={"per_job": 4})
    bs = jobs.batches(cfg)
    assert [len(b) for b in bs] == [4, 2] and sum(bs, []) == [
        (t, s) for t in ("jar_0", "can_1") for s in (0, 1, 2)
    ]
    assert jobs.batch_manifest(cfg, "e1", "can_1", 2) == "results/augmented/e1/batch_1.json"
    assert jobs.augmented_outputs(cfg) == [
        f"results/augmented/{e}/batch_{k}.json" for e in ("e0", "e1") for k in (0, 1)
    ]
    assert jobs.method_input(cfg, "pose6daug", "e0", "jar_0", 0) == "results/augmented/e0/batch_0.json"
    assert jobs.method_input(cfg, "mimicgen", "e0", "jar_0", 0) == "results/baselines/mimicgen/e0/jar_0/0"
    assert jobs.batches(config()) == [] and jobs.batch_manifest(config(), "e0", "jar_0", 0) is None


def test_dataset_sources_static_and_failure_driven():
    cfg = config(
        swap={"per_job": 4},
        datasets={"mix": ["original", "pose6daug", "mimicgen"], "hard": ["hard_pose6daug"], "original": None},
        evaluation={"base_policy": "b"},
        training={"policies": {"b": {"dataset": "mix"}}},
        failure_driven={"seeds": [5]},
    )
    deps, entries, methods = jobs.dataset_sources(cfg, "mix")
    assert entries[:2] == ["results/episodes/e0", "results/episodes/e1"]
    manifests = [e for e in entries if e.endswith(".json")]
    assert manifests == [f"results/augmented/{e}/batch_{k}.json" for e in ("e0", "e1") for k in (0, 1)]
    assert {methods[m] for m in manifests} == {"pose6daug"} and len(entries) == 2 + 4 + 8
    assert deps == list(dict.fromkeys(deps))
    with pytest.raises(ValueError, match="failure-driven pairs"):
        jobs.dataset_sources(cfg, "hard")
    pairs = [{"episode": "e1", "target": "jar_0"}]
    deps, entries, methods = jobs.dataset_sources(cfg, "hard", pairs)
    # a failure-driven source takes its own folders (seed 5 is no batch's), each depending on itself
    assert entries == ["results/augmented/e1/jar_0/5"] and deps == entries and methods[entries[0]] == "pose6daug"
    assert jobs.seen_objects(cfg, "mix") == ["box_0", "can_1", "jar_0", "rs_can"]
    assert jobs.seen_objects(cfg, "hard") == []


def test_sources_are_parts_shared_by_every_dataset_that_lists_them():
    """Datasets are assembled from their sources' parts, so a source several datasets list (``original`` in all of
    config.yaml's) is encoded once; a source's parts hold dataset_parts.per_job entries each, and the parts of a
    dataset hold exactly its episodes, in its order."""
    kw = dict(
        swap={"per_job": 4},
        datasets={"mix": ["original", "pose6daug", "mimicgen"], "swap": ["original", "hard_pose6daug"],
                  "hard": ["hard_pose6daug"], "original": ["original"]},
        evaluation={"base_policy": "b"},
        training={"policies": {"b": {"dataset": "original"}}},
        failure_driven={"seeds": [5]},
    )  # fmt: skip
    cfg = config(**kw)
    pairs = [{"episode": "e1", "target": "jar_0"}]
    parts = {n: jobs.dataset_parts(cfg, n, pairs) for n in cfg["datasets"]}
    assert parts["original"] == ["results/dataset_parts/original/0"]
    assert parts["swap"] == ["results/dataset_parts/original/0", "results/dataset_parts/hard_pose6daug/0"]
    assert parts["hard"] == ["results/dataset_parts/hard_pose6daug/0"] and len(parts["mix"]) == 3
    with pytest.raises(ValueError, match="'hard_pose6daug' needs the failure-driven pairs"):
        jobs.dataset_parts(cfg, "swap")  # the failure-driven source waits for the checkpoint
    for name in cfg["datasets"]:  # the parts' entries, one after the other, are the dataset's
        srcs = [jobs.source_parts(cfg, src, pairs) for src in cfg["datasets"][name]]
        assert sum((e for s in srcs for _, e in s), []) == jobs.dataset_sources(cfg, name, pairs)[1]
    # one episode a part: the source episodes in two parts, each depending on its own episode only
    cut = config(**kw, dataset_parts={"per_job": 1})
    assert jobs.source_parts(cut, "original") == [
        ([f], [f]) for f in ("results/episodes/e0", "results/episodes/e1")
    ]
    assert jobs.dataset_parts(cut, "mix", pairs)[:3] == [
        "results/dataset_parts/original/0", "results/dataset_parts/original/1", "results/dataset_parts/pose6daug/0"
    ]  # fmt: skip
    assert jobs.source_parts(cut, "pose6daug")[1] == (["results/augmented/e0/batch_1.json"],) * 2
    # a hard part's entries are folders; one a static batch writes depends on the batch's manifest
    cut = config(**kw | {"failure_driven": {"seeds": [0]}}, dataset_parts={"per_job": 1})
    assert jobs.source_parts(cut, "hard_pose6daug", pairs) == [
        (["results/augmented/e1/batch_0.json"], ["results/augmented/e1/jar_0/0"])
    ]
    assert jobs.source_parts(cut, "hard_pose6daug", []) == [([], [])]  # no pair: one empty part
    deps, entries, methods = jobs.source_entries(cfg, "original")
    assert deps == entries == ["results/episodes/e0", "results/episodes/e1"] and methods == {}
    deps, entries, methods = jobs.source_entries(cfg, "pose6daug")
    assert entries == deps == [f"results/augmented/{e}/batch_{k}.json" for e in ("e0", "e1") for k in (0, 1)]
    with pytest.raises(ValueError, match="'hard_pose6daug' needs the failure-driven pairs"):
        jobs.source_entries(cfg, "hard_pose6daug")
    # a dataset whose sources share an episode would hold it twice: refused once the pairs are known
    cfg = config(datasets={"both": ["pose6daug", "hard_pose6daug"]}, evaluation={"base_policy": "b"},
                 training={"policies": {"b": {"dataset": "original"}}}, failure_driven={"seeds": [0]})  # fmt: skip
    with pytest.raises(ValueError, match=r"datasets.both: sources 'pose6daug' and 'hard_pose6daug' both hold "
                                         r"results/augmented/e1/jar_0/0 \(1 shared\)"):  # fmt: skip
        jobs.dataset_parts(cfg, "both", pairs)


def test_rollout_outputs_are_exactly_the_configured_ones():
    cfg = config(
        training={"seeds": [0, 1], "policies": {"a": {"dataset": "original"}, "b": {"dataset": "original"}}},
        evaluation={"objects": ["rs_can", "jar_0"], "seeds": [3]},
    )
    out = jobs.rollout_outputs(cfg)
    assert len(out) == 2 * 2 * 2 and "results/rollouts/b/1/jar_0/3.parquet" in out
    assert jobs.rollout_outputs(cfg, ["a"]) == [o for o in out if o.startswith("results/rollouts/a/")]
    assert selection.base_rollout_outputs(cfg) == []  # no base policy: the failure-driven choice reads nothing
    cfg["evaluation"]["base_policy"] = "b"
    assert selection.base_rollout_outputs(cfg) == [o for o in out if o.startswith("results/rollouts/b/")]
    # exactly the grid of policies x training seeds x evaluation objects x rollout seeds, nothing twice
    grid = [[p, str(t), o, "3.parquet"] for p in ("a", "b") for t in (0, 1) for o in ("rs_can", "jar_0")]
    assert sorted(o.split("/")[2:] for o in out) == sorted(grid)
    assert jobs.eval_objects(config()) == ["rs_can", "box_0", "jar_0", "can_1"]


def test_stage_slices_carry_only_their_keys():
    cfg = config()
    assert set(jobs.swap_params(cfg)) & set(jobs.JOB_LIST_KEYS) == set()
    assert {"rotation_deg", "flip_prob", "shift_m"} <= set(jobs.mimicgen_params(cfg))
    assert "attempts" not in jobs.mimicgen_params(cfg) and "enabled" not in jobs.quality_params(cfg)
    cfg["evaluation"]["params"]["width"] = 48
    p = jobs.rollout_params(cfg)
    assert p["width"] == 48 and p["height"] == cfg["render"]["height"] and p["fps"] == cfg["scene"]["fps"]


def test_a_preset_merges_the_command_line_over_it(tmp_path):
    cfg = workflow_config({"preset": "test", "render": {"width": 48}}, tmp_path, PRESETS)
    want = yaml.safe_load((PRESETS / "test.yaml").read_text())
    assert cfg["render"]["width"] == 48 and cfg["render"]["height"] == want["render"]["height"]
    assert cfg["episodes"] == want["episodes"]
    with pytest.raises(ConfigError, match="unknown preset 'nope'; known: .*test"):
        workflow_config({"preset": "nope"}, tmp_path, PRESETS)
    with pytest.raises(ConfigError, match="no config.yaml"):
        workflow_config({}, tmp_path, PRESETS)
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(copy.deepcopy(TEST_CONFIG)))
    assert workflow_config({}, tmp_path, PRESETS)["episodes"] == TEST_CONFIG["episodes"]
    (tmp_path / "config.yaml").write_text("render: [unclosed\n")
    with pytest.raises(ConfigError, match="config.yaml: not valid YAML"):
        workflow_config({}, tmp_path, PRESETS)


def test_selection_rollouts_are_the_base_and_experts_at_their_own_seeds_and_the_tables_read_the_hard_ones():
    cfg = validate_config(
        {
            "episodes": {"e0": {"object": "rs_can", "seed": 0}},
            "training": {"seeds": [0, 1], "policies": {"base": {"dataset": "original"}, "expert": {"kind": "expert"}}},
            "evaluation": {"base_policy": "base", "objects": ["rs_can", "can_1"], "seeds": [0],
                           "seen_controls": ["rs_can"]},
            "failure_driven": {"selection_seeds": [100], "expert_policy": "expert"},
        }
    )  # fmt: skip
    assert selection.base_rollout_outputs(cfg) == [
        f"results/rollouts/base/{t}/{o}/100.parquet" for t in (0, 1) for o in ("rs_can", "can_1")
    ]
    # the expert does not depend on the training seed: rolled out under the first only
    assert selection.expert_selection_outputs(cfg) == [
        f"results/rollouts/expert/0/{o}/100.parquet" for o in ("rs_can", "can_1")
    ]
    report = jobs.report_rollout_outputs(cfg, ["can_1"])
    assert (
        "results/rollouts/base/1/can_1/0.parquet" in report
        and "results/rollouts/expert/0/rs_can/0.parquet" in report
    )
    assert (
        not any("/100.parquet" in f for f in report) and "results/rollouts/expert/1/can_1/0.parquet" not in report
    )
    with pytest.raises(ConfigError, match="selection_seeds: seeds \\[0\\] are evaluation.seeds too"):
        validate_config({**cfg, "failure_driven": {**cfg["failure_driven"], "selection_seeds": [0]}})
    with pytest.raises(ConfigError, match="expert_policy: 'base' is not a policy of kind expert"):
        validate_config({**cfg, "failure_driven": {**cfg["failure_driven"], "expert_policy": "base"}})


def test_an_ablation_variant_is_the_swap_with_its_renderer_and_rescale():
    cfg = validate_config(
        {
            "episodes": {"e0": {"object": "rs_can", "seed": 0}},
            "swap": {"targets": ["can_1"], "rescale_mode": "paper"},
            "baselines": {"methods": ["swap_raycast_fit"]},
        }
    )
    assert jobs.swap_params(cfg)["renderer"] == "mujoco" and jobs.swap_params(cfg)["rescale_mode"] == "paper"
    p = jobs.swap_params(cfg, "swap_raycast_fit")
    assert (p["renderer"], p["rescale_mode"]) == ("raycast", "fit")
    assert {m for m, *_ in jobs.method_jobs(cfg)} == {"pose6daug", "swap_raycast_fit"}
    assert (
        jobs.method_folder("swap_raycast_fit", "e0", "can_1", 0) == "results/ablation/swap_raycast_fit/e0/can_1/0"
    )


def test_episodes_per_object_spread_over_every_fitting_source():
    """With failure_driven.episodes_per_object N a hard object's N episodes are spread over its pairs: one source
    gives all N, three give ceil(N / 3) each; MimicGen-style's attempts count per object the same way; the quality
    stage measures each pair's first seeds; compat plans seed 0 (grasp-aware draws fit at every seed or none)."""
    cfg = config(failure_driven={"episodes_per_object": 16, "per_object": 0}, quality={"hard_seeds": 1},
                 baselines={"methods": ["mimicgen"], "mimicgen": {"attempts": 4}})  # fmt: skip
    pairs = [{"episode": e, "target": "jar_0"} for e in ("e0", "e1", "e2")] + [
        {"episode": "e0", "target": "can_1"}
    ]
    made = jobs.hard_method_jobs(cfg, pairs, "pose6daug")
    per = {(e, t): sorted(s for _, e2, t2, s in made if (e2, t2) == (e, t)) for _, e, t, _ in made}
    assert per[("e0", "can_1")] == list(range(16))
    assert all(per[(e, "jar_0")] == list(range(6)) for e in ("e0", "e1", "e2"))  # 18 >= 16, from 3 sources
    attempts = [(e, t, s) for _, e, t, s in jobs.hard_method_jobs(cfg, pairs, "mimicgen")]
    assert (
        len([a for a in attempts if a[1] == "jar_0"]) == 6 and len([a for a in attempts if a[1] == "can_1"]) == 4
    )
    assert "results/quality/pose6daug/e2/jar_0/0.json" in jobs.quality_outputs(cfg, pairs)
    assert "results/quality/pose6daug/e2/jar_0/1.json" not in jobs.quality_outputs(cfg, pairs)
    assert selection.compat_seeds(cfg) == [0]
    uniform = config(failure_driven={"episodes_per_object": 3}, swap={"perturbation": "uniform"})
    assert selection.compat_seeds(uniform) == [0, 1, 2]  # a uniform draw fits seed by seed
    assert len(jobs.hard_method_jobs(config(), pairs, "pose6daug")) == 4  # off: failure_driven.seeds per pair
    with pytest.raises(ConfigError, match="failure_driven.episodes_per_object.*set one of them"):
        config(failure_driven={"episodes_per_object": 4, "seeds": [0, 1]})


def test_a_variant_with_another_rescale_is_paired_by_its_own_grasp_checks():
    """The grasp checks depend on the rescale mode, so swap_raycast_fit (fit) augments the pairs chosen under fit,
    and the swap, the baselines and the paper-rescale variants those chosen under section swap's mode."""
    cfg = config(
        swap={"rescale_mode": "paper"},
        baselines={"methods": ["mimicgen", "edit2d", "swap_raycast_fit", "swap_raycast_paper"]},
        failure_driven={"seeds": [0]},
    )
    assert selection.pairing_rescale_compat(cfg) == {
        "fit": ["results/compat/rescale_fit/e0.json", "results/compat/rescale_fit/e1.json"]
    }
    pairs = [
        {"episode": "e0", "target": "jar_0", "rescale_modes": ["fit", "paper"]},
        {"episode": "e1", "target": "can_1", "rescale_modes": ["fit"]},  # too wide for e1's grasp at true size
    ]
    jobs_of = lambda m: [(e, t) for _, e, t, _ in jobs.hard_method_jobs(cfg, pairs, m)]  # noqa: E731
    assert jobs_of("swap_raycast_fit") == [("e0", "jar_0"), ("e1", "can_1")]
    for m in ("pose6daug", "swap_raycast_paper", "edit2d"):
        assert jobs_of(m) == [("e0", "jar_0")], m
    assert {(e, t) for _, e, t, _ in jobs.hard_method_jobs(cfg, pairs, "mimicgen")} == {("e0", "jar_0")}
    # a pair without rescale_modes is every mode's
    assert jobs_of("swap_raycast_fit")[:1] == [
        (e, t) for _, e, t, _ in jobs.hard_method_jobs(cfg, [{"episode": "e0", "target": "jar_0"}], "pose6daug")
    ]
    q = jobs.quality_outputs(config(**{"quality": {"hard_seeds": 1}}, swap={"rescale_mode": "paper", "targets": []},
                                    baselines={"methods": ["swap_raycast_fit"]}), pairs)  # fmt: skip
    assert sorted(q) == [
        "results/quality/pose6daug/e0/jar_0/0.json",
        "results/quality/swap_raycast_fit/e0/jar_0/0.json",
        "results/quality/swap_raycast_fit/e1/can_1/0.json",
    ]
    # with section swap under fit, fit needs no reports of its own; paper does, for swap_raycast_paper
    fit = config(swap={"rescale_mode": "fit"}, baselines={"methods": ["swap_raycast_fit", "swap_raycast_paper"]})
    assert list(selection.pairing_rescale_compat(fit)) == ["paper"]
    assert selection.pairing_rescale_compat(config()) == {}
