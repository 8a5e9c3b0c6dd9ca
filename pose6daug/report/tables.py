"""Rollout metrics and the paper's tables (rule ``report``: :mod:`pose6daug.report.__main__`), mean and spread (std)
over training seeds, each rate with a 95% interval and the count behind it.

* success rate per object, and over objects by split (ID, OOD) and on average (mean of the ID and OOD rates);
* turnover ratio: of the objects that never succeeded under the base policy, the share that succeed at least
  once under the other policy (NaN when the base policy succeeds at least once on every object);
* class recovery per hard object: its success under a fine-tuned policy minus the base policy's.

Tables: **Table 1** (failure episodes, by method: policies trained on original + augmented data, from scratch or
continued from the base policy,
success on the rollouts the base policy failed), **Table 2** (hard objects: base vs fine-tuned success and
recovery per object), **appendix** (all episodes, ID / OOD / average, every policy), and **task progress** (share
of rollouts that grasped, lifted, reached the cabinet, succeeded: where success is rare, how far policies get).

Every rate column ``<x>`` (``<x>_mean``, ``<x>_std`` over training seeds) also has ``<x>_ci_lo`` / ``<x>_ci_hi``,
the Wilson 95% interval (:func:`pose6daug.report.stats.wilson`) of the successes pooled over the rollouts of all
training seeds behind the cell, and ``<x>_n``, the number of those rollouts.  For ID, OOD and average (means of
per-object rates) the interval is of the pooled successes over the pooled rollouts of the split's objects; the
average's is the interval of the mean of the two split rates (:func:`pose6daug.report.stats.stratified_wilson`),
so it holds the average even when the splits have different numbers of rollouts.  Turnover is a share of
objects: ``turnover_n`` counts the (object, training seed) pairs the base policy never succeeded on, and its
interval is over those.  Paired comparisons of two policies on the same placements (:func:`comparisons`, Table 1's
``diff_vs_primary``, Table 2's ``recovery_<p>_ci_*``) use :func:`pose6daug.report.stats.compare`.

    python -m pose6daug.report --rollouts results/rollouts/base/0/rs_can/0.parquet ... --base base \\
        --policies '{"base": {...}}' --hard results/hard/targets.json --out-dir results/report
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from pose6daug.core.methods import HARD_PREFIX
from pose6daug.report.stats import PAIR_KEY, compare, holm, stratified_wilson, wilson

log = logging.getLogger("pose6daug.report.tables")


def per_object(df: pd.DataFrame) -> pd.DataFrame:
    """Success rate per (policy, training seed, object), with the object's split."""
    g = df.groupby(["policy", "train_seed", "object_id"])
    return g.agg(
        success=("success", "mean"), rollouts=("success", "size"), split=("object_split", "first")
    ).reset_index()


def success_rates(obj: pd.DataFrame) -> pd.DataFrame:
    """ID, OOD and average success rate per (policy, training seed); average = mean of the split rates present."""
    rows = []
    for (pol, seed), g in obj.groupby(["policy", "train_seed"]):
        r = {"policy": pol, "train_seed": seed}
        for split in ("id", "ood"):
            s = g[g["split"] == split]["success"]
            r[split] = float(s.mean()) if len(s) else np.nan
        r["average"] = float(np.nanmean([r["id"], r["ood"]]))
        rows.append(r)
    return pd.DataFrame(rows)


def _turnover_counts(base: pd.Series, other: pd.Series) -> tuple[int, int]:
    """(objects that turned over, objects with zero base successes): see :func:`turnover`."""
    never = base[base == 0].index
    return int((other.reindex(never).fillna(0) > 0).sum()), len(never)


def turnover(base: pd.Series, other: pd.Series) -> float | None:
    """Share of the objects with zero base successes that succeed at least once under ``other`` (rates indexed by
    object id)."""
    k, n = _turnover_counts(base, other)
    return None if n == 0 else k / n


