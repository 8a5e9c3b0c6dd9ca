"""Rollout metrics on hand-made outcome tables with known answers, and rollouts through the workflow."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pose6daug.report.__main__ import _md
from pose6daug.report.hard_objects import hard_objects, pair_sources
from pose6daug.report.hard_objects import main as hard_objects_main
from pose6daug.report.stats import mcnemar_exact, stratified_wilson, wilson
from pose6daug.report.tables import (
    appendix_table,
    primaries,
    progress_table,
    success_rates,
    table1,
    table2,
    turnover,
    uses_method,
)


def _outcomes(policy, seed, rates):
    """Rollout rows: ``rates`` = {object: (split, [successes...])}."""
    rows = []
    for obj, (split, outcomes) in rates.items():
        for k, s in enumerate(outcomes):
            rows.append({"policy": policy, "train_seed": seed, "object_id": obj, "object_split": split,
                         "success": bool(s), "rollout": k})  # fmt: skip
    return rows


BASE = {
    "a": ("id", [1, 1, 0, 0]),
    "b": ("id", [0, 0, 0, 0]),
    "c": ("ood", [0, 0, 0, 0]),
    "d": ("ood", [1, 0, 0, 0]),
}
NEW = {
    "a": ("id", [1, 1, 1, 0]),
    "b": ("id", [1, 0, 0, 0]),
    "c": ("ood", [0, 0, 0, 0]),
    "d": ("ood", [1, 1, 0, 0]),
}


def write_rollout(path: Path, outcomes: list[int], split: str = "id", seed: int = 0) -> Path:
    """A rollout table as rule ``rollout`` writes it (pose6daug.learn.rollout), one row per outcome, at
    ``.../{policy}/{train_seed}/{object}/{seed}.parquet``."""
    obj = path.parent.name
    rows = [
        {"rollout": k, "seed": seed, "placement_seed": 1000 * seed + k, "object_id": obj, "object_category": "x",
         "object_split": split, "success": bool(s), "steps": 10, "object_in_cabinet": bool(s), "grasped": bool(s),
         "lifted": bool(s), "reached_cabinet": bool(s), "max_lift_m": 0.1 * s, "final_object_xyz": [0.0, 0.0, 0.8],
         "cpu_seconds": 1.0, "policy": str(path.parents[2])}
        for k, s in enumerate(outcomes)
    ]  # fmt: skip
    path.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_parquet(path, index=False)
    return path


def test_turnover_counts_never_succeeded_objects_that_now_succeed():
    base = pd.Series({"a": 0.5, "b": 0.0, "c": 0.0, "d": 0.25})
    new = pd.Series({"a": 0.75, "b": 0.25, "c": 0.0, "d": 0.5})
    assert turnover(base, new) == 0.5  # b turned over, c did not
    assert turnover(pd.Series({"a": 1.0}), pd.Series({"a": 1.0})) is None


def _rows(policy, seed, rates):
    return pd.DataFrame(_outcomes(policy, seed, rates)).assign(seed=0)


POLICIES = {
    "base": {"dataset": "original", "sources": ["original"], "init": None},
    "aug": {"dataset": "swap", "sources": ["original", "pose6daug"], "init": None},
    "ft": {"dataset": "hard", "sources": ["hard_pose6daug"], "init": "base"},
}


def test_table1_scores_the_base_policys_failure_episodes():
    # base fails 13 of its 16 rollouts; aug succeeds on three of them (a/2, b/0, d/1), and on a/0, a/1, d/0, which
    # base solved too (not failure episodes)
    df = pd.concat([_rows("base", 0, BASE), _rows("aug", 0, NEW)], ignore_index=True)
    t1 = table1(df, "base", POLICIES).set_index("policy")
    assert set(t1.index) == {"base", "aug"}  # ft continues from base: Table 2, not Table 1
    assert t1.loc["base", "failure_episodes"] == 13 and t1.loc["base", "failure_success_mean"] == 0.0
    assert t1.loc["aug", "failure_success_mean"] == pytest.approx(3 / 13)
    assert t1.loc["aug", "turnover_mean"] == 0.5 and np.isnan(t1.loc["base", "turnover_mean"])
    assert t1.loc["aug", "data"] == "original + pose6daug"


def test_a_policy_continued_from_base_on_original_plus_augmented_data_is_in_both_tables():
    """Table 1 is about the data (the base's plus a method's), not the regime: a policy continued from the base on
    original + swap episodes is a Table 1 row, scored on the base's failure episodes, and a Table 2 column; one on
    the augmented episodes alone is only in Table 2."""
    pol = {**POLICIES, "aug_ft": {"dataset": "swap", "sources": ["original", "pose6daug"], "init": "base"}}
    df = pd.concat([_rows("base", 0, BASE), _rows("aug_ft", 0, NEW), _rows("ft", 0, NEW)], ignore_index=True)
    t1 = table1(df, "base", pol).set_index("policy")
    assert set(t1.index) == {"base", "aug_ft"}
    assert t1.loc["aug_ft", "failure_success_mean"] == pytest.approx(3 / 13)
    assert t1.loc["base", "diff_vs_primary"] == pytest.approx(3 / 13)  # the primary is aug_ft
    t2 = table2(df, "base", ["b", "d"], pol).set_index("object_id")
    assert t2.loc["b", "recovery_aug_ft_mean"] == 0.25 and t2.loc["b", "recovery_ft_mean"] == 0.25


def test_table2_recovery_per_hard_object_and_over_them():
    df = pd.concat([_rows("base", s, BASE) for s in (0, 1)] + [_rows("ft", 0, NEW)], ignore_index=True)
    df = pd.concat([df, _rows("ft", 1, {**NEW, "b": ("id", [1, 1, 0, 0])})], ignore_index=True)
    t2 = table2(df, "base", ["b", "c", "d"], POLICIES).set_index("object_id")
    assert list(t2.index) == ["b", "c", "d", "all hard objects"]
    assert t2.loc["b", "recovery_ft_mean"] == pytest.approx((0.25 + 0.5) / 2)
    assert t2.loc["b", "recovery_ft_std"] == pytest.approx(np.std([0.25, 0.5], ddof=1))
    assert t2.loc["c", "recovery_ft_mean"] == 0.0 and t2.loc["d", "base_mean"] == 0.25
    assert t2.loc["all hard objects", "recovery_ft_mean"] == pytest.approx(np.mean([0.375, 0.0, 0.25]))


def test_hard_objects_and_category_pairing():
    rates = {"rs_can": 0.5, "can_1": 0.0, "jar_0": 0.6, "cup_0": 0.25}
    hard = hard_objects(rates, seen={"rs_can", "cup_0", "can_1"}, threshold=0.3)
    assert hard == {
        "can_1": ["success 0% <= 30%"],
        "jar_0": ["never seen in training"],
        "cup_0": ["success 25% <= 30%"],
    }
    assert set(hard_objects(rates, {"rs_can", "cup_0", "can_1"}, 0.3, include_unseen=False)) == {"can_1", "cup_0"}
    cats = {"can_1": "can", "jar_0": "jar", "cup_0": "cup"}
    eps = {"e0": "can", "e1": "cup", "e2": "can"}
    pairs, notes = pair_sources(list(hard), cats, eps)
    assert [(p["episode"], p["target"]) for p in pairs] == [
        ("e0", "can_1"), ("e2", "can_1"), ("e0", "jar_0"), ("e1", "jar_0"), ("e2", "jar_0"), ("e1", "cup_0")
    ]  # fmt: skip
    assert list(notes) == ["jar_0"]
    pairs, _ = pair_sources(["can_1"], cats, eps, per_object=1)
    assert pairs == [{"episode": "e0", "target": "can_1"}]
    with pytest.raises(ValueError, match="failure_driven.pairing"):
        pair_sources(["can_1"], cats, eps, pairing="nearest")


def test_the_pairing_takes_only_episodes_whose_grasp_the_target_fits():
    cats = {"can_1": "can", "jar_0": "jar"}
    eps = {"e0": "can", "e1": "cup", "e2": "can"}
    fits = {"e0": {"jar_0"}, "e1": {"jar_0"}, "e2": {"can_1", "jar_0"}}
    pairs, notes = pair_sources(["can_1"], cats, eps, per_object=1, fits=fits)
    assert pairs == [{"episode": "e2", "target": "can_1"}] and not notes  # e0 is first, but can_1 does not fit it
    pairs, notes = pair_sources(["can_1", "jar_0"], cats, eps, fits={"e0": set(), "e1": {"jar_0"}})
    assert pairs == [{"episode": "e1", "target": "jar_0"}]
    assert "fits no source episode" in notes["can_1"] and "that it fits" in notes["jar_0"]


def test_each_rescale_mode_is_paired_by_its_own_reports(tmp_path):
    """hard_objects chooses the pairs under each rescale mode from that mode's compatibility reports and lists
    every pair once, with the modes it is paired under; an object no grasp fits at its true size is still
    augmented by the fit-to-grasp variant, and targets.json says under which mode."""
    rollouts = []
    for o, s in (("can_1", False), ("jar_0", False), ("rs_can", True)):
        (f := tmp_path / "base" / "0" / o / "100.parquet").parent.mkdir(parents=True)
        pd.DataFrame([{"seed": 100, "object_id": o, "success": s, "progress": 0.0}]).to_parquet(f)
        rollouts.append(str(f))
    write = lambda name, ep, fitting: (tmp_path / name).write_text(json.dumps({"episode": ep, "fitting": fitting}))  # noqa: E731
    write("p0.json", "e0", ["jar_0"]), write("p1.json", "e1", [])
    write("f0.json", "e0", ["jar_0", "can_1"]), write("f1.json", "e1", ["jar_0"])
    out = tmp_path / "targets.json"
    hard_objects_main([
        "--rollouts", *rollouts, "--pool", '["can_1", "jar_0", "rs_can"]', "--threshold", "0.3",
        "--seen", '["rs_can"]', "--categories", '{"can_1": "can", "jar_0": "jar", "rs_can": "can"}',
        "--episodes", '{"e0": "can", "e1": "jar"}', "--per-object", "1",
        "--compat", str(tmp_path / "p0.json"), str(tmp_path / "p1.json"), "--rescale-mode", "paper",
        "--rescale-compat", json.dumps({"fit": [str(tmp_path / "f0.json"), str(tmp_path / "f1.json")]}),
        "--out", str(out),
    ])  # fmt: skip
    info = json.loads(out.read_text())
    assert info["pairs"] == [
        {"episode": "e0", "target": "can_1", "rescale_modes": ["fit"]},
        {
            "episode": "e0",
            "target": "jar_0",
            "rescale_modes": ["paper"],
        },  # e1 is jar_0's category: not under paper
        {"episode": "e1", "target": "jar_0", "rescale_modes": ["fit"]},
    ]
    can = info["objects"]["can_1"]
    assert (
        can["note"].endswith("not augmented (rescale_mode paper)")
        and can["paired_under"] == ["fit"]
        and "rescale_notes" not in can
    )
    assert info["objects"]["jar_0"]["paired_under"] == ["fit", "paper"]
    assert "that it fits" in info["objects"]["jar_0"]["note"]  # under paper, jar_0 fits no jar episode


def test_the_objects_table_says_what_training_held_of_each_object_whatever_its_split(tmp_path):
    """box_1 is of the library's id split (a shape family) yet no box is trained on; jar_3 is ood (another family)
    of a trained category: targets.json and the report's objects table say so, beside the split."""
    from pose6daug.report.tables import objects_table

    pool = {"rs_can": ("can", "id"), "box_1": ("box", "id"), "jar_3": ("jar", "ood"), "can_1": ("can", "id")}
    rows, files = [], []
    for o, (cat, split) in pool.items():
        (f := tmp_path / "base" / "0" / o / "100.parquet").parent.mkdir(parents=True)
        r = {"seed": 100, "rollout": 0, "object_id": o, "object_category": cat, "object_split": split}
        pd.DataFrame([{**r, "success": o == "rs_can", "progress": 0.0}]).to_parquet(f)
        rows.append(r), files.append(str(f))
    out = tmp_path / "targets.json"
    hard_objects_main([
        "--rollouts", *files, "--pool", json.dumps(list(pool)), "--threshold", "0.3", "--seen", '["rs_can"]',
        "--categories", json.dumps({o: c for o, (c, _) in pool.items()}),
        "--episodes", '{"e0": "can", "e1": "jar"}', "--out", str(out),
    ])  # fmt: skip
    info = json.loads(out.read_text())
    assert info["trained_categories"] == ["can", "jar"]
    table = objects_table(pd.DataFrame(rows), info).set_index("object_id")
    assert table.loc["box_1", ["split", "training"]].tolist() == ["id", "unseen category"]
    assert table.loc["jar_3", ["split", "training"]].tolist() == ["ood", "unseen, trained category"]
    assert table.loc["rs_can", "training"] == "seen object" and not table.loc["rs_can", "hard"]
    assert table.loc["box_1", "hard"] and table.loc["can_1", "training"] == "unseen, trained category"
    # a targets.json from before it recorded the relation: derived from the seen pool objects' categories
    old = {
        **info,
        "objects": {o: {k: v for k, v in d.items() if k != "training"} for o, d in info["objects"].items()},
    }
    del old["trained_categories"]
    assert objects_table(pd.DataFrame(rows), old).loc[lambda t: t.object_id == "box_1", "training"].item() == (
        "unseen category"
    )
    assert set(objects_table(pd.DataFrame(rows))["training"]) == {"-"}  # no failure-driven choice: not known


