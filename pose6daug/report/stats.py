"""Uncertainty of the report's rates: Wilson intervals for one policy's success rate, and paired comparisons of
two policies rolled out from the same placements (exact McNemar test, hierarchical bootstrap).

A *placement* is (object_id, seed, rollout): the job seed and the rollout index within the job fix the initial
state, and every policy is rolled out from the same placements.  A *paired unit* of two policies is a placement
under one training seed, (train_seed, object_id, seed, rollout): policy A's training seed s and policy B's training
seed s rolled out from that placement.

The placements are shared across training seeds, so the units are crossed, not independent: a placement that is
easy is easy under every seed, and a seed's policy is the same at every placement.  The primary test's unit is the
placement (:func:`placement_test`: a sign-flip test of the per-placement differences, the seeds nested in them),
and its interval resamples placements and seeds both (:func:`two_way_bootstrap`); the pooled McNemar test, which
counts every unit as independent, stays beside them.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.stats import binomtest

PAIR_KEY = ["train_seed", "object_id", "seed", "rollout"]
PLACEMENT_KEY = ["object_id", "seed", "rollout"]


def wilson(k: float, n: float, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion, ``k`` successes in ``n`` trials (``z``: the normal quantile, 1.96 for
    95%); (NaN, NaN) when ``n`` is 0."""
    if n <= 0:
        return np.nan, np.nan
    p, z2 = k / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z * np.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return float(max(0.0, centre - half)), float(min(1.0, centre + half))


def stratified_wilson(ks, ns, z: float = 1.96) -> tuple[float, float]:
    """Interval of the equally weighted mean of several proportions (``ks[i]`` successes in ``ns[i]`` trials; the
    strata with no trials are left out), e.g. the average of the ID and OOD success rates: the Wilson interval at
    the effective sample size ``p (1 - p) / var`` of the mean ``p`` of the strata's rates (``var``: the sum of
    their binomial variances, each weighted by the square of its weight), the weighted Wilson interval of survey
    statistics (Kish's design effect), never more than the trials behind it (strata far apart, ID 0.9 and OOD 0.1,
    have a small variance of the mean for a middling ``p``, whose Wilson interval would then count more trials
    than there are).  One stratum gives :func:`wilson`; the mean always lies inside.  With the mean at 0 or 1 (no
    variance) the effective size is the total number of trials."""
    kn = [(float(k), float(n)) for k, n in zip(ks, ns, strict=False) if n > 0]
    if not kn:
        return np.nan, np.nan
    rates = np.array([k / n for k, n in kn])
    sizes = np.array([n for _, n in kn])
    p = float(rates.mean())
    var = float((rates * (1 - rates) / sizes).sum()) / len(kn) ** 2
    n_eff = min(p * (1 - p) / var, float(sizes.sum())) if var > 0 else float(sizes.sum())
    return wilson(p * n_eff, n_eff, z)


def holm(pvalues) -> np.ndarray:
    """Holm's step-down adjustment of a family of p-values (the family-wise error rate, no assumption on their
    dependence): the i-th smallest is multiplied by (m - i), then made non-decreasing in that order, capped at 1.
    NaN p-values (no pairs) are left out of the family and stay NaN."""
    p = np.asarray(pvalues, dtype=float)
    out = np.full(p.shape, np.nan)
    ok = np.flatnonzero(np.isfinite(p))
    order = ok[np.argsort(p[ok], kind="stable")]
    m = len(order)
    running = 0.0
    for i, j in enumerate(order):
        running = max(running, min(1.0, (m - i) * p[j]))
        out[j] = running
    return out


def mcnemar_exact(a_only: int, b_only: int) -> float:
    """Two-sided exact McNemar test: the binomial test of ``a_only`` successes in ``a_only + b_only`` discordant
    pairs at probability 1/2; 1 when there are no discordant pairs."""
    n = int(a_only) + int(b_only)
    return 1.0 if n == 0 else float(binomtest(int(a_only), n, 0.5).pvalue)


