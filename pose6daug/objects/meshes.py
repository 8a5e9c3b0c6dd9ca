"""Textured triangle meshes with one UV per vertex, built from numpy arrays (no I/O here).

Texture atlas layout (v up, as in OBJ): the side of an object uses v in [SIDE_V0, 1]; caps, lids and handles use the
strip v in [0, SIDE_V0), which the texture generators paint in a cap colour.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pose6daug.core.geometry import transform_points

SIDE_V0 = 0.25


@dataclass
class TexturedMesh:
    vertices: np.ndarray  # (V, 3) float64, metres
    faces: np.ndarray  # (F, 3) int64, counter-clockwise seen from outside
    uv: np.ndarray  # (V, 2) float64 in [0, 1], v up

    def transformed(self, T: np.ndarray) -> TexturedMesh:
        v = transform_points(T, self.vertices)
        faces = self.faces if np.linalg.det(T[:3, :3]) > 0 else self.faces[:, ::-1]
        return TexturedMesh(v, faces.copy(), self.uv.copy())

    @property
    def bounds(self) -> np.ndarray:
        return np.stack([self.vertices.min(0), self.vertices.max(0)])


def concatenate(parts: list[TexturedMesh]) -> TexturedMesh:
    offsets = np.cumsum([0] + [len(p.vertices) for p in parts[:-1]])
    return TexturedMesh(
        np.concatenate([p.vertices for p in parts]),
        np.concatenate([p.faces + o for p, o in zip(parts, offsets, strict=False)]),
        np.concatenate([p.uv for p in parts]),
    )


def _disk(r: float, z: float, n: int, up: bool, uv_centre: tuple[float, float], uv_radius: float) -> TexturedMesh:
    theta = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([r * np.cos(theta), r * np.sin(theta), np.full(n, z)], 1)
    vertices = np.concatenate([[[0.0, 0.0, z]], ring])
    uv = np.concatenate([[uv_centre], np.stack([np.cos(theta), np.sin(theta)], 1) * uv_radius + uv_centre])
    idx = np.arange(n)
    faces = np.stack([np.zeros(n, int), 1 + idx, 1 + (idx + 1) % n], 1)
    return TexturedMesh(vertices, faces if up else faces[:, ::-1], uv)


def revolve(
    radius: np.ndarray, z: np.ndarray, segments: int = 48, cap_bottom: bool = True, cap_top: bool = True
) -> TexturedMesh:
    """Surface of revolution about z of the profile ``(radius[i], z[i])`` (bottom to top), with cylindrical UVs."""
    radius, z = np.asarray(radius, float), np.asarray(z, float)
    theta = np.linspace(0.0, 2 * np.pi, segments + 1)  # duplicated seam column carries u = 1
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(radius), np.diff(z)))])
    s = arc / arc[-1]
    rr, tt = np.meshgrid(radius, theta, indexing="ij")
    vertices = np.stack([rr * np.cos(tt), rr * np.sin(tt), np.repeat(z[:, None], segments + 1, 1)], -1)
    uu, ss = np.meshgrid(theta / (2 * np.pi), s, indexing="xy")
    uv = np.stack([uu.T, SIDE_V0 + (1.0 - SIDE_V0) * ss.T], -1)
    n_rows, n_cols = len(z), segments + 1
    i, j = np.meshgrid(np.arange(n_rows - 1), np.arange(segments), indexing="ij")
    a = (i * n_cols + j).ravel()
    b, c, d = a + 1, a + n_cols, a + n_cols + 1
    faces = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    parts = [TexturedMesh(vertices.reshape(-1, 3), faces, uv.reshape(-1, 2))]
    if cap_bottom and radius[0] > 1e-6:
        parts.append(_disk(radius[0], z[0], segments, up=False, uv_centre=(0.25, 0.125), uv_radius=0.1))
    if cap_top and radius[-1] > 1e-6:
        parts.append(_disk(radius[-1], z[-1], segments, up=True, uv_centre=(0.75, 0.125), uv_radius=0.1))
    return concatenate(parts)


def box(size_x: float, size_y: float, size_z: float) -> TexturedMesh:
    """Axis-aligned box resting on z = 0, centred in x and y; the four sides wrap around the side texture."""
    hx, hy = size_x / 2, size_y / 2
    corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)]
    perimeter = 2 * (size_x + size_y)
    parts, u0 = [], 0.0
    for k in range(4):
        (x0, y0), (x1, y1) = corners[k], corners[(k + 1) % 4]
        u1 = u0 + np.hypot(x1 - x0, y1 - y0) / perimeter
        v = np.array([[x0, y0, 0.0], [x1, y1, 0.0], [x1, y1, size_z], [x0, y0, size_z]])
        uv = np.array([[u0, SIDE_V0], [u1, SIDE_V0], [u1, 1.0], [u0, 1.0]])
        parts.append(TexturedMesh(v, np.array([[0, 1, 2], [0, 2, 3]]), uv))
        u0 = u1
    for z, up, uc in ((0.0, False, 0.25), (size_z, True, 0.75)):
        v = np.array([[x, y, z] for x, y in corners])
        uv = np.array([[uc - 0.1, 0.05], [uc + 0.1, 0.05], [uc + 0.1, 0.2], [uc - 0.1, 0.2]])
        f = np.array([[0, 1, 2], [0, 2, 3]])
        parts.append(TexturedMesh(v, f if up else f[:, ::-1], uv))
    return concatenate(parts)


def torus_arc(
    major: float, minor: float, centre: np.ndarray, arc: float = np.pi, n_major: int = 16, n_minor: int = 10
) -> TexturedMesh:
    """Part of a torus in the x-z plane (a mug handle), textured with the cap colour."""
    a = np.linspace(-arc / 2, arc / 2, n_major)
    b = np.linspace(0.0, 2 * np.pi, n_minor, endpoint=False)
    aa, bb = np.meshgrid(a, b, indexing="ij")
    ring = major + minor * np.cos(bb)
    vertices = np.stack([ring * np.cos(aa), minor * np.sin(bb), ring * np.sin(aa)], -1).reshape(-1, 3)
    vertices = vertices + centre
    i, j = np.meshgrid(np.arange(n_major - 1), np.arange(n_minor), indexing="ij")
    p = (i * n_minor + j).ravel()
    q = (i * n_minor + (j + 1) % n_minor).ravel()
    faces = np.concatenate([np.stack([p, p + n_minor, q + n_minor], 1), np.stack([p, q + n_minor, q], 1)])
    uv = np.tile([0.5, 0.125], (len(vertices), 1))
    return TexturedMesh(vertices, faces[:, ::-1], uv)