def _mean_std(df: pd.DataFrame, by: list[str], cols: list[str]) -> pd.DataFrame:
    """Mean and standard deviation (over training seeds) of ``cols``, as ``<col>_mean`` / ``<col>_std``."""
    g = df.groupby(by, sort=False)[cols].agg(["mean", "std"])
    g.columns = [f"{a}_{b}" for a, b in g.columns]
    g["train_seeds"] = df.groupby(by, sort=False).size()
    return g.reset_index()


def _counts(df: pd.DataFrame, by: str, col: str = "success") -> pd.DataFrame:
    """Successes ``k`` and rollouts ``n`` of ``col``, pooled over training seeds, per value of ``by``."""
    return df.groupby(by, sort=False)[col].agg(k="sum", n="size")


def _add_ci(out: pd.DataFrame, key: str, col: str, counts: pd.DataFrame) -> None:
    """Insert ``<col>_ci_lo``, ``<col>_ci_hi`` (Wilson 95% of ``counts.k`` in ``counts.n``, indexed by ``key``) and
    ``<col>_n`` after ``<col>_std``."""
    c = counts.reindex(out[key]).fillna(0)
    ci = [wilson(k, n) for k, n in zip(c["k"], c["n"], strict=False)]
    at = out.columns.get_loc(f"{col}_std") + 1
    out.insert(at, f"{col}_n", c["n"].astype(int).to_numpy())
    out.insert(at, f"{col}_ci_hi", [hi for _, hi in ci])
    out.insert(at, f"{col}_ci_lo", [lo for lo, _ in ci])


def _add_average_ci(out: pd.DataFrame, df: pd.DataFrame) -> None:
    """Insert ``average_ci_lo``, ``average_ci_hi`` and ``average_n`` (all the policy's rollouts) after
    ``average_std``: the interval of the mean of the ID and OOD rates, each over its split's pooled rollouts
    (:func:`pose6daug.report.stats.stratified_wilson`)."""
    splits = [
        _counts(df[df["object_split"] == s], "policy").reindex(out["policy"]).fillna(0) for s in ("id", "ood")
    ]
    ci = [
        stratified_wilson([c.loc[p, "k"] for c in splits], [c.loc[p, "n"] for c in splits]) for p in out["policy"]
    ]
    at = out.columns.get_loc("average_std") + 1
    out.insert(at, "average_n", sum(c["n"] for c in splits).astype(int).to_numpy())
    out.insert(at, "average_ci_hi", [hi for _, hi in ci])
    out.insert(at, "average_ci_lo", [lo for lo, _ in ci])


def _add_split_ci(out: pd.DataFrame, df: pd.DataFrame) -> None:
    """Wilson intervals of ``id``, ``ood`` (rollouts of the split's objects) and ``average``
    (:func:`_add_average_ci`)."""
    for split in ("id", "ood"):
        _add_ci(out, "policy", split, _counts(df[df["object_split"] == split], "policy"))
    _add_average_ci(out, df)


def appendix_table(df: pd.DataFrame) -> pd.DataFrame:
    """The appendix table: success on all episodes, ID / OOD / average, per policy (mean, std over seeds)."""
    rates = success_rates(per_object(df))
    out = _mean_std(rates, ["policy"], ["id", "ood", "average"])
    out.insert(1, "rollouts", df.groupby("policy", sort=False).size().reindex(out["policy"]).to_numpy())
    _add_split_ci(out, df)
    return out


STAGES = ["grasped", "lifted", "reached_cabinet", "success"]


def progress_table(df: pd.DataFrame) -> pd.DataFrame:
    """Share of rollouts that reached each stage of the task (grasped, lifted, reached the cabinet, success), per
    policy (mean, std over seeds): where success is rare, this shows how far each policy gets."""
    missing = [c for c in STAGES if c not in df.columns]
    if missing:
        raise ValueError(f"rollout tables lack the task-progress columns {missing} (rerun the rollouts)")
    rates = df.groupby(["policy", "train_seed"], sort=False)[STAGES].mean().astype(float).reset_index()
    out = _mean_std(rates, ["policy"], STAGES)
    out.insert(1, "rollouts", df.groupby("policy", sort=False).size().reindex(out["policy"]).to_numpy())
    for stage in STAGES:
        _add_ci(out, "policy", stage, _counts(df.assign(**{stage: df[stage].astype(bool)}), "policy", stage))
    return out


