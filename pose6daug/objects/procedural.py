"""Procedural graspable objects: shape and texture drawn from a seed, per category.

Each generator returns a :class:`TexturedMesh` in the canonical frame (bottom centre at the origin, z up) and an RGB
texture atlas.  ``split='ood'`` draws from different shape families and palettes than ``split='id'``, so held-out
instances differ in shape and appearance, not just in the random draw.  Sizes keep every instance graspable by a
Panda gripper (width across some horizontal axis at most 7 cm, opening 8 cm).
"""

from __future__ import annotations

import numpy as np

from pose6daug.objects.meshes import SIDE_V0, TexturedMesh, box, concatenate, revolve, torus_arc

TEXTURE_SIZE = 256
CATEGORIES = ("bottle", "can", "box", "jar", "cup", "fruit")

# Palettes: in-distribution objects are saturated, held-out ones pastel or dark, with other patterns.
_PALETTE = {
    "id": np.array([[200, 30, 30], [30, 90, 200], [30, 160, 60], [230, 180, 20], [220, 100, 20], [140, 40, 160]]),
    "ood": np.array(
        [[250, 190, 200], [170, 220, 230], [60, 60, 70], [200, 230, 170], [120, 80, 50], [235, 235, 220]]
    ),
}


def _texture(rng: np.random.Generator, split: str, pattern: str) -> np.ndarray:
    """Texture atlas (S, S, 3) uint8: side region on top (image rows for v in [SIDE_V0, 1]), cap strip below."""
    S = TEXTURE_SIZE
    palette = _PALETTE[split]
    base, accent, cap = palette[rng.choice(len(palette), 3, replace=False)]
    side_rows = int(round(S * (1 - SIDE_V0)))
    y, x = np.mgrid[0:side_rows, 0:S] / np.array([side_rows, S])[:, None, None]
    img = np.empty((side_rows, S, 3), float)
    img[:] = base
    if pattern == "band":  # a label band with darker glyph-like marks
        lo = rng.uniform(0.3, 0.45)
        hi = lo + rng.uniform(0.2, 0.35)
        band = (y > lo) & (y < hi)
        img[band] = accent
        marks = (
            band & (np.sin(x * rng.integers(12, 30) * np.pi) > 0.6) & (np.abs(y - (lo + hi) / 2) < (hi - lo) / 5)
        )
        img[marks] = 0.4 * accent
    elif pattern == "stripes":
        freq = rng.integers(3, 8)
        img[np.sin((x + y * rng.uniform(-0.5, 0.5)) * freq * 2 * np.pi) > 0.3] = accent
    elif pattern == "dots":
        freq = rng.integers(5, 10)
        d = (np.mod(x * freq, 1) - 0.5) ** 2 + (np.mod(y * freq * 0.6, 1) - 0.5) ** 2
        img[d < 0.06] = accent
    elif pattern == "checker":
        freq = rng.integers(3, 7)
        img[(np.floor(x * freq * 2) + np.floor(y * freq)) % 2 == 1] = accent
    elif pattern == "speckle":  # fruit skin
        pass
    else:
        raise ValueError(f"unknown texture pattern {pattern!r}")
    img *= 1.0 + rng.normal(0.0, 0.04, size=(side_rows, S, 1))  # paper/skin grain
    atlas = np.empty((S, S, 3), float)
    atlas[:side_rows] = img  # image row 0 is v = 1 (top of the side)
    atlas[side_rows:] = cap
    return np.clip(atlas, 0, 255).astype(np.uint8)


def _smooth_profile(knots_z: list[float], knots_r: list[float], n: int = 40) -> tuple[np.ndarray, np.ndarray]:
    z = np.linspace(knots_z[0], knots_z[-1], n)
    # Monotone cubic (PCHIP) keeps necks and shoulders without overshoot.
    from scipy.interpolate import PchipInterpolator

    return PchipInterpolator(knots_z, knots_r)(z), z


def _bottle(rng, split):
    d = rng.uniform(0.05, 0.066) if split == "id" else rng.uniform(0.045, 0.06)
    h = rng.uniform(0.15, 0.20) if split == "id" else rng.uniform(0.17, 0.20)
    r = d / 2
    neck = rng.uniform(0.28, 0.4) * r
    if split == "id":  # straight body, shoulder, neck
        zk = [0, 0.005, 0.6 * h, 0.78 * h, 0.9 * h, h]
        rk = [0.9 * r, r, r, 0.55 * r, neck, neck]
    else:  # hourglass body with a bulb and a long neck
        zk = [0, 0.005, 0.25 * h, 0.45 * h, 0.62 * h, 0.75 * h, h]
        rk = [0.9 * r, r, 0.7 * r, r, 0.9 * r, neck, neck]
    radius, z = _smooth_profile(zk, rk)
    return revolve(radius, z), ("band" if split == "id" else "stripes")


