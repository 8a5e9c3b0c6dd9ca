"""Failure-driven target choice (checkpoint ``hard_objects``): which objects to augment for, and from which episodes.

The base policy is rolled out over the object pool (its selection rollouts: ``failure_driven.selection_seeds``, at
placements the evaluation does not use); an object is *hard* when its success rate (over every rollout of every
training seed) is at most ``threshold``, or, with ``include_unseen``, when no episode of the policy's training data
shows it.  With the scripted expert's rollouts (``--expert-rollouts``), an object the expert never succeeds on is
reported as undoable and is not hard.  ``never_solved`` (Table 1's failure objects) lists the doable objects the
base policy never solved.  Each hard object is paired with the source episodes of its category (``pairing:
category``; an object whose category no source episode has falls back to every source episode, and says so), or
with every source episode (``pairing: any``); ``per_object`` > 0 keeps the first that many (how many episodes each
pair gets is the plan's: ``pose6daug.plan.jobs.hard_pair_seeds``).  With the episodes'
compatibility reports (``--compat``), a hard object is paired only with episodes whose grasp it fits.  The grasp
checks depend on the rescale mode (``swap.rescale_mode``): ``--compat`` holds the reports under section swap's,
``--rescale-compat`` those under the other modes that a method (an ablation variant) uses; each mode's pairs are
chosen alike, and ``pairs`` lists them all once, each with the ``rescale_modes`` it is paired under (a method takes
the pairs of its own mode: ``pose6daug.plan.jobs.hard_method_jobs``).

    python -m pose6daug.report.hard_objects --rollouts results/rollouts/base/0/rs_can/0.parquet ... \\
        --pool '["rs_can", ...]' --threshold 0.3 --episodes '{"ep000": "can"}' --seen '["rs_can"]' \\
        --categories '{"rs_can": "can", ...}' --out results/hard/targets.json

Only the rollout tables given are read (``-``: their paths, one per line, from stdin); they must be one policy's
and cover the pool, every one of a pool object: the checkpoint passes exactly the base policy's tables of the
current config, so stale tables in ``results/rollouts`` never enter the choice.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from pose6daug.core import cli
from pose6daug.core.io_utils import read_json, write_json
from pose6daug.report.rollouts import add_rollouts_argument, load_rollouts, rollout_paths

log = logging.getLogger("pose6daug.report.hard_objects")


def hard_objects(
    rates: dict[str, float],
    seen: set[str],
    threshold: float,
    include_unseen: bool = True,
    undoable: set[str] = frozenset(),
) -> dict[str, list[str]]:
    """Hard objects of the pool (``rates``: object id -> success rate) with the reasons each is hard; an object the
    scripted expert cannot do (``undoable``) is none: its failures are the physics', not the policy's."""
    out = {}
    for obj, r in rates.items():
        reasons = [f"success {r:.0%} <= {threshold:.0%}"] if r <= threshold else []
        if include_unseen and obj not in seen:
            reasons.append("never seen in training")
        if reasons and obj not in undoable:
            out[obj] = reasons
    return out


def pair_sources(
    hard: list[str],
    categories: dict[str, str],
    episodes: dict[str, str],
    pairing: str = "category",
    per_object=0,
    fits: dict[str, set[str]] | None = None,
) -> tuple[list[dict], dict[str, str]]:
    """(episode, target) pairs for the hard objects (``episodes``: episode id -> its object's category), and a note
    per object paired outside its category or left unpaired.  ``fits``: episode id -> the targets that fit its
    grasp (the compatibility reports, ``pose6daug.swap.compat``); only fitting pairs are made, where given."""
    if pairing not in ("category", "any"):
        raise ValueError(f"failure_driven.pairing: {pairing!r} is not 'category' or 'any'")
    pairs, notes = [], {}
    for obj in hard:
        fitting = {e for e in episodes if fits is None or obj in fits.get(e, set())}
        eps = (
            [e for e, c in episodes.items() if c == categories[obj] and e in fitting]
            if pairing == "category"
            else []
        )
        if not eps:
            eps = [e for e in episodes if e in fitting]
            if pairing == "category" and eps:
                fit_words = "" if fits is None else " that it fits"
                notes[obj] = (
                    f"no source episode of category {categories[obj]!r}{fit_words}: paired with every episode"
                    f"{fit_words}"
                )
        if not eps:
            notes[obj] = "fits no source episode's grasp (the compatibility reports): not augmented"
        pairs += [{"episode": e, "target": obj} for e in (eps[:per_object] if per_object > 0 else eps)]
    return pairs, notes


def merge_pairs(by_mode: dict[str, list[dict]], hard: list[str], episodes: list[str]) -> list[dict]:
    """Every rescale mode's pairs as one list, each pair once with the modes it is paired under (``rescale_modes``),
    ordered by hard object, then episode: a mode's pairs, taken from it, keep the order :func:`pair_sources` gave
    them."""
    merged: dict[tuple[str, str], dict] = {}
    for mode, pairs in by_mode.items():
        for p in pairs:
            merged.setdefault((p["episode"], p["target"]), {**p, "rescale_modes": []})["rescale_modes"].append(
                mode
            )
    return sorted(merged.values(), key=lambda p: (hard.index(p["target"]), episodes.index(p["episode"])))


def _fits(reports: list[str]) -> dict[str, set[str]]:
    return {r["episode"]: set(r["fitting"]) for r in (read_json(p) for p in reports)}


def training_relation(seen: bool, category_trained: bool) -> str:
    """What the policy's training data held of an object: the object itself, another object of its category, or
    nothing of its category (the library's ``split`` says only which shape family it is)."""
    return "seen object" if seen else "unseen, trained category" if category_trained else "unseen category"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_rollouts_argument(ap, "the base policy's ")
    ap.add_argument("--pool", required=True, help="JSON list of the object ids rolled out")
    ap.add_argument("--threshold", type=float, required=True)
    ap.add_argument("--include-unseen", type=int, default=1)
    ap.add_argument("--seen", required=True, help="JSON list of the object ids in the policy's training data")
    ap.add_argument("--categories", required=True, help="JSON object id -> category")
    ap.add_argument("--episodes", required=True, help="JSON source episode id -> its object's category")
    ap.add_argument("--pairing", default="category")
    ap.add_argument("--per-object", type=int, default=0)
    ap.add_argument("--compat", nargs="*", help="the episodes' compatibility reports (rule compat's)")
    ap.add_argument(
        "--rescale-mode", default="paper", help="the rescale mode of --compat's reports (section swap's)"
    )
    ap.add_argument(
        "--rescale-compat", default="{}", help="JSON: another rescale mode -> the episodes' reports under it"
    )
    ap.add_argument("--expert-rollouts", nargs="*", default=[], help="the scripted expert's rollouts of the pool")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    df = load_rollouts(rollout_paths(args.rollouts))
    if len(policies := sorted(set(df["policy"]))) != 1:
        raise ValueError(f"--rollouts: tables of several policies {policies}; give the base policy's only")
    policy = policies[0]
    pool = json.loads(args.pool)
    if missing := sorted(set(pool) - set(df["object_id"])):
        raise FileNotFoundError(f"--rollouts: no rollouts of pool objects {missing}")
    if extra := sorted(set(df["object_id"]) - set(pool)):
        raise ValueError(f"--rollouts: rollouts of objects {extra} that are not in --pool")
    rates = df.groupby("object_id")["success"].mean().reindex(pool).astype(float).to_dict()
    seen = set(json.loads(args.seen))
    expert = {}
    if args.expert_rollouts:
        ex = load_rollouts(args.expert_rollouts)
        if missing := sorted(set(pool) - set(ex["object_id"])):
            raise FileNotFoundError(f"--expert-rollouts: no rollouts of pool objects {missing}")
        expert = ex.groupby("object_id")["success"].mean().reindex(pool).astype(float).to_dict()
    undoable = {o for o, r in expert.items() if r <= 0}
    hard = hard_objects(rates, seen, args.threshold, bool(args.include_unseen), undoable)
    # Table 1's failure set: the objects the base policy never solved in these rollouts (and the expert can do)
    never_solved = [o for o in pool if rates[o] <= 0 and o not in undoable]
    categories = json.loads(args.categories)
    episodes = json.loads(args.episodes)
    if args.compat is None:
        pairs, notes = pair_sources(list(hard), categories, episodes, args.pairing, args.per_object)
        mode_notes = {}
    else:
        fits = {args.rescale_mode: _fits(args.compat)} | {
            mode: _fits(reports) for mode, reports in json.loads(args.rescale_compat).items()
        }
        chosen = {
            m: pair_sources(list(hard), categories, episodes, args.pairing, args.per_object, f)
            for m, f in fits.items()
        }
        pairs = merge_pairs({m: p for m, (p, _) in chosen.items()}, list(hard), list(episodes))
        notes = chosen[args.rescale_mode][1]
        if len(fits) > 1:  # the other modes' pairs are not the swap's: say under which mode a note holds
            notes = {o: f"{n} (rescale_mode {args.rescale_mode})" for o, n in notes.items()}
        mode_notes = {m: n for m, (_, n) in chosen.items() if m != args.rescale_mode}
    # per hard object, the rescale modes it has pairs under (with compatibility reports)
    paired_under = (
        {o: sorted({m for p in pairs if p["target"] == o for m in p.get("rescale_modes", [])}) for o in hard}
        if args.compat is not None
        else {}
    )
    trained = sorted(set(episodes.values()))
    objects = {
        o: {
            "success": rates[o],
            "rollouts": int((df["object_id"] == o).sum()),
            "category": categories[o],
            "seen_in_training": o in seen,
            "training": training_relation(o in seen, categories[o] in trained),
            "hard": o in hard,
            "reasons": hard.get(o, []),
            **({"expert_success": expert[o], "doable": o not in undoable} if expert else {}),
            **({"note": notes[o]} if o in notes else {}),
            **({"rescale_notes": r} if (r := {m: n[o] for m, n in mode_notes.items() if o in n}) else {}),
            **({"paired_under": paired_under[o]} if o in paired_under else {}),
        }
        for o in pool
    }
    write_json(
        Path(args.out),
        {"policy": policy, "threshold": args.threshold, "pairing": args.pairing, "trained_categories": trained,
         "objects": objects,
         "hard": list(hard), "never_solved": never_solved, "undoable": sorted(undoable),
         "rollout_seeds": sorted({int(s) for s in df["seed"]}),
         "pairs": pairs},
    )  # fmt: skip
    log.info("hard objects: %s; %d (episode, target) pairs", list(hard), len(pairs))
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