def base_failures(df: pd.DataFrame, base_policy: str) -> pd.DataFrame:
    """The base policy's failure episodes: the paired units (:data:`~pose6daug.report.stats.PAIR_KEY`: same
    training seed, object, job seed and rollout index, hence the same initial placement) on which it failed."""
    return df[(df["policy"] == base_policy) & ~df["success"].astype(bool)][PAIR_KEY]


def failure_episodes(df: pd.DataFrame, base_policy: str) -> pd.DataFrame:
    """Success of every policy on the base policy's failure episodes (:func:`base_failures`), per training seed:
    ``failure_episodes`` (their number), ``failure_successes`` and ``failure_success`` (their share)."""
    sub = df.merge(base_failures(df, base_policy), on=PAIR_KEY)
    rows = []
    for (pol, seed), _ in df.groupby(["policy", "train_seed"]):
        f = sub[(sub["policy"] == pol) & (sub["train_seed"] == seed)]["success"].astype(bool)
        rows.append({"policy": pol, "train_seed": seed, "failure_episodes": len(f), "failure_successes": int(f.sum()),
                     "failure_success": float(f.mean()) if len(f) else np.nan})  # fmt: skip
    return pd.DataFrame(rows)


PRIMARY_METHOD = "pose6daug"


def uses_method(sources: list[str], method: str) -> bool:
    """Whether a dataset's ``sources`` include ``method``'s episodes (``<method>`` or ``hard_<method>``)."""
    return any(s in (method, HARD_PREFIX + method) for s in sources or [])


def trained(policies: dict[str, dict]) -> list[str]:
    """The trained policies, in ``policies`` order: all but the scripted expert (``kind: expert``, the oracle of the
    evaluation path), which the appendix and the progress table show but Tables 1 and 2 and the comparisons,
    about augmented training data, leave out."""
    return [p for p, c in policies.items() if c.get("kind", "trained") != "expert"]


def primaries(policies: dict[str, dict], tuned: bool | None = None) -> list[str]:
    """The policies trained on :data:`PRIMARY_METHOD`'s data, in ``policies`` order; ``tuned``: only the fine-tuned
    ones (True) or only those trained from scratch (False)."""
    return [p for p, c in policies.items() if uses_method(c.get("sources"), PRIMARY_METHOD)
            and (tuned is None or bool(c.get("init")) == tuned)]  # fmt: skip


def first_primary(policies: dict[str, dict], among) -> str | None:
    """The first of :func:`primaries` that is one of ``among`` (Table 1's rows): the policy its ``diff_vs_primary``
    compares every row with."""
    among = set(among)
    return next((p for p in primaries(policies) if p in among), None)


def table1_policies(policies: dict[str, dict], base_policy: str) -> list[str]:
    """Table 1's policies, in ``policies`` order: the trained policies whose data hold all of the base policy's
    (the original episodes, plus a method's episodes for the hard pairs), trained from scratch or continued from
    the base policy; a policy trained on augmented episodes alone (Table 2's hard-pair fine-tuning) is not one."""
    base = set(policies.get(base_policy, {}).get("sources") or [])
    return [p for p in trained(policies) if base <= set(policies[p].get("sources") or [])]


