"""The report's interval estimates and paired tests, against hand-computed answers."""

import numpy as np
import pandas as pd
import pytest

from pose6daug.report.stats import (
    compare,
    mcnemar_exact,
    paired_bootstrap,
    paired_units,
    placement_test,
    stratified_wilson,
    two_way_bootstrap,
    wilson,
)


def test_wilson_matches_known_intervals():
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    assert wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    assert wilson(1, 2) == pytest.approx((0.0945, 0.9055), abs=1e-4)
    assert all(np.isnan(wilson(0, 0)))


def test_the_interval_of_a_mean_of_rates_holds_the_mean_when_the_pooled_one_does_not():
    assert stratified_wilson([3], [10]) == pytest.approx(wilson(3, 10))
    assert stratified_wilson([3, 5], [10, 0]) == pytest.approx(wilson(3, 10))  # an empty stratum is left out
    # ID 70 of 180 and OOD 3 of 60 (a bench-like split): the average of the rates is 0.219, the pooled rate 0.304
    mean = (70 / 180 + 3 / 60) / 2
    lo, hi = stratified_wilson([70, 3], [180, 60])
    assert lo < mean < hi and not wilson(73, 240)[0] < mean < wilson(73, 240)[1]
    # by hand, a small uncertain stratum beside a large sure one: var = (0.05 * 0.95 / 100 + 0.5 * 0.5 / 10) / 4,
    # n_eff = p (1 - p) / var with p = 0.275: 31.3 of the 110 trials
    n_eff = 0.275 * 0.725 / ((0.05 * 0.95 / 100 + 0.5 * 0.5 / 10) / 4)
    assert n_eff < 110 and stratified_wilson([5, 5], [100, 10]) == pytest.approx(wilson(0.275 * n_eff, n_eff))
    assert stratified_wilson([0, 0], [8, 8]) == pytest.approx(wilson(0, 16))  # no variance: all the trials
    assert all(np.isnan(stratified_wilson([], [])))


def test_the_effective_size_of_a_mean_of_rates_never_exceeds_its_trials():
    """ID 9 of 10 and OOD 1 of 10: p = 0.5 with a variance of the mean that a Wilson interval reads as 55.6
    trials, where there are 20."""
    assert stratified_wilson([9, 1], [10, 10]) == pytest.approx(wilson(10, 20))
    # 4 of 16 and 2 of 16: 32.8 effective trials by the formula, 32 behind it
    assert stratified_wilson([4, 2], [16, 16]) == pytest.approx(wilson(0.1875 * 32, 32))


def test_mcnemar_exact_is_the_binomial_test_on_discordant_pairs():
    assert mcnemar_exact(8, 1) == pytest.approx(2 * (1 + 9) / 2**9)  # 2 P(X <= 1), X ~ Bin(9, 1/2) = 0.0390625
    assert mcnemar_exact(1, 8) == mcnemar_exact(8, 1)
    assert mcnemar_exact(5, 0) == pytest.approx(2 / 2**5)
    assert mcnemar_exact(3, 3) == 1.0 and mcnemar_exact(0, 0) == 1.0


def _rollouts(policy, outcomes, train_seed=0, obj="o", seed=0):
    return pd.DataFrame(
        {"policy": policy, "train_seed": train_seed, "object_id": obj, "seed": seed,
         "rollout": range(len(outcomes)), "success": [bool(s) for s in outcomes]}
    )  # fmt: skip


def test_pairs_are_matched_by_placement_not_by_counts_or_row_order():
    a = _rollouts("a", [1, 1, 0, 0])
    same = pd.concat([a, _rollouts("b", [1, 1, 0, 0])])
    crossed = pd.concat([a, _rollouts("b", [0, 0, 1, 1]).iloc[::-1]])  # same successes, other placements
    r = compare(same, "a", "b")
    assert (r["n_pairs"], r["a_only"], r["b_only"], r["diff"], r["p_mcnemar"]) == (4, 0, 0, 0.0, 1.0)
    r = compare(crossed, "a", "b")
    assert (r["n_pairs"], r["a_only"], r["b_only"], r["rate_a"], r["rate_b"]) == (4, 2, 2, 0.5, 0.5)
    # another job seed or training seed is another placement or pairing: not paired
    other = pd.concat([a, _rollouts("b", [1, 1, 0, 0], seed=1), _rollouts("b", [1, 1, 0, 0], train_seed=1)])
    assert len(paired_units(other, "a", "b")) == 0 and compare(other, "a", "b")["n_pairs"] == 0