def _can(rng, split):
    if split == "id":
        d, h = rng.uniform(0.055, 0.066), rng.uniform(0.08, 0.12)
    else:  # tall slim can
        d, h = rng.uniform(0.045, 0.052), rng.uniform(0.13, 0.16)
    r = d / 2
    zk = [0, 0.006, h - 0.008, h]
    rk = [0.85 * r, r, r, 0.85 * r]
    radius, z = np.array(rk), np.array(zk)
    return revolve(radius, z, segments=48), ("band" if split == "id" else "checker")


def _box(rng, split):
    if split == "id":
        w, length, h = rng.uniform(0.05, 0.065), rng.uniform(0.08, 0.11), rng.uniform(0.11, 0.17)
    else:  # squat, near-cubic
        w, length, h = rng.uniform(0.055, 0.065), rng.uniform(0.06, 0.075), rng.uniform(0.06, 0.08)
    return box(w, length, h), ("band" if split == "id" else "dots")


def _jar(rng, split):
    d = rng.uniform(0.055, 0.068)
    h = rng.uniform(0.07, 0.11)
    r = d / 2
    lid = rng.uniform(0.75, 0.95) * r
    if split == "id":  # straight jar with a lid
        zk = [0, 0.004, 0.78 * h, 0.82 * h, 0.84 * h, h]
        rk = [0.95 * r, r, r, lid, lid * 1.02, lid * 1.02]
        radius, z = np.array(rk), np.array(zk)
    else:  # rounded pot-bellied jar
        zk = [0, 0.004, 0.4 * h, 0.8 * h, 0.85 * h, h]
        rk = [0.75 * r, 0.85 * r, r, 0.8 * r, lid * 0.9, lid * 0.9]
        radius, z = _smooth_profile(zk, rk)
    return revolve(radius, z), ("stripes" if split == "id" else "dots")


def _cup(rng, split):
    h = rng.uniform(0.07, 0.10)
    r_top = rng.uniform(0.03, 0.035)
    r_bot = rng.uniform(0.65, 0.85) * r_top
    if split == "id":  # tapered cup
        mesh = revolve(np.array([r_bot, r_top]), np.array([0.0, h]))
        return mesh, "stripes"
    r = rng.uniform(0.027, 0.032)  # straight mug with a handle
    body = revolve(np.array([r, r]), np.array([0.0, h]))
    handle = torus_arc(major=0.3 * h, minor=0.005, centre=np.array([r, 0.0, 0.5 * h]), arc=np.pi * 0.95)
    return concatenate([body, handle]), "checker"


def _fruit(rng, split):
    d = rng.uniform(0.05, 0.065)
    h = rng.uniform(0.8, 1.05) * d if split == "id" else rng.uniform(1.2, 1.45) * d
    r = d / 2
    t0 = 0.5  # a small flat patch at the bottom, so the fruit rests upright
    t = np.linspace(t0, np.pi, 24)
    if split == "id":  # apple/orange-like spheroid
        radius = r * np.sin(t) * (1 + 0.05 * np.sin(2 * t))
    else:  # pear: narrow top
        radius = r * np.sin(t) * (1.0 - 0.35 * ((t - t0) / (np.pi - t0)) ** 2)
    z = h * (np.cos(t0) - np.cos(t)) / (np.cos(t0) + 1.0)
    radius[-1] = 0.0
    return revolve(radius, z, segments=36, cap_bottom=True, cap_top=False), "speckle"


_GENERATORS = {"bottle": _bottle, "can": _can, "box": _box, "jar": _jar, "cup": _cup, "fruit": _fruit}


def generate(category: str, split: str, seed: int) -> tuple[TexturedMesh, np.ndarray]:
    """Mesh (canonical frame) and texture atlas of one procedural instance; deterministic in its arguments."""
    if category not in _GENERATORS:
        raise ValueError(f"unknown procedural category {category!r}; known: {sorted(_GENERATORS)}")
    if split not in _PALETTE:
        raise ValueError(f"split must be 'id' or 'ood'. Got {split!r}")
    rng = np.random.default_rng([seed, CATEGORIES.index(category), 0 if split == "id" else 1])
    mesh, pattern = _GENERATORS[category](rng, split)
    return mesh, _texture(rng, split, pattern)
