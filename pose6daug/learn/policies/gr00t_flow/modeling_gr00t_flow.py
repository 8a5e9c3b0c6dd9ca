"""gr00t_flow: a small GR00T-style flow-matching policy, trainable on CPU.

In the spirit of GR00T N1.5, scaled down: one convolutional image encoder shared by the three views (each view a
grid of tokens, with a learned view embedding), a state encoder (one token), an embodiment/task token, and a
flow-matching action head: a transformer over the noisy action chunk that cross-attends to the observation tokens
and predicts the velocity field; actions are sampled by Euler integration from Gaussian noise.  Training is
:mod:`.training_gr00t_flow`, its settings :mod:`.configuration_gr00t_flow`.

This is not GR00T N1.5 (no pretrained vision-language backbone: nothing can be downloaded here); cluster users with
GPUs and weights can train lerobot's ``groot`` policy on the same datasets instead (``policy: lerobot:groot``).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import nn

from pose6daug.core.state import ACTION, OBS_IMAGES, OBS_STATE
from pose6daug.learn.checkpoint import read_checkpoint
from pose6daug.learn.policies.gr00t_flow.configuration_gr00t_flow import Gr00tFlowConfig

POLICY_TYPE = "gr00t_flow"
# Batch keys besides the observation's and the action's (lerobot's names): the task token's index, and which steps
# of an action chunk are padding past the episode's end.
TASK_INDEX = "task_index"
ACTION_IS_PAD = "action_is_pad"


def _block(cin, cout, k, s):
    return nn.Sequential(nn.Conv2d(cin, cout, k, s, k // 2), nn.GroupNorm(8, cout), nn.SiLU())


class ImageEncoder(nn.Module):
    """uint8 ``(B, 3, S, S)`` -> tokens ``(B, (S/16)^2, d)``: a patchify stem (4x4 patches, as in ConvNeXt and
    ViTs) then two stride-2 convolutions.  The stem is what makes it cheap on CPU: six times less compute per
    training step than a stride-2 5x5 first layer at 64 pixels (measured here), for the same token grid."""

    def __init__(self, d: int):
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(3, 32, 4, 4), nn.GroupNorm(8, 32), nn.SiLU(), _block(32, 64, 3, 2), _block(64, d, 3, 2)
        )

    def forward(self, x):
        f = self.net(x.float() / 127.5 - 1.0)
        return f.flatten(2).transpose(1, 2)


def timestep_embedding(t: torch.Tensor, dim: int) -> torch.Tensor:
    half = dim // 2
    freqs = torch.exp(-math.log(10000.0) * torch.arange(half, dtype=torch.float32) / half)
    args = t[:, None].float() * 1000.0 * freqs[None]
    return torch.cat([torch.cos(args), torch.sin(args)], -1)


class Gr00tFlowPolicy(nn.Module):
    """The policy (:class:`pose6daug.learn.policies.base.Policy`).  A batch holds ``observation.images``
    ``(B, views, 3, S, S) uint8`` (the views of ``cfg.cameras`` as :func:`pose6daug.learn.data_reader.policy_view`
    makes them), ``observation.state (B, state_dim)``, ``task_index (B,)`` and, to train, ``action (B, chunk,
    action_dim)`` with ``action_is_pad (B, chunk)``; states and actions in the env's units (normalised inside with
    the dataset's ``stats``)."""

    def __init__(self, cfg: Gr00tFlowConfig, stats: dict):
        super().__init__()
        self.cfg = cfg
        d = cfg.d_model
        n_tok = (cfg.image_size // 16) ** 2
        self.image_encoder = ImageEncoder(d)
        self.view_embed = nn.Parameter(torch.zeros(len(cfg.cameras), 1, d))
        self.patch_embed = nn.Parameter(torch.randn(1, n_tok, d) * 0.02)
        self.state_encoder = nn.Sequential(nn.Linear(cfg.state_dim, d), nn.SiLU(), nn.Linear(d, d))
        self.task_embed = nn.Embedding(cfg.n_tasks, d)
        self.action_in = nn.Sequential(nn.Linear(cfg.action_dim + d, d), nn.SiLU(), nn.Linear(d, d))
        self.action_pos = nn.Parameter(torch.randn(1, cfg.chunk, d) * 0.02)
        layer = nn.TransformerDecoderLayer(d, cfg.n_heads, 4 * d, dropout=0.0, batch_first=True, norm_first=True)
        self.head = nn.TransformerDecoder(layer, cfg.n_layers)
        self.action_out = nn.Linear(d, cfg.action_dim)
        for k in ("state_mean", "state_std", "action_mean", "action_std"):
            self.register_buffer(k, torch.as_tensor(np.asarray(stats[k], np.float32)))

    @classmethod
    def from_checkpoint(cls, path) -> tuple[Gr00tFlowPolicy, dict]:
        """The policy a ``checkpoint.pt`` of this type holds (loaded with ``weights_only=True``), ready to act, and
        the checkpoint's contents."""
        ckpt = read_checkpoint(path, POLICY_TYPE)
        model = cls(Gr00tFlowConfig.from_dict(ckpt["config"]), ckpt["stats"])
        model.load_state_dict(ckpt["state_dict"])
        model.eval()
        return model, ckpt

    def context(self, images, state, task):
        """Observation tokens: image tokens of every view, the state token and the task token."""
        B, V = images.shape[:2]
        tok = self.image_encoder(images.flatten(0, 1)).view(B, V, -1, self.cfg.d_model)
        tok = (tok + self.patch_embed[:, None] + self.view_embed[None]).flatten(1, 2)
        s = self.state_encoder((state - self.state_mean) / self.state_std)[:, None]
        return torch.cat([tok, s, self.task_embed(task)[:, None]], 1)

    def velocity(self, x_t, t, ctx):
        temb = timestep_embedding(t, self.cfg.d_model)[:, None].expand(-1, x_t.shape[1], -1)
        h = self.action_in(torch.cat([x_t, temb], -1)) + self.action_pos
        return self.action_out(self.head(h, ctx))

    def forward(self, batch: dict) -> tuple[torch.Tensor, dict]:
        """Flow matching: ``x_t = (1 - t) noise + t a``, the target velocity ``a - noise``; padded steps masked."""
        a = (batch[ACTION] - self.action_mean) / self.action_std
        noise = torch.randn_like(a)
        t = torch.rand(a.shape[0])
        x_t = (1 - t)[:, None, None] * noise + t[:, None, None] * a
        ctx = self.context(batch[OBS_IMAGES], batch[OBS_STATE], batch[TASK_INDEX])
        err = (self.velocity(x_t, t, ctx) - (a - noise)) ** 2
        keep = (~batch[ACTION_IS_PAD]).float()[..., None]
        loss = (err * keep).sum() / (keep.sum() * a.shape[-1]).clamp(min=1)
        return loss, {"loss": float(loss.detach())}

    @torch.no_grad()
    def select_action(self, batch: dict, generator: torch.Generator | None = None, noise: float = 1.0):
        """An action chunk ``(B, chunk, A)`` in the env's units, by Euler integration of the velocity field from
        Gaussian noise scaled by ``noise`` (0: from the centre of the noise distribution, deterministic); the
        rollout executes its first ``replan`` actions."""
        images = batch[OBS_IMAGES]
        ctx = self.context(images, batch[OBS_STATE], batch[TASK_INDEX])
        x = noise * torch.randn(images.shape[0], self.cfg.chunk, self.cfg.action_dim, generator=generator)
        n = self.cfg.flow_steps
        for k in range(n):
            t = torch.full((x.shape[0],), k / n)
            x = x + self.velocity(x, t, ctx) / n
        return x * self.action_std + self.action_mean

    def reset(self) -> None:
        """Nothing to forget: every chunk is predicted from the current observation alone."""


def normalisation_stats(arrays: dict) -> dict:
    s, a = arrays["state"], arrays["action"]
    return {
        "state_mean": s.mean(0).tolist(),
        "state_std": np.maximum(s.std(0), 1e-3).tolist(),
        "action_mean": a.mean(0).tolist(),
        "action_std": np.maximum(a.std(0), 1e-3).tolist(),
    }