def test_compare_keeps_only_the_scope():
    df = pd.concat([_rollouts("a", [1, 1, 1, 0]), _rollouts("b", [0, 0, 1, 0]), _rollouts("a", [1, 0], obj="x"),
                    _rollouts("b", [1, 1], obj="x")])  # fmt: skip
    assert compare(df, "a", "b")["n_pairs"] == 6
    r = compare(df, "a", "b", pd.DataFrame({"object_id": ["o"]}))
    assert (r["n_pairs"], r["a_only"], r["b_only"], r["diff"]) == (4, 2, 0, 0.5)
    failed = df[(df["policy"] == "b") & ~df["success"]][["train_seed", "object_id", "seed", "rollout"]]
    r = compare(df, "a", "b", failed)
    assert (r["n_pairs"], r["rate_a"], r["rate_b"]) == (3, 2 / 3, 0.0)


def test_paired_bootstrap_is_deterministic_covers_the_difference_and_narrows_with_more_units():
    rng = np.random.default_rng(3)
    a, b = (rng.random(60) < 0.6).astype(int), (rng.random(60) < 0.4).astype(int)
    groups = np.repeat([0, 1, 2], 20)
    first = paired_bootstrap(a, b, groups, seed=7)
    assert first == paired_bootstrap(a, b, groups, seed=7)
    diff, lo, hi = first
    assert diff == pytest.approx(a.mean() - b.mean()) and lo < diff < hi
    # each training seed's units repeated ten times: the same difference, a narrower interval
    big = [np.concatenate([np.tile(x[groups == g], 10) for g in range(3)]) for x in (a, b)]
    d10, lo10, hi10 = paired_bootstrap(big[0], big[1], np.repeat([0, 1, 2], 200))
    assert d10 == pytest.approx(diff) and lo10 < d10 < hi10 and hi10 - lo10 < 0.6 * (hi - lo)
    assert all(np.isnan(paired_bootstrap(np.array([]), np.array([]), np.array([]))))


def test_paired_bootstrap_resamples_training_seeds_first():
    # seed 0: a always wins; seed 1: a tie everywhere.  Drawing seed 1 twice (probability 1/4) gives 0, seed 0
    # twice gives 1: the interval spans [0, 1], where a bootstrap of the pooled units would stay near 0.5
    a, b, groups = np.r_[np.ones(50), np.zeros(50)], np.zeros(100), np.repeat([0, 1], 50)
    assert paired_bootstrap(a, b, groups) == (0.5, 0.0, 1.0)


def test_paired_bootstrap_with_one_training_seed_is_the_plain_paired_bootstrap():
    rng = np.random.default_rng(0)
    a, b = (rng.random(400) < 0.5).astype(int), (rng.random(400) < 0.3).astype(int)
    diff, lo, hi = paired_bootstrap(a, b, np.zeros(400, int), n_boot=4000)
    d = a - b
    rs = np.random.default_rng(1).integers(0, 400, size=(4000, 400))
    plain = np.percentile(d[rs].mean(axis=1), [2.5, 97.5])
    assert (lo, hi) == pytest.approx(tuple(plain), abs=0.01)
    assert (hi - lo) / 2 == pytest.approx(1.96 * d.std(ddof=1) / np.sqrt(400), rel=0.1)


def test_holm_adjusts_a_family_step_down():
    from pose6daug.report.stats import holm

    # by hand: sorted 0.01, 0.02, 0.04 -> 3 * 0.01, max(0.03, 2 * 0.02), max(0.04, 1 * 0.04)
    np.testing.assert_allclose(holm([0.04, 0.01, 0.02]), [0.04, 0.03, 0.04])
    np.testing.assert_allclose(holm([0.5, 0.6]), [1.0, 1.0])  # capped at 1
    out = holm([0.01, np.nan, 0.03])  # a comparison without pairs is not in the family
    assert np.isnan(out[1]) and out[0] == pytest.approx(0.02) and out[2] == pytest.approx(0.03)


