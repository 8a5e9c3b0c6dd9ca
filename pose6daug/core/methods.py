"""The registry of augmentation methods: the one place that says what each method writes and how it is treated.

The workflow's planning (:mod:`pose6daug.plan.jobs`), the rules' wildcard constraints, the datasets and the quality
measures all read this table.  Adding a method means one entry here, its own module (a command line that writes one
episode folder in the source layout plus ``job.json``) and its rule in ``rules/``.

Every method's episode folder ends with ``job.json`` (written last, inside the atomic folder):
``{"method", "valid", "cpu_seconds", "reasons"}``; ``cpu_seconds`` is the CPU time of the whole per-episode job,
writing included, so methods are charged alike.
"""

from __future__ import annotations

from dataclasses import dataclass

from pose6daug.core.io_utils import JOB_FILE  # noqa: F401  the last file of every method's folder


@dataclass(frozen=True)
class Method:
    name: str  # wildcard value, dataset source name and quality-file folder
    label: str  # how tables name it
    rule: str  # the rule that writes one episode
    output: str  # the folder of one episode under results/ (plan.paths.method_folder): over {ep}, {target}, {seed}
    seeds: str  # what {seed} ranges over: "swap.seeds" (seeds) or "baselines.mimicgen.attempts" (a count)
    shared: tuple[str, ...]  # per-source-episode stages it reads; their CPU time counts toward its cost
    simulated: (
        bool  # frames are the simulator's renders of physics it ran: fidelity and replay hold by construction
    )
    object_3d: bool  # it places a 3D object: finger-pad penetration can be measured
    baseline: bool  # opt-in through baselines.methods (the swap always runs)
    batched: bool  # swap.per_job batch jobs write its folders
    # a variant of the swap for the ablation (rule augment_variant): section swap with these settings over it
    swap: tuple[tuple[str, str], ...] = ()


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method(
            "pose6daug", "Pose6DAug (3D swap)", "augment", "augmented/{ep}/{target}/{seed}", "swap.seeds",
            ("poses", "plates"), simulated=False, object_3d=True, baseline=False, batched=True,
        ),
        Method(
            "mimicgen", "MimicGen-style (simulated)", "mimicgen", "baselines/mimicgen/{ep}/{target}/{seed}",
            "baselines.mimicgen.attempts", ("poses",), simulated=True, object_3d=True, baseline=True, batched=False,
        ),
        Method(
            "edit2d", "per-view 2D editing (stands in for VACE)", "edit2d",
            "baselines/edit2d/{ep}/{target}/{seed}", "swap.seeds", ("poses", "plates"), simulated=False,
            object_3d=False, baseline=True, batched=False,
        ),
        # The ablation's variants of the swap (opt-in through baselines.methods, like the baselines): what the swap
        # was before its MuJoCo renderer, the paper's rescale alone, and the appearance ceiling: the whole scene
        # re-rendered by MuJoCo with the target at the swap's pose (not a method for recorded video: a reference).
        *(
            Method(
                f"swap_{r}_{k}", label, "augment_variant", f"ablation/swap_{r}_{k}/{{ep}}/{{target}}/{{seed}}",
                "swap.seeds", ("poses", "plates"), simulated=False, object_3d=True, baseline=True, batched=False,
                swap=(("renderer", r), ("rescale_mode", k)),
            )
            for r, k, label in (
                ("raycast", "fit", "3D swap: ray caster, fit-to-grasp rescale"),
                ("raycast", "paper", "3D swap: ray caster, the paper's rescale"),
                ("simulator", "paper", "3D swap: simulator's render (appearance ceiling), the paper's rescale"),
            )
        ),
        # ... and the swap with the recorded fingers on the same pairs: what retargeting them buys
        Method(
            "swap_fingers_recorded", "3D swap: the recorded fingers (not retargeted)", "augment_variant",
            "ablation/swap_fingers_recorded/{ep}/{target}/{seed}", "swap.seeds", ("poses", "plates"), simulated=False,
            object_3d=True, baseline=True, batched=False, swap=(("fingers", "recorded"),),
        ),
    )
}  # fmt: skip
VARIANTS = [m.name for m in METHODS.values() if m.swap]

# Dataset sources besides the methods: the source episodes themselves, and each method on the failure-driven pairs.
ORIGINAL = "original"
HARD_PREFIX = "hard_"
DATASET_SOURCES = [ORIGINAL, *METHODS, *(HARD_PREFIX + m for m in METHODS)]


def get_method(name: str) -> Method:
    try:
        return METHODS[name]
    except KeyError:
        raise ValueError(f"unknown method {name!r}; known: {', '.join(METHODS)}") from None


def source_method(source: str) -> tuple[Method | None, bool]:
    """A dataset source's method (None for ``original``) and whether it is failure-driven (``hard_<method>``)."""
    if source == ORIGINAL:
        return None, False
    hard = source.startswith(HARD_PREFIX)
    return get_method(source[len(HARD_PREFIX) :] if hard else source), hard