def test_tables_mean_and_spread_over_seeds():
    rows = _outcomes("base", 0, BASE) + _outcomes("base", 1, BASE) + _outcomes("aug", 0, NEW)
    rows += _outcomes("aug", 1, {**NEW, "b": ("id", [0, 0, 0, 0])})  # seed 1: b does not turn over
    df = pd.DataFrame(rows).assign(seed=0)
    rates = success_rates(
        df.groupby(["policy", "train_seed", "object_id"])
        .agg(success=("success", "mean"), split=("object_split", "first"))
        .reset_index()
    )
    r = rates[(rates.policy == "base") & (rates.train_seed == 0)].iloc[0]
    assert (r["id"], r["ood"], r["average"]) == (0.25, 0.125, 0.1875)
    t1 = table1(df, "base", POLICIES).set_index("policy")
    assert t1.loc["aug", "turnover_mean"] == pytest.approx(0.25)  # 0.5 on seed 0, 0.0 on seed 1
    assert t1.loc["aug", "turnover_std"] == pytest.approx(np.std([0.5, 0.0], ddof=1))
    s = appendix_table(df).set_index("policy")
    assert s.loc["aug", "id_mean"] == pytest.approx((0.5 + 0.375) / 2)
    assert s.loc["base", "id_std"] == 0.0 and s.loc["base", "rollouts"] == 32


