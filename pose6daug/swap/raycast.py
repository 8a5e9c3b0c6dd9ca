"""CPU ray casting of one textured mesh into calibrated cameras (open3d ``RaycastingScene``), DESIGN.md section 4.5.

The mesh stays in its own (canonical) frame: one scene per mesh serves every camera and frame; rays are moved into
the object frame with ``T_obj_cam = inv(T_cam_world @ T_world_obj)``.  One ray per pixel centre (OpenCV convention) with direction
``R_obj_cam @ K^-1 [u, v, 1]``, whose camera-frame z is 1, so the hit parameter is the depth along the camera axis.
Colour is the mesh's texture at the interpolated UV (or its vertex colours), lit by a directional light and an
ambient term (two-sided Lambert), which approximates the scene's lighting.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pose6daug.core.geometry import inv_T


@dataclass
class Lighting:
    direction_world: tuple[float, float, float] = (-0.2, -0.2, -1.0)  # robosuite's table arena light
    ambient: float = 0.55
    diffuse: float = 0.5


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
                albedo = self.texture[np.rint(row).astype(int), np.rint(col).astype(int)].astype(np.float64)
            else:
                albedo = np.einsum("nk,nkj->nj", w, self.vertex_colors[tri])
            n_world = self.face_normals[prim] @ T_world_obj[:3, :3].T
            to_light = -np.asarray(self.lighting.direction_world, float)
            lam = np.abs(n_world @ (to_light / np.linalg.norm(to_light)))  # two-sided Lambert
            rgb[mask] = albedo * (self.lighting.ambient + self.lighting.diffuse * lam)[:, None]
        return np.clip(rgb, 0, 255).astype(np.uint8).reshape(height, width, 3), depth, mask.reshape(height, width)
