"""The seeded perturbation of the target in the source's canonical frame (DESIGN.md section 4, step 2): rotation
about z, a flip, a shift along the horizontal part of the approach axis; always re-seated on z = 0.  Drawn
here uniformly over the ranges (``swap.perturbation: uniform``, and the MimicGen-style baseline's draw for the same
(episode, target, seed)); by default the swap draws among the poses that pass its grasp checks instead
(:mod:`pose6daug.swap.feasible`)."""

from __future__ import annotations

import zlib

import numpy as np

from pose6daug.core.geometry import rot_z


def perturbation_rng(seed: int, episode: str, target: str) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(episode.encode()), zlib.crc32(target.encode())])


def draw_perturbation(rng: np.random.Generator, params, approach_xy: np.ndarray) -> tuple[float, bool, float]:
    """``(yaw_rad, flip, shift_m)``: the seeded perturbation (also drawn by the MimicGen-style baseline)."""
    yaw = float(rng.uniform(-1, 1) * np.deg2rad(params.rotation_deg))
    flip = bool(rng.uniform() < params.flip_prob)
    shift = float(rng.uniform(-1, 1) * params.shift_m) if np.any(approach_xy) else 0.0
    return yaw, flip, shift


def perturbation_rotation(yaw: float, flip: bool) -> np.ndarray:
    R = rot_z(yaw)
    if flip:
        R = R @ np.diag([1.0, -1.0, -1.0])  # upside down: a half turn about the canonical x axis
    return R


def approach_xy(T_canon_eef: np.ndarray) -> np.ndarray:
    """Unit horizontal part of the approach axis (eef z) in the object's canonical frame; zeros when vertical."""
    a_xy = T_canon_eef[:2, 2]
    n = np.linalg.norm(a_xy)
    return a_xy / n if n > 0.2 else np.zeros(2)


def reseat(vertices: np.ndarray) -> np.ndarray:
    """Translate so the mesh rests on z = 0 (the perturbation never lifts or sinks the object)."""
    out = vertices.copy()
    out[:, 2] -= out[:, 2].min()
    return out
