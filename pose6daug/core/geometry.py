"""Rigid transforms and pinhole cameras, in the conventions of DESIGN.md section 2.

Transforms are 4x4 float64 matrices named ``T_<to>_<from>``; quaternions are named by their order
(``quat_wxyz`` is MuJoCo's, ``quat_xyzw`` is robosuite's). Cameras follow OpenCV: x right, y down, z forward,
pixel (0, 0) is the *centre* of the top-left pixel.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

# A MuJoCo/OpenGL camera looks down -z with y up; OpenCV looks down +z with y down.  The two camera frames differ
# by a rotation of pi about x: p_cv = R_CV_GL @ p_gl.
R_CV_GL = np.diag([1.0, -1.0, -1.0])


def make_T(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """4x4 transform from a rotation (3, 3) and a translation (3,)."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def inv_T(T: np.ndarray) -> np.ndarray:
    """Inverse of one transform (4, 4) or a stack (..., 4, 4), using R^T."""
    T = np.asarray(T, dtype=np.float64)
    R = T[..., :3, :3]
    p = T[..., :3, 3]
    out = np.zeros_like(T)
    Rt = np.swapaxes(R, -1, -2)
    out[..., :3, :3] = Rt
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, p)
    out[..., 3, 3] = 1.0
    return out


def quat_xyzw_from_wxyz(quat_wxyz: np.ndarray) -> np.ndarray:
    q = np.asarray(quat_wxyz, dtype=np.float64)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def quat_wxyz_from_xyzw(quat_xyzw: np.ndarray) -> np.ndarray:
    q = np.asarray(quat_xyzw, dtype=np.float64)
    return np.concatenate([q[..., 3:], q[..., :3]], axis=-1)


def quat_wxyz_from_matrix(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (..., 3, 3)."""
    return quat_wxyz_from_xyzw(Rotation.from_matrix(R).as_quat())


def T_from_pos_quat_wxyz(pos: np.ndarray, quat_wxyz: np.ndarray) -> np.ndarray:
    R = Rotation.from_quat(quat_xyzw_from_wxyz(quat_wxyz)).as_matrix()
    return make_T(R, np.asarray(pos, dtype=np.float64))


def T_from_pos_mat(pos: np.ndarray, xmat: np.ndarray) -> np.ndarray:
    """From MuJoCo's ``xpos`` (3,) and row-major ``xmat`` (9,) or (3, 3)."""
    return make_T(np.asarray(xmat, dtype=np.float64).reshape(3, 3), np.asarray(pos, dtype=np.float64))


def rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def T_world_camcv_from_gl(T_world_camgl: np.ndarray) -> np.ndarray:
    """Pose of the OpenCV camera frame from the pose of the MuJoCo/OpenGL camera frame (same optical centre)."""
    T = np.array(T_world_camgl, dtype=np.float64, copy=True)
    T[..., :3, :3] = T[..., :3, :3] @ R_CV_GL.T
    return T


def T_world_cam_look_at(eye: np.ndarray, target: np.ndarray, up=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Pose ``T_world_cam`` of an OpenCV camera at ``eye`` looking at ``target``, with ``up`` pointing up in the
    image (the one look-at: MuJoCo cameras of the scene and the 2D baseline's reference view both use it)."""
    eye = np.asarray(eye, dtype=np.float64)
    z = np.asarray(target, dtype=np.float64) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=np.float64))
    x /= np.linalg.norm(x)
    return make_T(np.stack([x, np.cross(z, x), z], 1), eye)


def T_world_camgl_from_cv(T_world_camcv: np.ndarray) -> np.ndarray:
    """Pose of the MuJoCo/OpenGL camera frame from that of the OpenCV camera frame (inverse of
    :func:`T_world_camcv_from_gl`)."""
    T = np.array(T_world_camcv, dtype=np.float64, copy=True)
    T[..., :3, :3] = T[..., :3, :3] @ R_CV_GL
    return T


def T_cam_world_from_mujoco(cam_xpos: np.ndarray, cam_xmat: np.ndarray) -> np.ndarray:
    """``T_cam_world`` (OpenCV) from MuJoCo's ``data.cam_xpos[i]`` and ``data.cam_xmat[i]``: the one conversion."""
    return inv_T(T_world_camcv_from_gl(T_from_pos_mat(cam_xpos, cam_xmat)))


def intrinsics_from_fovy(fovy_deg: float, width: int, height: int) -> np.ndarray:
    """``K`` (3, 3) of a MuJoCo camera: square pixels, vertical field of view ``fovy``, centred principal point.

    MuJoCo's frustum spans the image edges, so the principal point is at ((W-1)/2, (H-1)/2) in OpenCV's
    pixel-centre convention.
    """
    f = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2.0)
    return np.array([[f, 0.0, (width - 1) / 2.0], [0.0, f, (height - 1) / 2.0], [0.0, 0.0, 1.0]])


