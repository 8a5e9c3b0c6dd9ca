import numpy as np
import pytest
import trimesh

from pose6daug.objects import procedural
from pose6daug.objects.library import build_object, canonicalise, library_specs, load_object
from pose6daug.plan.config import validate_config

PANDA_MAX_OPENING_M = 0.08


@pytest.fixture(scope="module")
def default_specs():
    return library_specs(validate_config({})["objects"])


def test_default_library_has_the_required_breadth(default_specs):
    specs = default_specs.values()
    assert len(default_specs) >= 24
    procedural_categories = {s["category"] for s in specs if s["source"] == "procedural"}
    assert len(procedural_categories) >= 6
    assert {s["asset"] for s in specs if s["source"] == "robosuite"} == {
        "bottle",
        "can",
        "cereal",
        "milk",
        "bread",
        "lemon",
    }
    for category in procedural_categories:
        splits = {s["split"] for s in specs if s["category"] == category and s["source"] == "procedural"}
        assert splits == {"id", "ood"}, category


def test_procedural_generation_is_deterministic_and_seed_dependent():
    a_mesh, a_tex = procedural.generate("bottle", "id", 7)
    b_mesh, b_tex = procedural.generate("bottle", "id", 7)
    c_mesh, _ = procedural.generate("bottle", "id", 8)
    np.testing.assert_array_equal(a_mesh.vertices, b_mesh.vertices)
    np.testing.assert_array_equal(a_tex, b_tex)
    assert a_mesh.vertices.shape != c_mesh.vertices.shape or not np.allclose(a_mesh.vertices, c_mesh.vertices)


@pytest.mark.parametrize("category", procedural.CATEGORIES)
def test_procedural_meshes_are_closed_canonical_and_graspable(category):
    for split in ("id", "ood"):
        for seed in range(3):
            mesh, texture = procedural.generate(category, split, seed)
            mesh, _ = canonicalise(mesh)
            lo, hi = mesh.bounds
            assert lo[2] == pytest.approx(0.0, abs=1e-12)  # resting on z = 0
            np.testing.assert_allclose((lo[:2] + hi[:2]) / 2, 0.0, atol=1e-12)  # bottom-face centre at origin
            dims = hi - lo
            assert min(dims[0], dims[1]) < PANDA_MAX_OPENING_M - 0.01, (category, split, dims)
            assert 0.03 < dims[2] < 0.25
            tm = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)
            assert tm.volume > 0  # faces wind outwards
            assert texture.shape == (procedural.TEXTURE_SIZE, procedural.TEXTURE_SIZE, 3)
            assert mesh.uv.min() >= 0 and mesh.uv.max() <= 1


def test_ood_instances_differ_in_shape_family():
    # Held-out bottles have an hourglass body: the radius profile is not monotone below the shoulder.
    def radius_profile(mesh):
        z = mesh.vertices[:, 2]
        r = np.hypot(mesh.vertices[:, 0], mesh.vertices[:, 1])
        bins = np.linspace(0.02, 0.6, 12) * z.max()
        return np.array([r[(z > a) & (z < b)].max() for a, b in zip(bins[:-1], bins[1:], strict=False)])

    id_r = radius_profile(procedural.generate("bottle", "id", 0)[0])
    ood_r = radius_profile(procedural.generate("bottle", "ood", 0)[0])
    assert np.ptp(id_r) / id_r.max() < 0.05  # straight body
    assert np.ptp(ood_r) / ood_r.max() > 0.15  # waisted body


def test_library_entry_loads_into_the_simulator_and_rests(object_dir):
    info = load_object(object_dir)
    raw = __import__("json").loads((object_dir / "info.json").read_text())
    assert raw["drop_test"]["settled"] and raw["drop_test"]["tilt_deg"] < 5
    assert 0.05 <= info.mass_kg <= 0.5
    np.testing.assert_array_equal(info.T_body_canon, np.eye(4))
    mesh = info.load_mesh()
    np.testing.assert_allclose(mesh.bounds[1] - mesh.bounds[0], info.dims_m, atol=1e-6)
    assert mesh.visual.uv is not None and len(mesh.visual.uv) == len(mesh.vertices)


def test_robosuite_asset_is_converted_into_the_canonical_frame(tmp_path, default_specs):
    info = build_object(default_specs["rs_cereal"], tmp_path / "rs_cereal")
    lo, hi = trimesh.load(tmp_path / "rs_cereal" / "mesh.glb", force="mesh").bounds
    assert lo[2] == pytest.approx(0.0, abs=1e-6)
    np.testing.assert_allclose(sorted(info["dims_m"]), [0.03, 0.1, 0.15], atol=0.005)  # robosuite's cereal box
    assert info["drop_test"]["settled"]


def test_build_is_atomic_on_failure(tmp_path, default_specs):
    spec = dict(default_specs["can_0"], source="nonsense")
    with pytest.raises(ValueError, match="unknown source"):
        build_object(spec, tmp_path / "can_0")
    assert not (tmp_path / "can_0").exists() and list(tmp_path.iterdir()) == []