def paired_bootstrap(
    a: np.ndarray, b: np.ndarray, groups: np.ndarray, n_boot: int = 2000, seed: int = 0
) -> tuple[float, float, float]:
    """``mean(a) - mean(b)`` over paired units (``a``, ``b``: 0/1 outcomes; ``groups``: each unit's training seed)
    and its percentile 95% interval from a hierarchical bootstrap: training seeds drawn with replacement, then,
    within each drawn seed, its units drawn with replacement.  With one training seed this is the plain paired
    bootstrap over placements.  Deterministic for a given ``seed``; NaN for no units."""
    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    groups = np.asarray(groups)
    if len(d) == 0:
        return np.nan, np.nan, np.nan
    rng = np.random.default_rng(seed)
    # a seed's units, resampled with replacement, are multinomial counts of its distinct values of a - b
    members = [np.unique(d[groups == g], return_counts=True) for g in np.unique(groups)]
    drawn = rng.integers(0, len(members), size=(n_boot, len(members)))
    total, count = np.zeros(n_boot), np.zeros(n_boot)
    for j in range(len(members)):
        for g, (vals, freq) in enumerate(members):
            rows = np.flatnonzero(drawn[:, j] == g)
            n = int(freq.sum())
            total[rows] += rng.multinomial(n, freq / n, size=len(rows)) @ vals
            count[rows] += n
    lo, hi = np.percentile(total / count, [2.5, 97.5])
    return float(d.mean()), float(lo), float(hi)


def seed_t_interval(a: np.ndarray, b: np.ndarray, groups: np.ndarray) -> tuple[float, float, int]:
    """A 95% t-interval of the paired difference over training seeds: each seed's mean of ``a - b`` over its units
    is one observation, so the interval carries the seeds' spread (which rollouts pooled over seeds ignore);
    ``(lo, hi, seeds)``, NaN with fewer than two seeds."""
    from scipy.stats import t as student_t

    d = np.asarray(a, dtype=float) - np.asarray(b, dtype=float)
    groups = np.asarray(groups)
    per_seed = np.array([d[groups == g].mean() for g in np.unique(groups)]) if len(d) else np.array([])
    k = len(per_seed)
    if k < 2:
        return np.nan, np.nan, k
    half = student_t.ppf(0.975, k - 1) * per_seed.std(ddof=1) / np.sqrt(k)
    return float(per_seed.mean() - half), float(per_seed.mean() + half), k


