"""The gr00t_flow policy in the rollout loop: every ``replan`` steps it sees the views of its cameras (cropped and
resized as in training) and the robot state, and predicts an action chunk whose first ``replan`` actions are
executed; an absolute action (an end-effector pose target) becomes the env's OSC_POSE delta against the
end-effector pose at the step it is executed."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from pose6daug.core.settings import RolloutParams
from pose6daug.core.state import OBS_IMAGES, OBS_STATE, to_env_action
from pose6daug.learn.data_reader import policy_view
from pose6daug.learn.policies.gr00t_flow.modeling_gr00t_flow import TASK_INDEX, Gr00tFlowPolicy


def policy_images(views: dict[str, np.ndarray], cameras, image_size: int, crop: dict | None = None) -> np.ndarray:
    """The policy's images ``(views, 3, S, S) uint8``, cropped and resized as training does with the decoded frames
    (:func:`pose6daug.learn.data_reader.policy_view`)."""
    return np.stack([policy_view(views[c], image_size, (crop or {}).get(c)) for c in cameras])


class Gr00tFlowRunner:
    """:meth:`act` gives the first ``replan`` actions of a predicted chunk."""

    def __init__(self, policy_dir, seed: int, replan: int, noise: float = 1.0):
        self.model, _ = Gr00tFlowPolicy.from_checkpoint(Path(policy_dir) / "checkpoint.pt")
        self.cameras = self.model.cfg.cameras
        self.gen = torch.Generator().manual_seed(seed)
        self.replan = replan
        self.noise = noise

    def reset(self, env) -> None:
        self.model.reset()

    def act(self, views: dict[str, np.ndarray], state: np.ndarray) -> list[np.ndarray]:
        cfg = self.model.cfg
        batch = {
            OBS_IMAGES: torch.from_numpy(policy_images(views, self.cameras, cfg.image_size, cfg.crop))[None],
            OBS_STATE: torch.from_numpy(state)[None],
            TASK_INDEX: torch.zeros(1, dtype=torch.long),
        }
        pred = self.model.select_action(batch, self.gen, self.noise)[0].numpy()
        return list(pred[: self.replan])

    def env_action(self, action: np.ndarray, env) -> np.ndarray:
        """The env's OSC_POSE action for one predicted action, at the step it is executed: an absolute target is
        converted against the end-effector pose then (so a chunk does not accumulate drift)."""
        if self.model.cfg.action_space == "absolute":
            return to_env_action(action, env.T_world_eef())
        return np.clip(action, -1, 1)


def make_runner(policy_dir, seed: int, params: RolloutParams) -> Gr00tFlowRunner:
    return Gr00tFlowRunner(policy_dir, seed, params.replan, params.noise)
