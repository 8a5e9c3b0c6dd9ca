"""Settings of the gr00t_flow policy (:mod:`.modeling_gr00t_flow`), and the check of a workflow's values for it.

Importing this module is cheap (no torch): the workflow checks the policy's settings when the Snakefile is parsed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from pose6daug.core.settings import ConfigError, RolloutParams, Settings, check_setting


@dataclass
class Gr00tFlowConfig(Settings):
    """The gr00t_flow policy's architecture and optimisation (config section ``training.params``, with a policy's
    own ``params`` over it); state and action sizes come from the dataset, the seed and threads from the rule."""

    SECTION: ClassVar[str] = "training.params"
    NOT_IN_SECTION: ClassVar[tuple[str, ...]] = ("state_dim", "action_dim", "seed", "threads")
    cameras: list[str] = field(default_factory=lambda: ["left", "right", "wrist"])
    image_size: int = 64
    # camera -> [x0, y0, x1, y1] (fractions of the frame): the part of that view the policy sees, cropped before
    # the resize, identically in training and rollouts; views not listed are seen whole
    crop: dict[str, list[float]] = field(default_factory=dict)
    d_model: int = 128
    n_heads: int = 4
    n_layers: int = 2
    chunk: int = 16
    flow_steps: int = 10
    # what the policy predicts: "absolute" (the dataset's action: end-effector pose targets, converted to the
    # env's OSC_POSE deltas against the pose at each executed step) or "delta" (the dataset's env_action)
    action_space: str = "absolute"
    state_dim: int = 17  # set from the dataset when training
    action_dim: int = 10
    n_tasks: int = 8
    # optimisation
    steps: int = 1000
    batch_size: int = 32
    lr: float = 3e-4
    weight_decay: float = 1e-4
    warmup_steps: int = 50
    shift_px: int = 4  # random-shift image augmentation during training (pixels at image_size; 0 = off)
    seed: int = 0
    threads: int = 1

    def __post_init__(self):
        check_setting(
            self.action_space in ("absolute", "delta"),
            self.SECTION,
            "action_space",
            "must be 'absolute' (end-effector pose targets) or 'delta' (the env's OSC_POSE action)",
            self.action_space,
        )
        for cam, box in self.crop.items():
            known = f"is not one of cameras {self.cameras}"
            check_setting(cam in self.cameras, self.SECTION, f"crop.{cam}", known, box)
            ok = len(box) == 4 and 0 <= box[0] < box[2] <= 1 and 0 <= box[1] < box[3] <= 1
            check_setting(
                ok, self.SECTION, f"crop.{cam}", "must be [x0, y0, x1, y1] with 0 <= x0 < x1 <= 1, same for y", box
            )
        check_setting(
            self.image_size % 16 == 0,
            self.SECTION,
            "image_size",
            "must be a multiple of 16 (the image encoder halves it four times)",
            self.image_size,
        )
        check_setting(
            self.d_model % self.n_heads == 0,
            self.SECTION,
            "d_model",
            f"must be a multiple of n_heads ({self.n_heads})",
            self.d_model,
        )
        check_setting(
            self.d_model % 2 == 0,
            self.SECTION,
            "d_model",
            "must be even (sinusoidal time embedding)",
            self.d_model,
        )


def check_params(params: dict, rollout: RolloutParams) -> Gr00tFlowConfig:
    """The policy's settings from one trained policy's ``params``, checked against the rollouts' (a chunk of at
    least ``replan`` actions)."""
    cfg = Gr00tFlowConfig.from_dict(params)
    if rollout.replan > cfg.chunk:
        raise ConfigError(
            f"evaluation.params.replan: at most training.params.chunk ({cfg.chunk}). Got {rollout.replan}"
        )
    return cfg
