"""Grasp-aware perturbations (``swap.perturbation: feasible``): the screen of the candidate poses never rejects a
pose the full grasp checks pass, every drawn pose passes them, and the draw is seeded."""

from __future__ import annotations

import numpy as np
import pytest

from pose6daug.core.settings import SwapParams
from pose6daug.swap.plan import feasible_poses, grasp_checks, load_pair, plan_pose, plan_target

pytestmark = pytest.mark.slow


def _pair(workflow_run, target: str, params: SwapParams):
    wd = workflow_run["dir"] / "results"
    return load_pair(
        wd / "episodes" / "t000", wd / "poses" / "t000", wd / "objects" / target, params, frames=False
    )


@pytest.mark.parametrize("mode", ["paper", "fit"])
def test_the_screen_rejects_only_what_the_grasp_checks_reject(workflow_run, mode):
    """Every candidate cell's centre, screened and then put through the full checks: a cell the screen rejects is
    rejected by them too (no lost coverage), and the screen's reasons are theirs, but for the pads, whose screen is a
    lower bound of the distance.  The box turned across the fingers fails by width, as it does in full."""
    params = SwapParams(rescale_mode=mode, flip_prob=0.5, pose_grid=(12, 3))
    pair = _pair(workflow_run, "box_0", params)
    grid, candidates, pen_src = feasible_poses(pair, params)
    assert len(candidates) == grid.size == 12 * 2 * len(grid.shifts)
    full = []
    for c in candidates:
        plan = plan_pose(pair, params, (c["yaw_rad"], c["flip"], c["shift_m"]))
        reasons, _ = grasp_checks(plan, params, pen_src)
        checks = sorted({r.split(":", 1)[0] for r in reasons})
        full.append(checks)
        if not c["feasible"]:
            assert checks, c  # never a wrong rejection
            assert set(c["rejected_by"]) <= set(checks), (c, checks)
        else:
            assert set(checks) <= {"pads"}, (c, checks)
    passing = [not f for f in full]
    assert any(passing) and not all(passing)  # some turns of the box fit and some do not


def test_every_drawn_pose_passes_where_uniform_draws_are_rejected(workflow_run):
    """Over seeds, the uniform draw of the box's yaw is rejected for some (its long side across the fingers), while
    the draw among the feasible poses passes the full checks for every one; the same seed gives the same pose, and
    the record says how it was drawn."""
    feasible, uniform = SwapParams(), SwapParams(perturbation="uniform")
    pair = _pair(workflow_run, "box_0", feasible)
    pair_u = _pair(workflow_run, "box_0", uniform)
    seeds = range(12)
    plans = [plan_target(None, None, None, s, feasible, pair=pair) for s in seeds]
    rejected_uniform = [
        bool(grasp_checks(plan_target(None, None, None, s, uniform, pair=pair_u), uniform)[0]) for s in seeds
    ]
    assert any(rejected_uniform)
    for p in plans:
        assert grasp_checks(p, feasible)[0] == []
        assert p.record["draw"]["mode"] == "feasible" and p.record["draw"]["feasible"] > 0
        off = (p.record["yaw_rad"] - p.record["draw"]["cell"]["yaw_rad"] + np.pi) % (2 * np.pi) - np.pi
        assert abs(off) <= np.deg2rad(7.5) + 1e-9  # within its cell (24 cells of 15 degrees)
    again = plan_target(None, None, None, 3, feasible, pair=_pair(workflow_run, "box_0", feasible))
    np.testing.assert_array_equal(again.vertices, plans[3].vertices)
    assert len({round(p.record["yaw_rad"], 9) for p in plans}) > 2  # not one pose for every seed


def test_a_pair_with_no_feasible_pose_is_reported_as_such(workflow_run):
    """With a penetration bound nothing can meet, no candidate passes: the plan is rejected, and its reason says
    that no perturbation fits, with the counts per check."""
    params = SwapParams(max_penetration_m=-1.0)
    plan = plan_target(None, None, None, 0, params, pair=_pair(workflow_run, "box_0", params))
    reasons = grasp_checks(plan, params)[0]
    assert plan.record["draw"]["feasible"] == 0
    counts = plan.record["draw"]["rejected_by"]
    assert (
        counts["penetration"] >= 1 and counts["penetration"] + counts["width"] >= plan.record["draw"]["candidates"]
    )
    assert any("no perturbation fits (0 of" in r for r in reasons), reasons