def placement_grid(u: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """``success_a - success_b`` of paired units (:func:`paired_units`) as a placements x training seeds matrix,
    and the mask of the cells that hold a unit (a placement may lack a seed's rollout)."""
    d = u.assign(d=u["success_a"].astype(float) - u["success_b"].astype(float))
    wide = d.pivot_table(index=PLACEMENT_KEY, columns="train_seed", values="d", aggfunc="mean")
    mask = wide.notna().to_numpy()
    return np.where(mask, wide.to_numpy(), 0.0), mask


def placement_test(diff: np.ndarray, mask: np.ndarray, n_mc: int = 100_000, seed: int = 0) -> float:
    """Two-sided sign-flip (permutation) test of ``a`` against ``b`` with the placement as the unit: each
    placement's mean of ``a - b`` over its training seeds is one observation, and under the null hypothesis (the
    two policies exchangeable at every placement) its sign is a fair coin.  The p-value is the share of the
    ``2^k`` sign patterns of the ``k`` non-zero placements whose sum is at least as far from 0 as the observed one:
    exact for ``k <= 16``, else ``n_mc`` seeded random patterns (``(hits + 1) / (n_mc + 1)``).  5 placements all one
    way give 2/32 = 0.0625, however many seeds succeeded there; 1 with no non-zero placement."""
    counts = mask.sum(axis=1)
    m = diff.sum(axis=1)[counts > 0] / counts[counts > 0]
    m = m[np.abs(m) > 1e-12]
    k, observed = len(m), abs(m.sum()) - 1e-9
    if k == 0:
        return 1.0
    if k <= 16:
        signs = 1 - 2 * ((np.arange(2**k)[:, None] >> np.arange(k)) & 1)
        return float(np.mean(np.abs(signs @ m) >= observed))
    rng, hits = np.random.default_rng(seed), 0
    for start in range(0, n_mc, 10_000):
        signs = rng.choice(np.array([-1.0, 1.0]), size=(min(10_000, n_mc - start), k))
        hits += int((np.abs(signs @ m) >= observed).sum())
    return float((hits + 1) / (n_mc + 1))


def two_way_bootstrap(
    diff: np.ndarray, mask: np.ndarray, n_boot: int = 2000, seed: int = 0
) -> tuple[float, float]:
    """Percentile 95% interval of the mean paired difference by a two-way cluster bootstrap: placements and
    training seeds drawn with replacement independently, every unit of a drawn (placement, seed) cell counted as
    often as both were drawn (the pigeonhole bootstrap of crossed designs).  With one training seed it is the
    bootstrap over placements.  Deterministic for a given ``seed``; NaN for no units."""
    if not mask.any():
        return np.nan, np.nan
    rng = np.random.default_rng(seed)
    n_p, n_s = diff.shape
    wp = rng.multinomial(n_p, np.full(n_p, 1 / n_p), size=n_boot).astype(float)
    ws = rng.multinomial(n_s, np.full(n_s, 1 / n_s), size=n_boot).astype(float)
    num = np.einsum("bp,ps,bs->b", wp, diff, ws)
    den = np.einsum("bp,ps,bs->b", wp, mask.astype(float), ws)
    lo, hi = np.percentile(num[den > 0] / den[den > 0], [2.5, 97.5])
    return float(lo), float(hi)


def paired_units(df: pd.DataFrame, a: str, b: str) -> pd.DataFrame:
    """The paired units of policies ``a`` and ``b`` (inner join of their rollouts on :data:`PAIR_KEY`), with their
    outcomes as ``success_a`` / ``success_b``."""
    cols = PAIR_KEY + ["success"]
    pa, pb = df.loc[df["policy"] == a, cols], df.loc[df["policy"] == b, cols]
    return pa.merge(pb, on=PAIR_KEY, suffixes=("_a", "_b"))


def compare(
    df: pd.DataFrame, a: str, b: str, scope: pd.DataFrame | None = None, n_boot: int = 2000, seed: int = 0
) -> dict:
    """Policy ``a`` against policy ``b`` on their paired units, restricted to those matching a row of ``scope`` on
    the :data:`PAIR_KEY` columns it has (e.g. the base policy's failed units, or ``{"object_id": [...]}``).

    Returns ``n_pairs``, ``rate_a``, ``rate_b``, ``diff`` (rate_a - rate_b) with its hierarchical-bootstrap 95%
    interval ``ci_lo`` / ``ci_hi`` (:func:`paired_bootstrap`), its t-interval over training seeds ``seed_ci_lo`` /
    ``seed_ci_hi`` (:func:`seed_t_interval`, NaN with one seed) over ``train_seeds``, the discordant pairs ``a_only``
    (a succeeded, b failed) and ``b_only``, ``p_mcnemar`` (:func:`mcnemar_exact`, every unit counted as
    independent; NaN when there are no pairs), and with the placement as the unit: ``placements``, the interval
    ``cluster_ci_lo`` / ``cluster_ci_hi`` (:func:`two_way_bootstrap`) and ``p_placement`` (:func:`placement_test`;
    NaN when there are no pairs)."""
    u = paired_units(df, a, b)
    if scope is not None:
        on = [c for c in PAIR_KEY if c in scope.columns]
        u = u.merge(scope[on].drop_duplicates(), on=on)
    sa, sb = u["success_a"].astype(bool).to_numpy(), u["success_b"].astype(bool).to_numpy()
    a_only, b_only = int((sa & ~sb).sum()), int((sb & ~sa).sum())
    diff, lo, hi = paired_bootstrap(sa, sb, u["train_seed"].to_numpy(), n_boot, seed)
    t_lo, t_hi, n_seeds = seed_t_interval(sa, sb, u["train_seed"].to_numpy())
    grid, mask = placement_grid(u)
    c_lo, c_hi = two_way_bootstrap(grid, mask, n_boot, seed)
    return {
        "n_pairs": len(u),
        "rate_a": float(sa.mean()) if len(u) else np.nan,
        "rate_b": float(sb.mean()) if len(u) else np.nan,
        "diff": diff,
        "ci_lo": lo,
        "ci_hi": hi,
        "seed_ci_lo": t_lo,
        "seed_ci_hi": t_hi,
        "train_seeds": n_seeds,
        "a_only": a_only,
        "b_only": b_only,
        "p_mcnemar": mcnemar_exact(a_only, b_only) if len(u) else np.nan,
        "placements": len(grid),
        "cluster_ci_lo": c_lo,
        "cluster_ci_hi": c_hi,
        "p_placement": placement_test(grid, mask, seed=seed) if len(u) else np.nan,
    }
