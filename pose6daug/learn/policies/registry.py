"""The policy types, by the name the config gives them (``training.policy``, or a policy's ``kind: expert``).

Training (:mod:`pose6daug.learn.train`), rollouts (:mod:`pose6daug.learn.rollout`) and the workflow's parse-time
checks (:mod:`pose6daug.plan.config`) look a type up here, and nowhere else.  Each type has a configuration check
(cheap: importing this module imports no torch, so the Snakefile parses without it), a training entry point and a
rollout runner (both imported when used).  A type with variants takes its variant after a colon: ``lerobot:act``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pose6daug.core.io_utils import read_json
from pose6daug.core.settings import RolloutParams, Settings
from pose6daug.learn.policies.base import Policy, Runner, TrainJob
from pose6daug.learn.policies.gr00t_flow.configuration_gr00t_flow import Gr00tFlowConfig
from pose6daug.learn.policies.gr00t_flow.configuration_gr00t_flow import check_params as check_gr00t_flow
from pose6daug.learn.policies.lerobot_policy import check_lerobot_args

__all__ = [
    "POLICIES",
    "Policy",
    "PolicyType",
    "Runner",
    "TrainJob",
    "get_policy",
    "load_runner",
    "recorded_policy",
]


@dataclass(frozen=True)
class PolicyType:
    """One policy type.  ``params_key``: the section of ``training`` its parameters come from (empty: none), with
    each policy's own ``params`` over them if ``overrides``; ``check(params, rollout)`` raises on a bad value;
    ``train(job)`` writes the policy folder (``train.json`` recording the type among its files) and returns the
    record; ``runner(policy_dir, seed, rollout_params)`` loads a trained folder for the rollout loop."""

    name: str
    description: str
    train: Callable[[TrainJob], dict]
    runner: Callable[[Path, int, RolloutParams], Runner]
    check: Callable[[dict, RolloutParams], object] = lambda params, rollout: None
    config: type[Settings] | None = None
    params_key: str = ""
    overrides: bool = False
    needs_dataset: bool = True
    variants: bool = False

    def display(self) -> str:
        return f"{self.name}:<type>" if self.variants else self.name


def _train_gr00t_flow(job):
    from pose6daug.learn.policies.gr00t_flow.training_gr00t_flow import train_policy

    return train_policy(job)


def _run_gr00t_flow(policy_dir, seed, params):
    from pose6daug.learn.policies.gr00t_flow.runner_gr00t_flow import make_runner

    return make_runner(policy_dir, seed, params)


def _train_lerobot(job):
    from pose6daug.learn.policies.lerobot_policy import train_policy

    return train_policy(job)


def _run_lerobot(policy_dir, seed, params):
    from pose6daug.learn.policies.lerobot_policy import make_runner

    return make_runner(policy_dir, seed, params)


def _train_expert(job):
    from pose6daug.learn.policies.expert import train_policy

    return train_policy(job)


def _run_expert(policy_dir, seed, params):
    from pose6daug.learn.policies.expert import make_runner

    return make_runner(policy_dir, seed, params)


POLICIES: dict[str, PolicyType] = {
    p.name: p
    for p in [
        PolicyType(
            "gr00t_flow",
            "a small GR00T-style flow-matching policy, trainable on CPU (pose6daug.learn.policies.gr00t_flow)",
            _train_gr00t_flow,
            _run_gr00t_flow,
            check=check_gr00t_flow,
            config=Gr00tFlowConfig,
            params_key="params",
            overrides=True,
        ),
        PolicyType(
            "lerobot",
            "one of lerobot's own policies (lerobot:act, lerobot:groot, ...), trained with lerobot-train",
            _train_lerobot,
            _run_lerobot,
            check=lambda params, rollout: check_lerobot_args(params),
            params_key="lerobot_args",
            variants=True,
        ),
        PolicyType(
            "expert",
            "the scripted expert behind the rollout interface (kind: expert): nothing trained, no dataset",
            _train_expert,
            _run_expert,
            needs_dataset=False,
        ),
    ]
}


def get_policy(name: str) -> PolicyType:
    """The type ``name`` stands for (``lerobot:act``: the type ``lerobot``); an unknown name, or a variant where
    none goes (or none where one must), raises ``ValueError`` listing the known names."""
    base, colon, variant = name.partition(":")
    p = POLICIES.get(base)
    if p is None or p.variants != bool(colon) or (colon and not variant):
        known = ", ".join(q.display() for q in POLICIES.values())
        raise ValueError(f"unknown policy type {name!r}; known: {known}")
    return p


def recorded_policy(policy_dir) -> str:
    """The policy type a rule ``train`` folder records (its ``train.json``)."""
    path = Path(policy_dir) / "train.json"
    if not path.exists():
        raise FileNotFoundError(f"{policy_dir}: no train.json (not a policy folder of rule train)")
    return read_json(path)["policy"]


def load_runner(policy_dir, seed: int, params: RolloutParams) -> Runner:
    """The policy a rule ``train`` folder holds, ready for the rollout loop."""
    return get_policy(recorded_policy(policy_dir)).runner(Path(policy_dir), seed, params)