def test_declared_primary_comparisons_are_holm_adjusted_and_the_rest_exploratory():
    from pose6daug.report.tables import comparisons

    def rollouts(policy, outcomes, obj, split):
        d = _rollouts(policy, outcomes, obj=obj)
        d["object_split"] = split
        return d

    df = pd.concat(
        [rollouts(p, o, obj, split) for p, per in {
            "base": {"a": [0] * 10, "b": [1] * 10}, "swap": {"a": [1] * 8 + [0] * 2, "b": [1] * 10},
            "ctrl": {"a": [1] * 3 + [0] * 7, "b": [1] * 9 + [0]},
        }.items() for (obj, split), o in zip([("a", "ood"), ("b", "id")], per.values(), strict=False)]
    )  # fmt: skip
    policies = {
        "base": {"dataset": "o"},
        "swap": {"dataset": "s", "init": "base"},
        "ctrl": {"dataset": "o", "init": "base"},
    }
    plain = comparisons(df, "base", ["a"], policies)
    assert "p_holm" not in plain.columns
    primary = [{"a": "swap", "b": "ctrl", "scope": "hard"}, {"a": "swap", "b": "base", "scope": "id"}]
    out = comparisons(df, "base", ["a"], policies, primary)
    rows = out[out["primary"]].set_index(["b", "scope"])
    id_scope = "in-distribution objects, not hard"
    assert set(rows.index) == {("ctrl", "all hard objects"), ("base", id_scope)}
    p = rows["p_placement"].to_numpy()  # the placement is the unit of the family
    np.testing.assert_allclose(rows["p_holm"].to_numpy(), holm_by_hand(p))
    assert out.loc[~out["primary"], "p_holm"].isna().all()
    assert rows.loc[("base", id_scope), "n_pairs"] == 10  # the id split's object only
    # a hard object of the id split is the method's target, not a seen object it may forget: left out
    df_b2 = pd.concat([df, *(rollouts(p, o, "b2", "id") for p, o in (("base", [1] * 4), ("swap", [0] * 4)))])
    both = comparisons(df_b2, "base", ["a", "b2"], policies, primary).set_index(["b", "scope"])
    assert both.loc[("base", id_scope), "n_pairs"] == 10
    assert comparisons(df_b2, "base", ["a"], policies, primary).set_index(["b", "scope"]).loc[
        ("base", id_scope), "n_pairs"] == 14  # fmt: skip


def holm_by_hand(p):
    lo, hi = sorted(p)
    adj = {lo: min(1.0, 2 * lo), hi: max(min(1.0, 2 * lo), min(1.0, hi))}
    return [adj[x] for x in p]


def test_the_seed_interval_of_a_paired_difference_carries_the_seeds_spread():
    from pose6daug.report.stats import seed_t_interval

    # seed 0: a - b = +1 on all 4 units, seed 1: 0, seed 2: +0.5 -> mean 0.5, sd 0.5, t(0.975, 2) = 4.303
    a = np.array([1] * 4 + [1] * 4 + [1, 1, 0, 0])
    b = np.array([0] * 4 + [1] * 4 + [0, 0, 0, 0])
    g = np.repeat([0, 1, 2], 4)
    lo, hi, k = seed_t_interval(a, b, g)
    half = 4.302652729911275 * 0.5 / np.sqrt(3)
    assert k == 3 and (lo, hi) == pytest.approx((0.5 - half, 0.5 + half))
    assert all(np.isnan(seed_t_interval(a[:4], b[:4], g[:4])[:2]))  # one seed: no spread to measure
    r = compare(pd.concat([_rollouts("a", a[:4], 0), _rollouts("a", a[4:8], 1), _rollouts("a", a[8:], 2),
                           _rollouts("b", b[:4], 0), _rollouts("b", b[4:8], 1), _rollouts("b", b[8:], 2)]), "a", "b")  # fmt: skip
    assert (r["seed_ci_lo"], r["seed_ci_hi"], r["train_seeds"]) == pytest.approx((lo, hi, 3))
    # pooled, the bootstrap's interval is far narrower than the seeds allow
    assert r["ci_lo"] > lo and r["ci_hi"] < hi


