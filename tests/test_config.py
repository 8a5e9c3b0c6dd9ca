import pytest

from pose6daug.plan.config import ConfigError, load_config, validate_config
from tests.conftest import REPO


def test_default_config_is_valid_and_defaults_are_filled():
    cfg = load_config(REPO / "config.yaml")
    assert cfg["render"]["width"] == 128 and cfg["scene"]["fps"] == 20
    filled = validate_config({})
    assert filled["objects"]["procedural"]["per_category"] == 4 and filled["render"]["cameras"] == [
        "left",
        "right",
        "wrist",
    ]


@pytest.mark.parametrize(
    "bad, named",
    [
        ({"render": {"width": "wide"}}, "render.width"),
        ({"render": {"widht": 64}}, "'widht' was unexpected"),
        ({"scene": {"fps": 0}}, "scene.fps"),
        ({"objects": {"friction": [1.0, 0.1]}}, "objects.friction"),
        ({"episodes": {"../x": {"object": "rs_can", "seed": 0}}}, "episodes"),
        ({"episodes": {"e0": {"object": "rs_can; rm -rf /", "seed": 0}}}, "episodes.e0.object"),
        ({"episodes": {"e0": {"object": "rs_can"}}}, "'seed' is a required property"),
    ],
)
def test_bad_config_names_the_key(bad, named):
    with pytest.raises(ConfigError) as e:
        validate_config(bad, source="my.yaml")
    assert named in str(e.value) and "my.yaml" in str(e.value)


def test_unknown_object_id_lists_the_known_ones():
    with pytest.raises(ConfigError) as e:
        validate_config({"episodes": {"e0": {"object": "teapot", "seed": 0}}})
    msg = str(e.value)
    assert "episodes.e0.object" in msg and "'teapot'" in msg and "rs_can" in msg and "box_0" in msg


def test_unreadable_config_file_is_named(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("render: [unclosed\n")
    with pytest.raises(ConfigError, match="c.yaml: not valid YAML"):
        load_config(p)
