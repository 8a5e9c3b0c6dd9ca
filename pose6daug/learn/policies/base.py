"""What every policy type provides, as lerobot's policies do: a model with ``forward`` (the training loss) and
``select_action``, a training entry point taking a :class:`TrainJob`, and a :class:`Runner` for the rollout loop.

Importing this module is cheap (no torch): the registry (:mod:`pose6daug.learn.policies.registry`) is read when the
workflow is parsed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

from pose6daug.core.io_utils import read_json


@runtime_checkable
class Policy(Protocol):
    """A trainable policy (lerobot's ``PreTrainedPolicy`` has the same three methods)."""

    def forward(self, batch: dict) -> tuple[Any, dict]:
        """The training loss of a batch (a scalar tensor) and what to log about it."""

    def select_action(self, batch: dict) -> Any:
        """The actions to execute for a batch of observations."""

    def reset(self) -> None:
        """Forget what was observed (a new episode begins)."""


class Runner(Protocol):
    """A policy in the rollout loop (:mod:`pose6daug.learn.rollout`): it asks for the views of ``cameras`` (none:
    nothing is rendered), gives the actions to execute next, and converts each to the env's action when it is
    executed."""

    cameras: list[str]

    def reset(self, env) -> None: ...

    def act(self, views: dict, state) -> list:
        """The next actions (one or more), from each camera's RGB view ``(H, W, 3) uint8`` and the robot state."""

    def env_action(self, action, env):
        """The env's OSC_POSE action for one action of :meth:`act`, at the step it is executed."""


@dataclass(frozen=True)
class TrainJob:
    """One job of rule ``train``: the policy type (``lerobot:act``: with its variant), the dataset (none for the
    scripted expert), the policy type's parameters, the training seed, the policy folder it continues from, the
    job's CPU threads and the output folder (written atomically)."""

    policy: str
    dataset: Path | None
    repo_id: str | None
    params: dict
    seed: int
    init: Path | None
    threads: int
    out: Path

    @property
    def variant(self) -> str:
        """What follows the type's name (``act`` in ``lerobot:act``); empty for a type without variants."""
        return self.policy.partition(":")[2]

    def dataset_record(self) -> dict:
        """What a policy folder records of its dataset: the summary of the dataset's ``sources.json``."""
        src = read_json(self.dataset / "sources.json") if (self.dataset / "sources.json").exists() else {}
        return {
            "root": str(self.dataset),
            "repo_id": self.repo_id,
            "n_episodes": src.get("n_episodes"),
            "n_frames": src.get("n_frames"),
            "episodes": [r["folder"] for r in src.get("episodes", []) if r.get("included")],
        }