def _crossed(a, b):
    """Rollouts of policies a and b from a placements x training seeds table of outcomes each."""
    rows = [
        {"policy": pol, "train_seed": s, "object_id": "o", "seed": 0, "rollout": p, "success": bool(v[p][s])}
        for pol, v in (("a", a), ("b", b)) for p in range(len(v)) for s in range(len(v[0]))
    ]  # fmt: skip
    return pd.DataFrame(rows)


def test_the_placement_is_the_unit_of_the_test_when_seeds_share_placements():
    """Table 2's jar_3 as it was: 8 successes of a over 3 seeds at 5 of 8 shared placements, none of b. Pooled as
    72 independent rollouts McNemar gives 2/2^8; with the placement as the unit 5 placements all one way give
    2/2^5 = 0.0625, however many seeds succeeded at each."""
    a = [[0, 1, 1], [0, 0, 0], [0, 0, 1], [1, 1, 1], [1, 0, 0], [0, 0, 0], [0, 0, 0], [1, 0, 0]]
    r = compare(_crossed(a, [[0, 0, 0]] * 8), "a", "b")
    assert (r["a_only"], r["p_mcnemar"]) == (8, pytest.approx(2 / 2**8))
    assert (r["placements"], r["p_placement"]) == (8, pytest.approx(2 / 2**5))
    # resampling the 8 placements (and the 3 seeds) spreads wider than resampling the 24 units
    assert r["cluster_ci_hi"] - r["cluster_ci_lo"] > r["ci_hi"] - r["ci_lo"]


def test_the_sign_flip_test_by_hand_and_by_sampling():
    from itertools import product

    def by_hand(m):
        obs = abs(sum(m))
        return np.mean([abs(np.dot(s, m)) >= obs - 1e-9 for s in product([-1, 1], repeat=len(m))])

    m = np.array([1.0, 2 / 3, 1 / 3, 1.0, -1 / 3, 0.0, -1.0])  # a mixed sample: the zero is no observation
    assert placement_test(m[:, None], np.ones((7, 1), bool)) == pytest.approx(by_hand(m[m != 0]))
    # 18 non-zero placements: above the exact limit the seeded sampling agrees with the exact share
    rng = np.random.default_rng(3)
    m = rng.choice([-1, -0.5, 0.5, 1.0], size=18) + np.r_[[0.5] * 6, [0.0] * 12]
    m = m[m != 0]
    exact = by_hand(m)
    sampled = placement_test(m[:, None], np.ones((len(m), 1), bool), n_mc=200_000)
    assert 0.01 < exact < 0.9 and sampled == pytest.approx(exact, abs=0.005)
    assert placement_test(np.zeros((4, 2)), np.ones((4, 2), bool)) == 1.0  # no placement differs


def test_the_two_way_bootstrap_carries_both_the_seeds_and_the_placements_spread():
    ones = np.ones((10, 3), bool)
    # a - b depends on the seed alone (+1, 0, +0.5 at every placement): resampling placements alone would give a
    # zero-width interval; and on the placement alone: resampling seeds alone would
    by_seed = np.tile([1.0, 0.0, 0.5], (10, 1))
    by_place = np.repeat(np.r_[[1.0] * 5, [0.0] * 5][:, None], 3, axis=1)
    for d in (by_seed, by_place):
        lo, hi = two_way_bootstrap(d, ones)
        assert lo < d.mean() < hi and hi - lo > 0.3
    lo, hi = two_way_bootstrap(np.full((10, 3), 0.25), ones)
    assert (lo, hi) == pytest.approx((0.25, 0.25))  # no spread at all
    # a missing cell counts for nothing: only the present ones are averaged
    d, mask = np.full((4, 2), 1.0), np.ones((4, 2), bool)
    d[0, 0], mask[0, 0] = 0.0, False
    assert two_way_bootstrap(d, mask) == pytest.approx((1.0, 1.0))
    assert two_way_bootstrap(np.array([[1, 0]] * 6, float), np.ones((6, 2), bool), seed=1) == two_way_bootstrap(
        np.array([[1, 0]] * 6, float), np.ones((6, 2), bool), seed=1)  # fmt: skip