def table1(
    df: pd.DataFrame, base_policy: str, policies: dict[str, dict], failure_objects: list[str] | None = None
) -> pd.DataFrame:
    """Table 1: the :func:`table1_policies`, by the method that augmented their data: success on the base
    policy's failure episodes, on all episodes (average of ID and OOD), and turnover (mean, std over seeds; Wilson
    intervals and counts as the module says; ``failure_episodes`` and ``failure_success_n``: the failure episodes
    of all training seeds).

    ``diff_vs_primary`` (``diff_ci_lo``, ``diff_ci_hi``: the two-way cluster bootstrap over placements and training
    seeds; ``p_placement``: the sign-flip test over placements; ``p_mcnemar``: the pooled McNemar test): the first
    of :func:`primaries` in Table 1 minus the row's policy on the failure episodes
    (:func:`pose6daug.report.stats.compare`); NaN on the primary's own row, or with no primary.

    ``failure_objects`` (the paper's failure set: the objects the base policy never solved in the selection
    rollouts, ``targets.json: never_solved``): ``failure_objects_success`` is every policy's success on all their
    evaluation rollouts (fresh placements), with ``fo_diff_vs_primary`` (``fo_diff_ci_lo``, ``fo_diff_ci_hi``,
    ``fo_p_placement``, ``fo_p_mcnemar``) as above; these columns come first, the per-rollout failure episodes after them."""
    obj = per_object(df)
    rows = failure_episodes(df, base_policy).merge(success_rates(obj), on=["policy", "train_seed"])
    turn = []
    for (pol, seed), g in obj.groupby(["policy", "train_seed"]):
        b = obj[(obj["policy"] == base_policy) & (obj["train_seed"] == seed)].set_index("object_id")["success"]
        k, n = (0, 0) if pol == base_policy else _turnover_counts(b, g.set_index("object_id")["success"])
        turn.append(
            {"policy": pol, "train_seed": seed, "turned": k, "never": n, "turnover": k / n if n else np.nan}
        )
    rows = rows.merge(pd.DataFrame(turn), on=["policy", "train_seed"])
    rows["turnover"] = rows["turnover"].astype(float)
    fo = list(failure_objects or [])
    fo_df = df[df["object_id"].isin(fo)]
    if fo:
        fo_rates = fo_df.groupby(["policy", "train_seed"])["success"].mean().rename("failure_objects_success")
        rows = rows.merge(fo_rates.reset_index(), on=["policy", "train_seed"], how="left")
    members = table1_policies(policies, base_policy)
    rows = rows[rows["policy"].isin(members)]
    rate_cols = (["failure_objects_success"] if fo else []) + ["failure_success", "average", "turnover"]
    out = _mean_std(rows, ["policy"], rate_cols)
    out.insert(1, "data", [" + ".join(policies[p].get("sources") or []) for p in out["policy"]])
    out.insert(2, "failure_episodes", rows.groupby("policy", sort=False)["failure_episodes"].sum().to_numpy())
    sums = rows.groupby("policy", sort=False)[["failure_successes", "failure_episodes", "turned", "never"]].sum()
    kn = {"failure_successes": "k", "failure_episodes": "n", "turned": "k", "never": "n"}
    _add_ci(out, "policy", "failure_success", sums[["failure_successes", "failure_episodes"]].rename(columns=kn))
    if fo:
        _add_ci(out, "policy", "failure_objects_success", _counts(fo_df, "policy"))
    _add_average_ci(out, df)
    _add_ci(out, "policy", "turnover", sums[["turned", "never"]].rename(columns=kn))
    primary = first_primary(policies, rows["policy"])
    failed = base_failures(df, base_policy)
    cmp = [compare(df, primary, p, failed) if primary and p != primary else {} for p in out["policy"]]
    for col, key in (("diff_vs_primary", "diff"), ("diff_ci_lo", "cluster_ci_lo"), ("diff_ci_hi", "cluster_ci_hi"),
                     ("p_placement", "p_placement"), ("p_mcnemar", "p_mcnemar")):  # fmt: skip
        out[col] = [c.get(key, np.nan) for c in cmp]
    if fo:
        scope = pd.DataFrame({"object_id": fo})
        cmp = [compare(df, primary, p, scope) if primary and p != primary else {} for p in out["policy"]]
        for col, key in (("fo_diff_vs_primary", "diff"), ("fo_diff_ci_lo", "cluster_ci_lo"),
                         ("fo_diff_ci_hi", "cluster_ci_hi"), ("fo_seed_ci_lo", "seed_ci_lo"),
                         ("fo_seed_ci_hi", "seed_ci_hi"), ("fo_p_placement", "p_placement"),
                         ("fo_p_mcnemar", "p_mcnemar")):  # fmt: skip
            out[col] = [c.get(key, np.nan) for c in cmp]
    return out


