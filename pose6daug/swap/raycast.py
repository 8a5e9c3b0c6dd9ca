"""CPU ray casting of one textured mesh into calibrated cameras (open3d ``RaycastingScene``), DESIGN.md section 4.5.

The mesh stays in its own (canonical) frame: one scene per mesh serves every camera and frame; rays are moved into
the object frame with ``T_obj_cam = inv(T_cam_world @ T_world_obj)``.  One ray per pixel centre (OpenCV convention) with direction
``R_obj_cam @ K^-1 [u, v, 1]``, whose camera-frame z is 1, so the hit parameter is the depth along the camera axis.
Colour is the mesh's texture at the interpolated UV, bilinearly filtered (or its vertex colours), lit by a
directional light and an ambient term (two-sided Lambert) with a Blinn-Phong highlight, as MuJoCo's fixed-function
lighting does (its default light specular, the library material's specular and shininess), on normals interpolated
from the face corners: each corner's normal averages the faces around its vertex that meet the corner's face at less
than ``SMOOTH_ANGLE_DEG`` (curved sides shade smoothly, a box's edges and a can's rims stay sharp).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pose6daug.core.geometry import inv_T

SMOOTH_ANGLE_DEG = 40.0
LIGHT_SPECULAR = 0.3  # MuJoCo's default light specular
MATERIAL_SPECULAR, MATERIAL_SHININESS = 0.2, 0.2  # the library's object material (objects.library)


def corner_normals(vertices: np.ndarray, faces: np.ndarray, max_angle_deg: float = SMOOTH_ANGLE_DEG) -> np.ndarray:
    """Unit normals per face corner ``(F, 3, 3)``: the mean of the normals of the faces around the corner's vertex
    (vertices at one position count as one, across UV seams) that are within ``max_angle_deg`` of the corner's own
    face, each weighted by its area (weighting by the angle at the vertex, which is independent of how the sides
    are split into triangles, matched MuJoCo's render 0.3 dB worse on the default pairs)."""
    tri = vertices[faces]  # (F, 3, 3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    fn = cross / np.maximum(np.linalg.norm(cross, axis=1), 1e-12)[:, None]
    vid = np.unique(np.round(vertices, 7), axis=0, return_inverse=True)[1].ravel()
    cv = vid[faces].ravel()  # each corner's (welded) vertex
    cf = np.repeat(np.arange(len(faces)), 3)  # and face
    order = np.argsort(cv, kind="stable")
    sv = cv[order]
    start = np.searchsorted(sv, cv)
    deg = np.searchsorted(sv, cv, side="right") - start
    corner = np.repeat(np.arange(len(cv)), deg)  # every (corner, corner of a face around its vertex) pair
    other = order[start[corner] + np.arange(deg.sum()) - np.repeat(np.cumsum(deg) - deg, deg)]
    g = cf[other]
    near = (fn[cf[corner]] * fn[g]).sum(1) >= np.cos(np.radians(max_angle_deg))
    acc = np.zeros((len(cv), 3))
    np.add.at(acc, corner[near], cross[g[near]])  # the cross product's length is twice the face's area
    acc /= np.maximum(np.linalg.norm(acc, axis=1, keepdims=True), 1e-12)
    return acc.reshape(len(faces), 3, 3)


def bilinear(texture: np.ndarray, row: np.ndarray, col: np.ndarray) -> np.ndarray:
    """Texels at fractional ``(row, col)`` (N,), bilinearly interpolated, (N, C) float."""
    h, w = texture.shape[:2]
    r0, c0 = np.floor(row).astype(int), np.floor(col).astype(int)
    fr, fc = (row - r0)[:, None], (col - c0)[:, None]
    r0, c0 = np.clip(r0, 0, h - 1), np.clip(c0, 0, w - 1)
    r1, c1 = np.clip(r0 + 1, 0, h - 1), np.clip(c0 + 1, 0, w - 1)
    t = texture.astype(np.float64)
    top = t[r0, c0] * (1 - fc) + t[r0, c1] * fc
    bottom = t[r1, c0] * (1 - fc) + t[r1, c1] * fc
    return top * (1 - fr) + bottom * fr


@dataclass
class Lighting:
    direction_world: tuple[float, float, float] = (-0.2, -0.2, -1.0)  # robosuite's table arena light
    ambient: float = 0.55
    diffuse: float = 0.5
    specular: float = LIGHT_SPECULAR * MATERIAL_SPECULAR  # the highlight's strength (0: none)


class MeshRenderer:
    """Renders one mesh (``trimesh.Trimesh`` with texture or vertex colours): colour, depth (m) and mask."""

    def __init__(self, mesh, lighting: Lighting | None = None):
        import open3d as o3d

        self.lighting = lighting or Lighting()
        self.vertices = np.asarray(mesh.vertices, np.float64)
        self.faces = np.asarray(mesh.faces, np.int64)
        if len(self.faces) == 0:
            raise ValueError("mesh has no triangles")
        t = o3d.t.geometry.TriangleMesh()
        t.vertex.positions = o3d.core.Tensor(self.vertices.astype(np.float32))
        t.triangle.indices = o3d.core.Tensor(self.faces.astype(np.int32))
        self.scene = o3d.t.geometry.RaycastingScene()
        self.scene.add_triangles(t)
        self._o3d = o3d
        visual = mesh.visual
        self.uv = None
        self.texture = None
        self.vertex_colors = None
        if getattr(visual, "kind", None) == "texture" and visual.uv is not None:
            image = getattr(visual.material, "baseColorTexture", None) or getattr(visual.material, "image", None)
            if image is not None:
                self.uv = np.asarray(visual.uv, np.float64)
                self.texture = np.asarray(image.convert("RGB"))
        if self.texture is None:
            colour = visual.to_color() if hasattr(visual, "to_color") else visual
            self.vertex_colors = np.asarray(colour.vertex_colors)[:, :3].astype(np.float64)
        normals = np.cross(
            self.vertices[self.faces[:, 1]] - self.vertices[self.faces[:, 0]],
            self.vertices[self.faces[:, 2]] - self.vertices[self.faces[:, 0]],
        )
        self.face_normals = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
        self.corner_normals = corner_normals(self.vertices, self.faces)

    def _pixel_rays(self, K: np.ndarray, height: int, width: int) -> np.ndarray:
        """Camera-frame ray directions (H*W, 3) with z = 1 through every pixel centre, cached per camera."""
        key = (K.tobytes(), height, width)
        cache = self.__dict__.setdefault("_rays", {})
        if key not in cache:
            v, u = np.mgrid[0:height, 0:width]
            cache[key] = np.stack([u, v, np.ones_like(u)], -1).reshape(-1, 3) @ np.linalg.inv(K).T
        return cache[key]

    def _cast(self, K, T_cam_world, T_world_obj, height: int, width: int):
        T_obj_cam = inv_T(T_cam_world @ T_world_obj)
        d_obj = self._pixel_rays(K, height, width) @ T_obj_cam[:3, :3].T
        o_obj = np.broadcast_to(T_obj_cam[:3, 3], d_obj.shape)
        hits = self.scene.cast_rays(self._o3d.core.Tensor(np.concatenate([o_obj, d_obj], 1).astype(np.float32)))
        t = hits["t_hit"].numpy()  # rays of unit camera z: the hit distance is the camera-frame depth
        mask = np.isfinite(t)
        return hits, mask, np.where(mask, t, np.inf).astype(np.float32).reshape(height, width)

    def depth(self, K: np.ndarray, T_cam_world: np.ndarray, T_world_obj: np.ndarray, height: int, width: int):
        """The mesh's depth (H, W) float32, inf off the mesh: :meth:`render` without the shading."""
        return self._cast(K, T_cam_world, T_world_obj, height, width)[2]

    def render(self, K: np.ndarray, T_cam_world: np.ndarray, T_world_obj: np.ndarray, height: int, width: int):
        """``(rgb uint8 (H, W, 3), depth float32 (H, W) with inf off the mesh, mask bool (H, W))`` of the mesh at
        ``T_world_obj`` seen by the camera ``(K, T_cam_world)``."""
        hits, mask, depth = self._cast(K, T_cam_world, T_world_obj, height, width)
        rays_world = self._pixel_rays(K, height, width) @ inv_T(T_cam_world)[:3, :3].T  # view directions
        rgb = np.zeros((height * width, 3), np.float64)
        if mask.any():
            prim = hits["primitive_ids"].numpy()[mask].astype(np.int64)
            bary = hits["primitive_uvs"].numpy()[mask].astype(np.float64)
            w = np.stack([1.0 - bary[:, 0] - bary[:, 1], bary[:, 0], bary[:, 1]], 1)
            tri = self.faces[prim]
            if self.texture is not None:
                uv = np.einsum("nk,nkj->nj", w, self.uv[tri])
                th, tw = self.texture.shape[:2]
                col = np.mod(uv[:, 0], 1.0) * (tw - 1)
                row = (1.0 - np.mod(uv[:, 1], 1.0)) * (th - 1)  # UV v is up, image rows go down
                albedo = bilinear(self.texture, row, col)
            else:
                albedo = np.einsum("nk,nkj->nj", w, self.vertex_colors[tri])
            n_obj = np.einsum("nk,nkj->nj", w, self.corner_normals[prim])
            n_world = n_obj @ T_world_obj[:3, :3].T
            n_world /= np.maximum(np.linalg.norm(n_world, axis=1, keepdims=True), 1e-12)
            to_light = -np.asarray(self.lighting.direction_world, float)
            to_light /= np.linalg.norm(to_light)
            # the side the camera sees: normals turned towards it (two-sided, as MuJoCo lights a mesh's back faces)
            view = -(d_world := rays_world[mask]) / np.linalg.norm(d_world, axis=1, keepdims=True)
            n_world *= np.sign((n_world * view).sum(1, keepdims=True) + 1e-12)
            lam = np.clip(n_world @ to_light, 0.0, None)
            half = to_light + view
            half /= np.maximum(np.linalg.norm(half, axis=1, keepdims=True), 1e-12)
            spec = np.clip((n_world * half).sum(1), 0.0, None) ** (128 * MATERIAL_SHININESS) * (lam > 0)
            shade = self.lighting.ambient + self.lighting.diffuse * lam
            rgb[mask] = albedo * shade[:, None] + 255.0 * self.lighting.specular * spec[:, None]
        return np.clip(rgb, 0, 255).astype(np.uint8).reshape(height, width, 3), depth, mask.reshape(height, width)