def test_the_report_averages_id_success_over_the_id_objects(tmp_path):
    """``id`` is the mean of the ID objects' success rates: not one object's rate, not the pooled rollouts'. Two ID
    objects with different, non-zero rates and unequal rollout counts tell the three apart (through the script the
    rule runs, on rollout tables as rule rollout writes them)."""
    root = tmp_path / "results" / "rollouts" / "base" / "0"
    files = [
        write_rollout(root / "a" / "0.parquet", [1, 0, 0, 0]),  # 0.25
        write_rollout(root / "b" / "0.parquet", [1, 1, 0]),  # 0.67
        write_rollout(root / "c" / "0.parquet", [1, 0], split="ood"),  # 0.5
    ]
    out = tmp_path / "report"
    cmd = [sys.executable, "-m", "pose6daug.report", "--rollouts", *map(str, files), "--base", "base"]
    cmd += ["--policies", json.dumps({"base": POLICIES["base"]}), "--out-dir", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    row = pd.read_csv(out / "appendix_all_episodes.csv").set_index("policy").loc["base"]
    assert row["id_mean"] == pytest.approx((0.25 + 2 / 3) / 2)
    assert row["id_mean"] != pytest.approx(0.25) and row["id_mean"] != pytest.approx(3 / 7)
    assert row["ood_mean"] == 0.5 and row["average_mean"] == pytest.approx(((0.25 + 2 / 3) / 2 + 0.5) / 2)
    assert row["rollouts"] == 9


def test_progress_table_counts_each_stage_over_all_rollouts():
    stages = {  # (grasped, lifted, reached_cabinet, success) per rollout
        ("p", 0): [(1, 1, 1, 1), (1, 1, 0, 0), (1, 0, 0, 0), (0, 0, 0, 0)],
        ("p", 1): [(1, 1, 1, 0), (0, 0, 0, 0), (0, 0, 0, 0), (0, 0, 0, 0)],
    }
    rows = [{"policy": pol, "train_seed": seed, **dict(zip(["grasped", "lifted", "reached_cabinet", "success"],
                                                           map(bool, r), strict=False))}
            for (pol, seed), rs in stages.items() for r in rs]  # fmt: skip
    t = progress_table(pd.DataFrame(rows)).set_index("policy")
    assert t.loc["p", "rollouts"] == 8
    assert t.loc["p", "grasped_mean"] == pytest.approx((0.75 + 0.25) / 2)
    assert t.loc["p", "lifted_mean"] == pytest.approx((0.5 + 0.25) / 2)
    assert t.loc["p", "reached_cabinet_mean"] == pytest.approx(0.25)
    assert t.loc["p", "success_mean"] == pytest.approx(0.125) and t.loc["p", "success_std"] == pytest.approx(
        np.std([0.25, 0.0], ddof=1)
    )
    with pytest.raises(ValueError, match="task-progress columns"):
        progress_table(pd.DataFrame(rows).drop(columns=["lifted"]))


def test_table1_counts_and_intervals_behind_each_cell():
    # two training seeds; aug's seed 1 does not turn b over
    df = pd.concat([_rows("base", 0, BASE), _rows("base", 1, BASE), _rows("aug", 0, NEW),
                    _rows("aug", 1, {**NEW, "b": ("id", [0, 0, 0, 0])})], ignore_index=True)  # fmt: skip
    t1 = table1(df, "base", POLICIES).set_index("policy")
    base_failures = int((~df[df["policy"] == "base"]["success"]).sum())
    assert base_failures == 26 and (t1["failure_success_n"] == base_failures).all()
    assert (t1.loc["aug", "failure_success_ci_lo"], t1.loc["aug", "failure_success_ci_hi"]) == wilson(5, 26)
    assert t1.loc["aug", "average_n"] == 32
    # the mean of the ID and OOD rates, each over its split's pooled rollouts
    ks = [int(df[(df["policy"] == "aug") & (df["object_split"] == s)]["success"].sum()) for s in ("id", "ood")]
    ns = [int(((df["policy"] == "aug") & (df["object_split"] == s)).sum()) for s in ("id", "ood")]
    assert (t1.loc["aug", "average_ci_lo"], t1.loc["aug", "average_ci_hi"]) == stratified_wilson(ks, ns)
    # turnover is over objects: b and c never succeed under base, on each of the two seeds; b turns over once
    assert t1.loc["aug", "turnover_n"] == 4 and t1.loc["base", "turnover_n"] == 0
    assert (t1.loc["aug", "turnover_ci_lo"], t1.loc["aug", "turnover_ci_hi"]) == wilson(1, 4)
    # aug (the Pose6DAug policy) minus base on the 26 failure episodes: 5 discordant pairs, all aug's
    assert np.isnan(t1.loc["aug", "diff_vs_primary"]) and np.isnan(t1.loc["aug", "p_mcnemar"])
    r = t1.loc["base"]
    assert r["diff_vs_primary"] == pytest.approx(5 / 26) and r["p_mcnemar"] == pytest.approx(mcnemar_exact(5, 0))
    assert r["diff_ci_lo"] <= r["diff_vs_primary"] <= r["diff_ci_hi"]
    for col in ("failure_success", "average", "turnover"):
        lo, m, hi = t1.loc["aug", [f"{col}_ci_lo", f"{col}_mean", f"{col}_ci_hi"]]
        assert lo <= m <= hi


def test_table2_intervals_and_paired_recovery():
    df = pd.concat([_rows("base", s, BASE) for s in (0, 1)] + [_rows("ft", 0, NEW)], ignore_index=True)
    df = pd.concat([df, _rows("ft", 1, {**NEW, "b": ("id", [1, 1, 0, 0])})], ignore_index=True)
    t2 = table2(df, "base", ["b", "c", "d"], POLICIES).set_index("object_id")
    assert t2.loc["b", "base_n"] == 8 and t2.loc["all hard objects", "ft_n"] == 24
    assert (t2.loc["b", "ft_ci_lo"], t2.loc["b", "ft_ci_hi"]) == wilson(3, 8)
    assert (t2.loc["all hard objects", "base_ci_lo"], t2.loc["all hard objects", "base_ci_hi"]) == wilson(2, 24)
    # b: ft succeeds on 3 of the 8 paired rollouts base fails, at 2 of its 4 placements (both seeds share them):
    # 2 placements one way, 2/2^2; all hard objects: b's 2 and d's second placement, 2/2^3
    assert t2.loc["b", "recovery_ft_n"] == 8 and t2.loc["b", "recovery_ft_p"] == pytest.approx(2 / 2**2)
    assert t2.loc["all hard objects", "recovery_ft_p"] == pytest.approx(2 / 2**3)
    assert t2.loc["c", "recovery_ft_p"] == 1.0
    for col in ("base", "ft", "recovery_ft"):
        lo, m, hi = (t2[f"{col}_{s}"].to_numpy() for s in ("ci_lo", "mean", "ci_hi"))
        assert (lo <= m + 1e-12).all() and (m <= hi + 1e-12).all(), col


def test_appendix_and_progress_intervals_pool_the_rollouts():
    df = pd.concat([_rows("base", 0, BASE), _rows("base", 1, BASE)], ignore_index=True)
    s = appendix_table(df).set_index("policy").loc["base"]
    assert (s["id_n"], s["ood_n"], s["average_n"]) == (16, 16, 32)
    assert (s["id_ci_lo"], s["id_ci_hi"]) == wilson(4, 16) and (s["ood_ci_lo"], s["ood_ci_hi"]) == wilson(2, 16)
    assert (s["average_ci_lo"], s["average_ci_hi"]) == stratified_wilson([4, 2], [16, 16])
    rows = [{"policy": "p", "train_seed": seed, "grasped": g, "lifted": False, "reached_cabinet": False,
             "success": False} for seed, gs in ((0, [1, 1, 1, 0]), (1, [1, 0, 0, 0])) for g in map(bool, gs)]  # fmt: skip
    t = progress_table(pd.DataFrame(rows)).set_index("policy").loc["p"]
    assert t["grasped_n"] == 8 and (t["grasped_ci_lo"], t["grasped_ci_hi"]) == wilson(4, 8)
    assert t["success_ci_lo"] == 0.0 and t["success_ci_hi"] == pytest.approx(wilson(0, 8)[1])


def test_primary_policies_use_the_pose6daug_method():
    assert uses_method(["original", "pose6daug"], "pose6daug") and uses_method(["hard_pose6daug"], "pose6daug")
    assert not uses_method(["original", "hard_mimicgen"], "pose6daug") and not uses_method([], "pose6daug")
    assert primaries(POLICIES) == ["aug", "ft"] and primaries(POLICIES, tuned=True) == ["ft"]


def test_markdown_rate_cells_read_mean_std_and_interval():
    t = pd.DataFrame({"policy": ["p"], "x_mean": [0.45], "x_std": [0.05], "x_ci_lo": [0.3], "x_ci_hi": [0.61],
                      "x_n": [20], "p_mcnemar": [0.0123456], "rollouts": [20.0]})  # fmt: skip
    header, _, row = _md(t).splitlines()
    assert header == "| policy | x | n | p_mcnemar | rollouts |"
    assert row == "| p | 0.45 ± 0.05 [0.30, 0.61] | 20 | 0.0123 | 20 |"


def test_the_report_writes_paired_comparisons(tmp_path):
    """comparisons.csv through the script the rule runs: the Pose6DAug policies against the base policy and the
    other policies of their regime, on the base policy's failure episodes and the hard object b."""
    outcomes = {  # policy -> {object: outcomes}; base: a 0.5 (not hard), b 0.0 (hard)
        "base": {"a": [1, 1, 0, 0], "b": [0, 0, 0, 0]},
        "aug": {"a": [1, 1, 1, 0], "b": [1, 0, 0, 0]},
        "mg": {"a": [0, 1, 1, 0], "b": [0, 0, 0, 1]},
        "ft": {"a": [1, 1, 0, 0], "b": [1, 1, 0, 0]},
    }
    root = tmp_path / "results" / "rollouts"
    files = [
        write_rollout(root / p / "0" / o / "0.parquet", r) for p, objs in outcomes.items() for o, r in objs.items()
    ]
    policies = {**POLICIES, "mg": {"dataset": "mg", "sources": ["original", "mimicgen"], "init": None}}
    out = tmp_path / "report"
    cmd = [sys.executable, "-m", "pose6daug.report", "--rollouts", *map(str, files), "--base", "base"]
    cmd += ["--policies", json.dumps(policies), "--out-dir", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    cmp = pd.read_csv(out / "comparisons.csv")
    assert list(cmp.columns) == ["a", "b", "scope", "n_pairs", "rate_a", "rate_b", "diff", "ci_lo", "ci_hi",
                                 "seed_ci_lo", "seed_ci_hi", "train_seeds", "a_only", "b_only", "p_mcnemar",
                                 "placements", "cluster_ci_lo", "cluster_ci_hi", "p_placement"]  # fmt: skip
    scopes = ["failure episodes", "object b", "all hard objects"]
    pairs = [("aug", "base"), ("aug", "mg"), ("ft", "base")]
    assert list(zip(cmp["a"], cmp["b"], cmp["scope"], strict=False)) == [
        (a, b, s) for a, b in pairs for s in scopes
    ]
    c = cmp.set_index(["a", "b", "scope"])
    r = c.loc[("aug", "base", "failure episodes")]  # base failed a/2, a/3, b/0..3; aug solves a/2 and b/0
    assert (r["n_pairs"], r["a_only"], r["b_only"], r["p_mcnemar"]) == (6, 2, 0, 0.5)
    assert r["rate_a"] == pytest.approx(2 / 6) and r["ci_lo"] <= r["diff"] <= r["ci_hi"]
    r = c.loc[("aug", "mg", "object b")]  # one success each, on different placements
    assert (r["n_pairs"], r["a_only"], r["b_only"], r["diff"], r["p_mcnemar"]) == (4, 1, 1, 0.0, 1.0)
    r = c.loc[("ft", "base", "all hard objects")]
    assert (r["n_pairs"], r["a_only"], r["b_only"], r["rate_a"], r["rate_b"]) == (4, 2, 0, 0.5, 0.0)
    t1 = pd.read_csv(out / "table1_failure_episodes.csv").set_index("policy")
    assert t1.loc["base", "diff_vs_primary"] == pytest.approx(2 / 6) and t1.loc["mg", "p_mcnemar"] == 1.0
    assert (t1["failure_success_n"] == 6).all()
    md = (out / "policies.md").read_text()
    assert "## Paired comparisons" in md and "| aug | base | failure episodes | 6 | 0.33 | 0.00 | 0.33 [" in md
    assert "aug − policy" in md and "Wilson 95% interval" in md


@pytest.mark.slow
def test_workflow_rollouts_and_report(workflow_run):
    """The workflow's rollouts and report, with the scripted expert (``kind: expert``) among the policies: its
    successes must come through the tables as non-zero rates, so the checks here do not compare zeros."""
    wd = workflow_run["dir"] / "results"
    df = pd.read_parquet(wd / "rollouts" / "base" / "0" / "box_0" / "0.parquet")
    assert len(df) == 1 and df["steps"].iloc[0] <= 400 and df["object_id"].iloc[0] == "box_0"
    assert (wd / "rollouts" / "base" / "0" / "box_0" / "0_rollout0.mp4").stat().st_size > 0
    summary = pd.read_csv(wd / "report" / "appendix_all_episodes.csv").set_index("policy")
    assert set(summary.index) == {"base", "swap", "hard_ft", "expert"}
    for policy in ("base", "expert"):
        rolled = pd.concat(
            pd.read_parquet(p) for p in sorted((wd / "rollouts" / policy / "0").glob("*/*.parquet"))
        )
        # ID success averages the ID objects' rates (box_0 and rs_can), one training seed here
        rates = rolled.groupby("object_id").agg(success=("success", "mean"), split=("object_split", "first"))
        id_rates = rates.loc[rates["split"] == "id", "success"]
        assert sorted(id_rates.index) == ["box_0", "rs_can"]
        assert summary.loc[policy, "id_mean"] == pytest.approx(id_rates.mean())
        assert summary.loc[policy, "id_n"] == len(rolled)
        progress = pd.read_csv(wd / "report" / "progress_all_episodes.csv").set_index("policy")
        assert progress.loc[policy, "grasped_mean"] == rolled["grasped"].mean()
        assert (rolled["lifted"] <= rolled["grasped"]).all()
        assert (rolled["success"] <= rolled["reached_cabinet"]).all()
    assert summary.loc["expert", "id_mean"] == 1.0  # the oracle succeeds on both objects
    assert summary.loc["expert", "id_ci_lo"] > 0


@pytest.mark.slow
def test_workflow_failure_driven_targets_reach_the_hard_dataset(workflow_run):
    import json

    wd = workflow_run["dir"] / "results"
    info = json.loads((wd / "hard" / "targets.json").read_text())
    base = pd.concat([pd.read_parquet(p) for p in (wd / "rollouts" / "base" / "0").glob("*/0.parquet")])
    rates = base.groupby("object_id")["success"].mean()
    # rs_can is never seen in training (the only episode shows box_0); box_0 is hard only if the base fails on it
    assert "never seen in training" in info["objects"]["rs_can"]["reasons"]
    assert ("box_0" in info["hard"]) == (rates["box_0"] <= 0.3)
    assert info["objects"]["rs_can"]["note"].startswith("no source episode of category 'can'")
    fits = json.loads((wd / "compat" / "t000.json").read_text())["fitting"]  # only targets that fit its grasp
    paired = [o for o in info["hard"] if o in fits]
    assert [(p["episode"], p["target"]) for p in info["pairs"]] == [("t000", o) for o in paired]
    assert all("fits no source episode" in info["objects"][o]["note"] for o in info["hard"] if o not in fits)
    sources = json.loads((wd / "datasets" / "hard" / "sources.json").read_text())
    assert [r["folder"] for r in sources["episodes"]] == [f"results/augmented/t000/{o}/0" for o in paired]
    t2 = pd.read_csv(wd / "report" / "table2_hard_objects.csv")
    assert list(t2["object_id"]) == info["hard"] + ["all hard objects"]
    t1 = pd.read_csv(wd / "report" / "table1_failure_episodes.csv").set_index("policy")
    assert set(t1.index) == {"base", "swap"}  # hard_ft continues from base: Table 2
    assert t1.loc["base", "failure_episodes"] == (~base["success"]).sum()


def test_table2_shows_the_experts_ceiling_next_to_each_hard_object():
    pol = {**POLICIES, "expert": {"kind": "expert", "dataset": None, "sources": [], "init": None}}
    expert = {"b": ("id", [1, 1, 1, 1]), "c": ("ood", [0, 0, 0, 0]), "d": ("ood", [1, 1, 0, 1])}
    df = pd.concat([_rows("base", 0, BASE), _rows("ft", 0, NEW), _rows("expert", 0, expert)], ignore_index=True)
    t2 = table2(df, "base", ["b", "c", "d"], pol).set_index("object_id")
    assert list(t2.columns[:6]) == ["base_mean", "base_std", "base_ci_lo", "base_ci_hi", "base_n", "expert_mean"]
    assert (t2.loc["b", "expert_mean"], t2.loc["c", "expert_mean"], t2.loc["d", "expert_mean"]) == (1.0, 0.0, 0.75)
    assert "recovery_expert_mean" not in t2.columns  # a ceiling, not a recovery
    assert "expert_mean" not in table2(df[df["policy"] != "expert"], "base", ["b"], pol).columns


def test_an_object_the_expert_cannot_do_is_no_target_and_table1_scores_the_never_solved_objects(tmp_path):
    """Selection (hard_objects): the base's rollouts at the selection placements mark the hard objects; one the
    scripted expert never does is undoable (no target), and the doable objects the base never solved are Table 1's
    failure objects, scored on the evaluation rollouts."""
    sel = tmp_path / "sel" / "results" / "rollouts"
    base = {"a": [1, 1, 0, 0], "b": [0, 0, 0, 0], "c": [0, 0, 0, 0], "d": [1, 0, 0, 0]}
    expert = {"a": [1, 1, 1, 1], "b": [1, 1, 0, 1], "c": [0, 0, 0, 0], "d": [1, 1, 1, 1]}
    files = [write_rollout(sel / "base" / "0" / o / "100.parquet", r, seed=100) for o, r in base.items()]
    ex = [write_rollout(sel / "expert" / "0" / o / "100.parquet", r, seed=100) for o, r in expert.items()]
    out = tmp_path / "targets.json"
    cmd = [sys.executable, "-m", "pose6daug.report.hard_objects", "--rollouts", *map(str, files),
           "--expert-rollouts", *map(str, ex), "--pool", json.dumps(list(base)), "--threshold", "0.3",
           "--include-unseen", "0", "--seen", json.dumps(["a"]), "--categories", json.dumps(dict.fromkeys(base, "x")),
           "--episodes", json.dumps({"e0": "x"}), "--out", str(out)]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    info = json.loads(out.read_text())
    assert info["hard"] == ["b", "d"] and info["undoable"] == ["c"] and info["never_solved"] == ["b"]
    assert info["objects"]["c"]["doable"] is False and info["objects"]["b"]["expert_success"] == 0.75
    assert info["rollout_seeds"] == [100]
    # Table 1 on the evaluation rollouts (fresh placements): the never-solved objects' success, by policy
    df = pd.concat([_rows("base", 0, BASE), _rows("aug", 0, NEW)], ignore_index=True)
    t1 = table1(df, "base", POLICIES, info["never_solved"]).set_index("policy")
    assert (
        t1.loc["base", "failure_objects_success_mean"] == 0.0
        and t1.loc["aug", "failure_objects_success_mean"] == 0.25
    )
    assert t1.loc["aug", "failure_objects_success_n"] == 4 and t1.loc["base", "fo_diff_vs_primary"] == 0.25
    assert list(t1.columns).index("failure_objects_success_mean") < list(t1.columns).index("failure_success_mean")


def test_the_ablation_table_puts_each_arm_against_the_control_on_the_hard_and_seen_objects(tmp_path):
    from pose6daug.report.ablation import ablation_markdown, ablation_table

    rows = {  # arm -> {object: outcomes}; hard: b; seen control: a
        "ctl": {"a": [1, 1, 0, 0], "b": [0, 0, 0, 0]},
        "arm": {"a": [1, 0, 0, 0], "b": [1, 1, 1, 0]},
    }
    df = pd.concat([_rows(p, s, {o: ("id", r) for o, r in objs.items()}) for p, objs in rows.items() for s in (0, 1)],
                   ignore_index=True)  # fmt: skip
    t = ablation_table(df, ["ctl", "arm"], "ctl", ["b"], ["a"], {"arm": {"sources": ["hard_pose6daug"]}})
    r = t.set_index(["arm", "scope"])
    assert r.loc[("arm", "hard objects"), "success"] == 0.75 and r.loc[("arm", "hard objects"), "n"] == 8
    assert r.loc[("arm", "hard objects"), "diff_vs_control"] == 0.75
    assert r.loc[("arm", "seen controls"), "diff_vs_control"] == -0.25
    assert np.isnan(r.loc[("ctl", "hard objects"), "diff_vs_control"])
    md = ablation_markdown(t, "ctl", {"arm": "the swap"})
    assert "| arm | the swap | 0.75 [" in md and "+0.75 [" in md
