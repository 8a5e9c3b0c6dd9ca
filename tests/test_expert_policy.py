"""The oracle of the evaluation path: the scripted expert as a policy (``kind: expert``) goes through exactly the
commands the trained policies go through (rule train's, rule rollout's, rule report's) and must come out
succeeding.  A rollout loop, success check, table or report that loses successes fails here."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest

N = 10


def _run(*args: str) -> None:
    proc = subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]


@pytest.fixture(scope="module")
def expert_report(object_dir, tmp_path_factory):
    root = tmp_path_factory.mktemp("expert")
    policy = root / "policies" / "expert" / "0"
    _run("pose6daug.learn.train", "--policy", "expert", "--seed", "0", "--out", str(policy))
    table = root / "rollouts" / "expert" / "0" / "box_0" / "0.parquet"
    params = {"n": N, "horizon": 500, "videos": 0, "width": 64, "height": 64}
    _run("pose6daug.learn.rollout", "--policy", str(policy), "--object", str(object_dir), "--seed", "0",
         "--params", json.dumps(params), "--out", str(table))  # fmt: skip
    meta = {"expert": {"kind": "expert", "dataset": None, "sources": [], "init": None}}
    _run("pose6daug.report", "--rollouts", str(table), "--base", "expert", "--policies", json.dumps(meta),
         "--out-dir", str(root / "report"))  # fmt: skip
    return pd.read_parquet(table), root / "report"


def test_the_expert_policy_succeeds_through_the_rollout_and_report_path(expert_report):
    df, report = expert_report
    assert len(df) == N and df["placement_seed"].nunique() == N  # N distinct placements
    assert df["success"].mean() >= 0.9, df[["rollout", "success", "steps", "stop"]]
    assert (df.loc[df["success"], "stop"] == "success").all()
    assert (df["grasped"] & df["lifted"] & df["reached_cabinet"])[df["success"]].all()
    appendix = pd.read_csv(report / "appendix_all_episodes.csv").set_index("policy").loc["expert"]
    assert appendix["id_mean"] == pytest.approx(df["success"].mean()) and appendix["rollouts"] == N
    assert appendix["id_ci_lo"] <= appendix["id_mean"] <= appendix["id_ci_hi"]
    progress = pd.read_csv(report / "progress_all_episodes.csv").set_index("policy").loc["expert"]
    assert progress["success_mean"] == pytest.approx(df["success"].mean())


def test_the_expert_policy_record_trains_nothing(tmp_path):
    out = tmp_path / "expert"
    _run("pose6daug.learn.train", "--policy", "expert", "--out", str(out))
    rec = json.loads((out / "train.json").read_text())
    assert rec["policy"] == "expert" and rec["dataset"] is None and not (out / "checkpoint.pt").exists()
    proc = subprocess.run(
        [sys.executable, "-m", "pose6daug.learn.train", "--policy", "gr00t_flow", "--out", str(tmp_path / "x")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and "needs --dataset and --repo-id" in proc.stderr


@pytest.mark.parametrize("policy", ["expert", "base"])
def test_rollouts_through_the_lean_step_are_env_steps(policy, expert_report, workflow_run, object_dir,
                                                               tmp_path, monkeypatch):  # fmt: skip
    """The same rollouts (the expert's, and the test preset's trained policy, which sees rendered views) stepped
    through robosuite's ``env.step`` and through :func:`pose6daug.sim.osc.env_step` are the same rollouts: success,
    steps, why they stopped, how far they got and where the object ends, exactly."""
    from pose6daug.core.settings import RolloutParams
    from pose6daug.learn import rollout

    root = expert_report[1].parent if policy == "expert" else workflow_run["dir"] / "results"
    params = RolloutParams.from_dict({"n": 2, "horizon": 300, "videos": 0, "width": 64, "height": 64})
    compiled = rollout.run_rollouts(
        root / "policies" / policy / "0", object_dir, 3, params, tmp_path / "a.parquet"
    )
    monkeypatch.setattr(rollout, "env_step", lambda env: env.step)
    stepped = rollout.run_rollouts(root / "policies" / policy / "0", object_dir, 3, params, tmp_path / "b.parquet")
    cols = ["success", "steps", "stop", "grasped", "lifted", "reached_cabinet", "max_lift_m", "final_object_xyz"]
    pd.testing.assert_frame_equal(compiled[cols], stepped[cols], check_exact=True)
    if policy == "expert":
        assert compiled["success"].all()
