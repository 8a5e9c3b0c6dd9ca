import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from pose6daug.core.geometry import (
    T_cam_world_from_mujoco,
    T_from_pos_quat_wxyz,
    intrinsics_from_fovy,
    inv_T,
    make_T,
    project_points,
    quat_wxyz_from_xyzw,
    quat_xyzw_from_wxyz,
)


def test_opengl_to_opencv_camera_on_a_known_point():
    # A MuJoCo camera at (1, 2, 3) with identity orientation looks down world -z, its image "up" is world +y.
    T_cam_world = T_cam_world_from_mujoco(np.array([1.0, 2.0, 3.0]), np.eye(3).ravel())
    # A point 2 m in front of the camera, 0.5 m to the world +x (image right) and 0.25 m to world +y (image up).
    p_world = np.array([[1.5, 2.25, 1.0]])
    p_cam = p_world @ T_cam_world[:3, :3].T + T_cam_world[:3, 3]
    np.testing.assert_allclose(p_cam[0], [0.5, -0.25, 2.0], atol=1e-12)  # OpenCV: x right, y down, z forward
    K = intrinsics_from_fovy(90.0, 101, 101)  # f = 50.5 / tan(45 deg) = 50.5, centre (50, 50)
    uv, z = project_points(K, T_cam_world, p_world)
    np.testing.assert_allclose(uv[0], [50 + 50.5 * 0.25, 50 - 50.5 * 0.125], atol=1e-9)
    assert z[0] == pytest.approx(2.0)


def test_opencv_camera_frame_is_right_handed_rotation_of_gl_frame():
    R = Rotation.random(random_state=3).as_matrix()
    T = T_cam_world_from_mujoco(np.zeros(3), R.ravel())
    assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
    # The optical axis (OpenCV +z) is the GL camera's -z axis, expressed in the world.
    np.testing.assert_allclose(T[:3, :3].T @ [0, 0, 1], -R[:, 2], atol=1e-12)


def test_inverse_and_composition():
    rng = np.random.default_rng(0)
    Ts = np.stack([make_T(Rotation.random(random_state=i).as_matrix(), rng.normal(size=3)) for i in range(5)])
    np.testing.assert_allclose(inv_T(Ts) @ Ts, np.broadcast_to(np.eye(4), Ts.shape), atol=1e-12)
    np.testing.assert_allclose(inv_T(Ts[0] @ Ts[1]), inv_T(Ts[1]) @ inv_T(Ts[0]), atol=1e-12)


def test_quaternion_orders_round_trip():
    q_xyzw = Rotation.random(random_state=1).as_quat()
    q_wxyz = quat_wxyz_from_xyzw(q_xyzw)
    assert q_wxyz[0] == pytest.approx(q_xyzw[3])
    np.testing.assert_allclose(quat_xyzw_from_wxyz(q_wxyz), q_xyzw)
    T = T_from_pos_quat_wxyz([0, 0, 0], q_wxyz)
    np.testing.assert_allclose(T[:3, :3], Rotation.from_quat(q_xyzw).as_matrix(), atol=1e-12)


def test_look_at_points_the_optical_axis_at_the_target_with_up_up():
    from pose6daug.core.geometry import T_world_cam_look_at, inv_T, project_points

    eye, target = np.array([0.5, -0.4, 1.2]), np.array([0.0, 0.1, 0.8])
    T_world_cam = T_world_cam_look_at(eye, target)
    K = np.array([[100.0, 0, 50], [0, 100.0, 50], [0, 0, 1]])
    uv, z = project_points(K, inv_T(T_world_cam), np.stack([target, target + [0, 0, 0.1]]))
    assert np.allclose(uv[0], [50, 50]) and z[0] > 0  # the target at the principal point, in front
    assert uv[1, 1] < uv[0, 1] and abs(uv[1, 0] - 50) < 1e-9  # world up is image up (v decreases)
    R = T_world_cam[:3, :3]
    assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)


def test_gl_and_cv_camera_frames_convert_both_ways_and_quaternions_round_trip():
    from scipy.spatial.transform import Rotation

    from pose6daug.core.geometry import (
        T_from_pos_quat_wxyz,
        T_world_camcv_from_gl,
        T_world_camgl_from_cv,
        quat_wxyz_from_matrix,
    )

    rng = np.random.default_rng(3)
    R = Rotation.random(random_state=4).as_matrix()
    T = T_from_pos_quat_wxyz(rng.normal(size=3), quat_wxyz_from_matrix(R))
    assert np.allclose(T[:3, :3], R)
    assert np.allclose(T_world_camgl_from_cv(T_world_camcv_from_gl(T)), T)
    gl = T_world_camgl_from_cv(T)
    assert np.allclose(gl[:3, 2], -T[:3, 2]) and np.allclose(gl[:3, 1], -T[:3, 1])  # GL looks down -z, y up