def table2(df: pd.DataFrame, base_policy: str, hard: list[str], policies: dict[str, dict]) -> pd.DataFrame:
    """Table 2: on each hard object, the base policy's success and each fine-tuned policy's (one continued from
    another), and the per-object recovery (after - base); the last row averages over the hard objects.  Wilson
    intervals and counts as the module says (last row: the rollouts of all hard objects); each recovery also has
    ``recovery_<p>_ci_lo`` / ``_ci_hi`` / ``_p`` / ``_n``: the paired comparison of ``<p>`` against the base
    policy on the object's (or all hard objects') paired units (:func:`pose6daug.report.stats.compare`): the
    two-way cluster bootstrap interval, the sign-flip test over placements, the paired rollouts.  Where the
    scripted expert was rolled out (a policy of ``kind: expert``), its success stands next to the base's: the
    ceiling of each hard object (one the expert cannot do is hard for physics, not for the policy)."""
    obj = per_object(df)
    obj = obj[obj["object_id"].isin(hard)]
    tuned = [p for p in policies if policies[p].get("init") and p in set(obj["policy"])]
    ceiling = [p for p in policies if policies[p].get("kind") == "expert" and p in set(obj["policy"])][:1]
    wide = obj.pivot_table(index=["train_seed", "object_id"], columns="policy", values="success").reset_index()
    cols = [base_policy] + ceiling + tuned
    for p in tuned:
        wide[f"recovery_{p}"] = wide[p] - wide[base_policy]
    value_cols = cols + [f"recovery_{p}" for p in tuned]
    mean_all = wide.groupby("train_seed")[value_cols].mean().reset_index().assign(object_id="all hard objects")
    wide = pd.concat([wide, mean_all], ignore_index=True)
    out = _mean_std(wide, ["object_id"], value_cols)
    order = {o: k for k, o in enumerate(list(hard) + ["all hard objects"])}
    out = out.sort_values("object_id", key=lambda s: s.map(order)).reset_index(drop=True)
    sub = df[df["object_id"].isin(hard)]
    for p in cols:
        d = sub[sub["policy"] == p]
        counts = pd.concat([_counts(d, "object_id"), _counts(d.assign(object_id="all hard objects"), "object_id")])
        _add_ci(out, "object_id", p, counts)
    scopes = [
        pd.DataFrame({"object_id": list(hard) if o == "all hard objects" else [o]}) for o in out["object_id"]
    ]
    for p in tuned:
        cmp = [compare(df, p, base_policy, scope) for scope in scopes]
        at = out.columns.get_loc(f"recovery_{p}_std") + 1
        for k, (suffix, key) in enumerate(
            (("ci_lo", "cluster_ci_lo"), ("ci_hi", "cluster_ci_hi"), ("p", "p_placement"), ("n", "n_pairs"))
        ):
            out.insert(at + k, f"recovery_{p}_{suffix}", [c[key] for c in cmp])
    return out


def objects_table(df: pd.DataFrame, targets: dict | None = None) -> pd.DataFrame:
    """One row per evaluated object: its category, the library's ``split`` (its shape family: ``id`` a family of
    the seen instances' kind, ``ood`` another family of a seen category; it does not say whether the category was
    trained on), ``training`` (what the policy's training data held of it: ``seen object``, ``unseen, trained
    category`` or ``unseen category``, from the failure-driven choice's ``targets.json``; ``-`` without it) and
    ``hard``."""
    objs = df.drop_duplicates("object_id").set_index("object_id")
    info = (targets or {}).get("objects", {})
    trained = (targets or {}).get("trained_categories")
    if trained is None:  # a targets.json written before it said so: the categories of the seen pool objects
        trained = {v["category"] for v in info.values() if v.get("seen_in_training")}

    def training(o: str) -> str:
        if o not in info:
            return "-"
        v = info[o]
        if "training" in v:
            return v["training"]
        return "seen object" if v["seen_in_training"] else (
            "unseen, trained category" if v["category"] in trained else "unseen category"
        )  # fmt: skip

    hard = set((targets or {}).get("hard", []))
    return pd.DataFrame({
        "object_id": objs.index, "category": objs["object_category"].to_numpy(),
        "split": objs["object_split"].to_numpy(), "training": [training(o) for o in objs.index],
        "hard": [o in hard for o in objs.index],
    }).sort_values("object_id", ignore_index=True)  # fmt: skip


