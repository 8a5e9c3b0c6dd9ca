"""The scripted expert as a policy (``kind: expert``): the oracle of the evaluation path.

Nothing is trained: its policy folder holds ``train.json`` (its parameters), and rollouts run
:class:`pose6daug.sim.expert.ScriptedExpert` behind the interface the trained policies have.
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

import numpy as np

from pose6daug.core.io_utils import atomic, read_json, write_json
from pose6daug.core.settings import RolloutParams
from pose6daug.learn.policies.base import TrainJob
from pose6daug.sim.expert import ExpertParams, ScriptedExpert

POLICY_TYPE = "expert"


def train_policy(job: TrainJob) -> dict:
    """Rule ``train`` for the expert: the folder records its parameters (``job.params``), no dataset."""
    expert = ExpertParams(**job.params)
    record = {"policy": POLICY_TYPE, "seed": job.seed, "regime": "none", "params": asdict(expert), "dataset": None}
    with atomic(job.out, folder=True) as tmp:
        write_json(tmp / "train.json", record)
    return record


class ExpertRunner:
    """It reads the simulator (object pose, gripper), not the images, so it asks for no views (``cameras`` empty:
    nothing is rendered) and gives one action per step, closed loop."""

    cameras: list[str] = []

    def __init__(self, policy_dir):
        record = read_json(Path(policy_dir) / "train.json")
        self.expert = ScriptedExpert(ExpertParams(**record.get("params", {})))
        self.env = None

    def reset(self, env) -> None:
        self.env = env
        self.expert.reset(env)

    def act(self, views: dict[str, np.ndarray], state: np.ndarray) -> list[np.ndarray]:
        return [self.expert.act(self.env)]

    def env_action(self, action: np.ndarray, env) -> np.ndarray:
        return action  # the expert speaks the env's OSC_POSE action


def make_runner(policy_dir, seed: int, params: RolloutParams) -> ExpertRunner:
    return ExpertRunner(policy_dir)
