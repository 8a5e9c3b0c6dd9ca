import numpy as np
import pytest
import trimesh

from pose6daug.core.geometry import make_T
from pose6daug.swap.raycast import Lighting, MeshRenderer


def test_box_depth_and_silhouette_from_a_known_camera():
    box = trimesh.creation.box([0.2, 0.2, 0.2])  # centred at the origin
    box.visual.vertex_colors = [200, 100, 50, 255]
    r = MeshRenderer(box, Lighting(ambient=1.0, diffuse=0.0, specular=0.0))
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


def test_corner_normals_are_smooth_on_curved_sides_and_sharp_at_edges():
    import trimesh

    from pose6daug.swap.raycast import corner_normals

    m = trimesh.creation.cylinder(radius=0.03, height=0.1, sections=24)
    n = corner_normals(np.asarray(m.vertices), np.asarray(m.faces))
    corners = np.asarray(m.vertices)[np.asarray(m.faces)]  # (F, 3, 3)
    side = np.abs(m.face_normals[:, 2]) < 0.5
    radial = corners[side][..., :2] / np.linalg.norm(corners[side][..., :2], axis=-1, keepdims=True)
    np.testing.assert_allclose(n[side][..., :2], radial, atol=0.05)  # the radial direction (area-weighted: 3 deg)
    np.testing.assert_allclose(n[side][..., 2], 0.0, atol=1e-9)  # the rim is not rounded into the cap
    cap = ~side
    np.testing.assert_allclose(np.abs(n[cap][..., 2]), 1.0)  # the caps stay flat


def test_bilinear_texels_interpolate_between_neighbours():
    from pose6daug.swap.raycast import bilinear

    tex = np.array([[[0], [100]], [[200], [50]]], np.uint8)
    out = bilinear(tex, np.array([0.0, 0.5, 1.0, 0.5]), np.array([0.0, 0.5, 1.0, 0.0]))
    np.testing.assert_allclose(out[:, 0], [0.0, 87.5, 50.0, 100.0])
