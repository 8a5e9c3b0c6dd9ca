"""Rollout metrics on hand-made outcome tables with known answers, and rollouts through the workflow."""

import numpy as np
import pandas as pd
import pytest

from pose6daug.metrics import class_recovery, success_rates, table, turnover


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


def test_turnover_counts_never_succeeded_objects_that_now_succeed():
    base = pd.Series({"a": 0.5, "b": 0.0, "c": 0.0, "d": 0.25})
    new = pd.Series({"a": 0.75, "b": 0.25, "c": 0.0, "d": 0.5})
    assert turnover(base, new) == 0.5  # b turned over, c did not
    assert turnover(pd.Series({"a": 1.0}), pd.Series({"a": 1.0})) is None


def test_class_recovery_on_hard_objects():
    base = pd.Series({"a": 0.5, "b": 0.0, "c": 0.0, "d": 0.25})
    new = pd.Series({"a": 0.75, "b": 0.25, "c": 0.0, "d": 0.5})
    rc = class_recovery(base, new, 0.3)
    assert set(rc.index) == {"b", "c", "d"}  # a (50%) is not hard
    assert rc.loc["b", "recovery"] == 0.25 and rc.loc["c", "recovery"] == 0.0 and rc.loc["d", "recovery"] == 0.25


def test_table_means_and_spreads_over_seeds():
    rows = _outcomes("base", 0, BASE) + _outcomes("base", 1, BASE) + _outcomes("aug", 0, NEW)
    rows += _outcomes("aug", 1, {**NEW, "b": ("id", [0, 0, 0, 0])})  # seed 1: b does not turn over
    df = pd.DataFrame(rows)
    rates = success_rates(
        df.groupby(["policy", "train_seed", "object_id"])
        .agg(success=("success", "mean"), split=("object_split", "first"))
        .reset_index()
    )
    r = rates[(rates.policy == "base") & (rates.train_seed == 0)].iloc[0]
    assert (r["id"], r["ood"], r["average"]) == (0.25, 0.125, 0.1875)
    summary, recovery = table(df, "base")
    s = summary.set_index("policy")
    assert s.loc["aug", "turnover_mean"] == pytest.approx(0.25)  # 0.5 on seed 0, 0.0 on seed 1
    assert s.loc["aug", "turnover_std"] == pytest.approx(np.std([0.5, 0.0], ddof=1))
    assert s.loc["aug", "id_mean"] == pytest.approx((0.5 + 0.375) / 2)
    assert s.loc["base", "id_std"] == 0.0
    assert set(recovery["object_id"]) == {"b", "c", "d"}


@pytest.mark.slow
def test_workflow_rollouts_and_report(workflow_run):
    wd = workflow_run["dir"] / "results"
    df = pd.read_parquet(wd / "rollouts" / "base" / "0" / "box_0" / "0.parquet")
    assert len(df) == 1 and df["steps"].iloc[0] <= 40 and df["object_id"].iloc[0] == "box_0"
    assert (wd / "rollouts" / "base" / "0" / "box_0" / "0_rollout0.mp4").stat().st_size > 0
    summary = pd.read_csv(wd / "report" / "policies_success.csv").set_index("policy")
    assert set(summary.index) == {"base", "ft"}
    assert summary.loc["base", "id_mean"] == df["success"].mean()