def transform_points(T_b_a: np.ndarray, p_a: np.ndarray) -> np.ndarray:
    """Apply ``T_b_a`` (4, 4) to points ``p_a`` (N, 3), or a stack of transforms (..., 4, 4) to a stack of point sets
    (..., N, 3): returns ``p_b`` of the points' shape.  The one point transform of the package."""
    p_a = np.asarray(p_a, dtype=np.float64)
    T_b_a = np.asarray(T_b_a, dtype=np.float64)
    return p_a @ np.swapaxes(T_b_a[..., :3, :3], -1, -2) + T_b_a[..., None, :3, 3]


def project_points(K: np.ndarray, T_cam_world: np.ndarray, p_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Project world points (N, 3): returns pixel coordinates ``uv`` (N, 2) and camera-frame depth ``z`` (N,)."""
    p_cam = transform_points(T_cam_world, p_world)
    z = p_cam[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = (p_cam[:, :2] / z[:, None]) @ K[:2, :2].T + K[:2, 2]
    return uv, z


def pixel_box(K, T_cam_obj, corners, height: int, width: int):
    """``(v0, v1, u0, u1)``: the pixels whose centres can see the box ``corners`` (object frame), a one-pixel margin
    included; ``None`` when none can, the whole image when a corner is not in front of the camera."""
    p = transform_points(T_cam_obj, corners)
    if (p[:, 2] <= 1e-6).any():
        return 0, height, 0, width
    uv = (p @ K.T)[:, :2] / p[:, 2:]
    u0, v0 = np.maximum(np.floor(uv.min(0)).astype(int) - 1, 0)
    u1, v1 = np.minimum(np.ceil(uv.max(0)).astype(int) + 2, (width, height))
    return (v0, v1, u0, u1) if u0 < u1 and v0 < v1 else None


def unproject(depth, K, T_cam_world, mask):
    """World points (N, 3) of the pixels in ``mask``: each pixel's ray through ``K`` at its ``depth`` (metres along
    the camera's z axis), moved into the world by ``inv(T_cam_world)``."""
    v, u = np.nonzero(mask)
    z = depth[v, u].astype(np.float64)
    p_cam = np.stack([(u - K[0, 2]) / K[0, 0] * z, (v - K[1, 2]) / K[1, 1] * z, z], 1)
    return transform_points(inv_T(T_cam_world), p_cam)


def rotation_angle_deg(R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    """Geodesic angle between rotations (..., 3, 3), in degrees."""
    R = np.swapaxes(R_a, -1, -2) @ R_b
    cos = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.rad2deg(np.arccos(np.clip(cos, -1.0, 1.0)))


def check_rigid(T: np.ndarray, where: str, tol: float = 1e-3) -> None:
    """Raise a ValueError naming ``where`` unless every matrix of ``T (..., 4, 4)`` is a finite rigid transform
    (orthonormal rotation with determinant +1, bottom row 0 0 0 1)."""
    T = np.asarray(T, float)
    if T.shape[-2:] != (4, 4):
        raise ValueError(f"{where}: expected 4x4 matrices, got shape {T.shape}")
    M = T.reshape(-1, 4, 4)
    bad = ~np.all(np.isfinite(M), axis=(1, 2))
    if bad.any():
        raise ValueError(f"{where}: matrix {int(np.argmax(bad))} holds non-finite values")
    R = M[:, :3, :3]
    ortho = np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(R)
    row = np.abs(M[:, 3] - [0, 0, 0, 1]).max(axis=1)
    err = np.maximum(np.maximum(ortho, np.abs(det - 1)), row)
    if err.max() > tol:
        i = int(np.argmax(err))
        raise ValueError(
            f"{where}: matrix {i} is not a rigid transform (|R^T R - I| {ortho[i]:.3g}, det {det[i]:.3g}, "
            f"bottom row {M[i, 3].round(4).tolist()})"
        )


def T_obj_canon_at_rest(vertices_obj: np.ndarray, T_world_obj: np.ndarray) -> np.ndarray:
    """The canonical frame (DESIGN.md section 2) of a mesh in the object frame ``obj`` (any origin, any axes), as
    the object rests at ``T_world_obj``: z along the world's up, x along the object's own x axis made horizontal
    (its y axis where x points up), origin at the centre of the bottom face of the bounding box in those axes.
    A mesh already in its canonical frame and resting upright gives the identity, so the swap treats the
    project's episodes and anyone else's alike."""
    R = np.asarray(T_world_obj, float)[:3, :3]
    up = R.T @ np.array([0.0, 0.0, 1.0])  # world up, in the object frame
    x = np.array([1.0, 0.0, 0.0])
    if abs(x @ up) > 0.9:
        x = np.array([0.0, 1.0, 0.0])
    x = x - (x @ up) * up
    x /= np.linalg.norm(x)
    R_obj_canon = np.stack([x, np.cross(up, x), up], axis=1)
    p = np.asarray(vertices_obj, float) @ R_obj_canon  # the vertices in the canonical axes
    lo, hi = p.min(0), p.max(0)
    origin = R_obj_canon @ np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    return make_T(R_obj_canon, origin)
