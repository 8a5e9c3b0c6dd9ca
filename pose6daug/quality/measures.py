"""The quality measures, on arrays: mask IoU, PSNR, SSIM, cross-view reprojection of triangulated mask centroids,
frame-to-frame change in the object region."""

from __future__ import annotations

import numpy as np

from pose6daug.core.geometry import transform_points


# --- metrics ---------------------------------------------------------------------------------------------------
def iou(a: np.ndarray, b: np.ndarray) -> float | None:
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else None


def psnr(a: np.ndarray, b: np.ndarray, region: np.ndarray | None = None) -> float | None:
    """PSNR (dB) of uint8 images over a pixel region (all pixels when ``None``); ``None`` for an empty region,
    ``inf`` for identical pixels."""
    d = (a.astype(np.float64) - b.astype(np.float64)) ** 2
    if region is not None:
        if not region.any():
            return None
        d = d[region]
    mse = float(d.mean())
    return float("inf") if mse == 0 else float(10 * np.log10(255.0**2 / mse))


def ssim_map(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    from skimage.metrics import structural_similarity

    _, m = structural_similarity(a, b, channel_axis=2, data_range=255, full=True)
    return m.mean(axis=2)


def mask_centroid(mask: np.ndarray, min_px: int) -> np.ndarray | None:
    v, u = np.nonzero(mask)
    return np.array([u.mean(), v.mean()]) if len(u) >= min_px else None


def triangulate(Ps: list[np.ndarray], uvs: list[np.ndarray]) -> np.ndarray:
    """Least-squares (DLT) point from two or more 3x4 projection matrices and pixel observations."""
    rows = []
    for P, (u, v) in zip(Ps, uvs, strict=False):
        rows += [u * P[2] - P[0], v * P[2] - P[1]]
    _, _, vt = np.linalg.svd(np.asarray(rows))
    X = vt[-1]
    return X[:3] / X[3]


def cross_view_errors(
    masks: dict, K: dict, T_cam_world: dict, static: list[str], moving: str, frames, min_px: int
):
    """Per frame: pixel distance in ``moving`` between the centre triangulated from ``static`` views' mask
    centroids and the mask centroid in ``moving`` (NaN where a mask is too small)."""
    out = np.full(len(frames), np.nan)
    for i, t in enumerate(frames):
        uvs = [mask_centroid(masks[c][i], min_px) for c in static]
        uv_m = mask_centroid(masks[moving][i], min_px)
        if uv_m is None or any(u is None for u in uvs):
            continue
        Ps = [K[c] @ T_cam_world[c][t][:3] for c in static]
        X = triangulate(Ps, uvs)
        p = K[moving] @ transform_points(T_cam_world[moving][t], X[None])[0]
        if p[2] <= 0:
            continue
        out[i] = float(np.linalg.norm(p[:2] / p[2] - uv_m))
    return out


def static_and_moving(T_cam_world: dict) -> tuple[list[str], str | None]:
    static = [c for c, T in T_cam_world.items() if np.allclose(T, T[0], atol=1e-9)]
    moving = [c for c in T_cam_world if c not in static]
    return static, (moving[0] if moving else None)


def temporal_changes(rgb_a, rgb_b, mask_a, mask_b) -> tuple[np.ndarray, np.ndarray]:
    """Mean absolute change (grey levels) between consecutive sampled frames inside the object region (union of
    both methods' masks at both times), for ``a`` and ``b``."""
    ca, cb = [], []
    for i in range(len(rgb_a) - 1):
        region = mask_a[i] | mask_a[i + 1] | mask_b[i] | mask_b[i + 1]
        if not region.any():
            continue
        ca.append(np.abs(rgb_a[i + 1].astype(float) - rgb_a[i].astype(float))[region].mean())
        cb.append(np.abs(rgb_b[i + 1].astype(float) - rgb_b[i].astype(float))[region].mean())
    return np.asarray(ca), np.asarray(cb)


def _summary(x) -> dict:
    x = np.asarray([v for v in np.ravel(x) if v is not None and np.isfinite(v)], float)
    if len(x) == 0:
        return {"mean": None, "median": None, "n": 0}
    return {"mean": float(x.mean()), "median": float(np.median(x)), "n": int(len(x))}