COMPARISON_COLUMNS = ["a", "b", "scope", "n_pairs", "rate_a", "rate_b", "diff", "ci_lo", "ci_hi", "seed_ci_lo",
                      "seed_ci_hi", "train_seeds", "a_only", "b_only", "p_mcnemar", "placements", "cluster_ci_lo",
                      "cluster_ci_hi", "p_placement"]  # fmt: skip


PRIMARY_SCOPES = {"failure": "failure episodes", "failure_objects": "failure objects", "hard": "all hard objects",
                  "id": "in-distribution objects, not hard"}  # fmt: skip


def comparisons(
    df: pd.DataFrame, base_policy: str, hard: list[str], policies: dict[str, dict], primary=(), failure_objects=()
) -> pd.DataFrame:
    """Paired comparisons (:func:`pose6daug.report.stats.compare`), one row per (policy ``a``, policy ``b``,
    scope): each of the :func:`primaries` against the base policy and against every other non-base policy of its
    regime (trained from scratch, or fine-tuned), each pair once.  Scopes: ``failure episodes`` (the units on which
    the base policy failed, :func:`base_failures`), ``object <id>`` for each hard object (all its units) and ``all
    hard objects``, and ``failure objects`` (Table 1's failure set, where given).  Policies without rollouts are left
    out.

    ``primary``: the comparisons declared before the run (``evaluation.primary_comparisons``: ``{a, b, scope}``,
    scope ``failure``, ``failure_objects``, ``hard`` or ``id``: the objects of the library's ``id`` split that are
    not hard, so that a hard object the method trains on does not count as the seen objects it may forget); they
    are added where missing, marked ``primary``, and their placement-level p-values (``p_placement``, the unit the
    design makes independent) Holm-adjusted as one family (``p_holm``); every other row is exploratory (``p_holm``
    empty).  Without primaries the table has neither column."""
    present = set(df["policy"])
    scopes = [("failure episodes", base_failures(df, base_policy))]
    if len(failure_objects):
        scopes += [("failure objects", pd.DataFrame({"object_id": list(failure_objects)}))]
    scopes += [(f"object {o}", pd.DataFrame({"object_id": [o]})) for o in hard]
    scopes += [("all hard objects", pd.DataFrame({"object_id": list(hard)}))] if len(hard) else []
    rows, done = [], set()
    for a in [p for p in primaries(policies) if p != base_policy]:
        tuned = bool(policies[a].get("init"))
        same = [b for b in trained(policies) if b != base_policy and bool(policies[b].get("init")) == tuned]
        for b in [base_policy, *same]:
            if a == b or frozenset((a, b)) in done or not {a, b} <= present:
                continue
            done.add(frozenset((a, b)))
            rows += [{"a": a, "b": b, "scope": name, **compare(df, a, b, scope)} for name, scope in scopes]
    if not primary:
        return pd.DataFrame(rows, columns=COMPARISON_COLUMNS)
    named = dict(scopes)
    if "object_split" in df.columns:
        named[PRIMARY_SCOPES["id"]] = pd.DataFrame(
            {"object_id": sorted(set(df.loc[df["object_split"] == "id", "object_id"]) - set(hard))}
        )
    declared = set()
    for c in primary:
        name = PRIMARY_SCOPES[c["scope"]]
        declared.add((c["a"], c["b"], name))
        if (
            name in named
            and {c["a"], c["b"]} <= present
            and not any((r["a"], r["b"], r["scope"]) == (c["a"], c["b"], name) for r in rows)
        ):
            rows.append({"a": c["a"], "b": c["b"], "scope": name, **compare(df, c["a"], c["b"], named[name])})
    out = pd.DataFrame(rows, columns=COMPARISON_COLUMNS)
    out["primary"] = [(a, b, sc) in declared for a, b, sc in zip(out["a"], out["b"], out["scope"], strict=False)]
    out["p_holm"] = np.nan
    out.loc[out["primary"], "p_holm"] = holm(out.loc[out["primary"], "p_placement"].to_numpy())
    return out
