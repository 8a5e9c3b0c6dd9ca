import numpy as np
import pytest
import trimesh

from pose6daug.core.geometry import make_T
from pose6daug.swap.raycast import Lighting, MeshRenderer


def test_box_depth_and_silhouette_from_a_known_camera():
    box = trimesh.creation.box([0.2, 0.2, 0.2])  # centred at the origin
    box.visual.vertex_colors = [200, 100, 50, 255]
    r = MeshRenderer(box, Lighting(ambient=1.0, diffuse=0.0))
    K = np.array([[100.0, 0, 49.5], [0, 100.0, 49.5], [0, 0, 1]])
    # Camera 1 m in front of the box's +z face, looking down -z (OpenCV: x right, y down, z forward).
    T_world_cam = make_T(np.diag([1.0, -1.0, -1.0]), [0, 0, 1.1])
    T_cam_world = np.linalg.inv(T_world_cam)
    rgb, depth, mask = r.render(K, T_cam_world, np.eye(4), 100, 100)
    assert depth[49, 49] == pytest.approx(1.0, abs=1e-5)
    assert mask.sum() == pytest.approx(20 * 20, abs=2 * 20 + 2)  # 0.2 m at 1 m with f = 100 -> 20 px
    np.testing.assert_array_equal(rgb[49, 49], [200, 100, 50])
    assert not mask[0, 0] and np.isinf(depth[0, 0])
    # Moving the object 0.5 m away moves the surface 0.5 m deeper.
    _, depth2, _ = r.render(K, T_cam_world, make_T(np.eye(3), [0, 0, -0.5]), 100, 100)
    assert depth2[49, 49] == pytest.approx(1.5, abs=1e-5)


def test_a_mesh_without_triangles_is_refused():
    with pytest.raises(ValueError, match="no triangles"):
        MeshRenderer(trimesh.Trimesh(vertices=np.zeros((3, 3)), faces=np.zeros((0, 3), int)))
