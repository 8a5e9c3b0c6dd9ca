"""Exports: each camera's calibration beside a LeRobot dataset, GR00T's modality map, and robomimic HDF5, read back
and checked against the episodes they came from and against what lerobot itself reads."""

import json
import os

import h5py
import numpy as np
import pytest

from pose6daug.core.contract import load_episode
from pose6daug.learn.export import export_robomimic, load_calibration

pytestmark = pytest.mark.slow


def _included(workflow_run, name):
    wd = workflow_run["dir"]
    rows = json.loads((wd / "results" / "datasets" / name / "sources.json").read_text())["episodes"]
    rows = sorted((r for r in rows if r["included"]), key=lambda r: r["index"])
    return [(r["index"], r["folder"] if os.path.isabs(r["folder"]) else str(wd / r["folder"])) for r in rows]


def test_each_episode_reads_back_its_cameras_calibration(workflow_run):
    root = workflow_run["dir"] / "results" / "datasets" / "swap"
    info = json.loads((root / "meta" / "calibration.json").read_text())
    assert info["cameras"]["wrist"]["moves"] and not info["cameras"]["left"]["moves"]
    for index, folder in _included(workflow_run, "swap"):
        ep = load_episode(folder, frames=False)
        calib = load_calibration(root, index)
        assert sorted(calib) == sorted(ep.cameras)
        for c in ep.cameras:
            np.testing.assert_array_equal(calib[c][0], ep.K[c])
            np.testing.assert_array_equal(calib[c][1], ep.T_cam_world[c])
            assert calib[c][1].shape == (ep.n_frames, 4, 4)


def test_the_gr00t_modality_map_spans_the_datasets_features(workflow_run):
    root = workflow_run["dir"] / "results" / "datasets" / "swap"
    modality = json.loads((root / "meta" / "modality.json").read_text())
    features = json.loads((root / "meta" / "info.json").read_text())["features"]
    for group, key in (("state", "observation.state"), ("action", "action")):
        spans = sorted((v["start"], v["end"]) for v in modality[group].values())
        assert spans[0][0] == 0 and all(a[1] == b[0] for a, b in zip(spans, spans[1:], strict=False))  # contiguous
        assert spans[-1][1] == features[key]["shape"][0]
    for cam, v in modality["video"].items():
        assert features[v["original_key"]]["dtype"] == "video", cam


def test_the_robomimic_export_holds_the_frames_lerobot_reads(workflow_run, tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = workflow_run["dir"] / "results" / "datasets" / "swap"
    rows = _included(workflow_run, "swap")
    res = export_robomimic([f for _, f in rows], tmp_path / "swap.hdf5")
    ds = LeRobotDataset("pose6daug/swap", root=root, video_backend="pyav")
    with h5py.File(tmp_path / "swap.hdf5", "r") as f:  # robomimic's documented layout
        env_args = json.loads(f["data"].attrs["env_args"])
        assert {"env_name", "type", "env_kwargs"} <= set(env_args) and env_args["type"] == 1
        demos = sorted(f["data"], key=lambda n: int(n.split("_")[1]))
        assert len(demos) == len(rows) == res["demos"] and f["data"].attrs["total"] == res["frames"] == len(ds)
        assert sorted(x.decode() for x in f["mask/train"][()]) == sorted(demos)
        start = 0
        for name, (index, folder) in zip(demos, rows, strict=False):
            g = f["data"][name]
            ep = load_episode(folder)
            T = g.attrs["num_samples"]
            assert T == ep.n_frames and g["actions"].shape == (T, 7) and g["states"].shape[0] == T
            for t in (0, T // 2, T - 1):
                item = ds[start + t]
                assert int(item["episode_index"]) == index
                np.testing.assert_allclose(g["actions"][t], item["env_action"].numpy(), atol=1e-6)
                for c in ep.cameras:
                    img = g["obs"][f"{c}_image"][t]
                    assert img.dtype == np.uint8 and img.shape == ep.frames[c].rgb.shape[1:]
                    np.testing.assert_array_equal(img, ep.frames[c].rgb[t])  # lossless
                    decoded = item[f"observation.images.{c}"].permute(1, 2, 0).numpy() * 255
                    assert np.abs(decoded - img).mean() < 8  # the same frame, through lerobot's lossy video
            np.testing.assert_allclose(g["obs/robot0_eef_pos"][()], ep.matrices("T_world_eef")[:, :3, 3])
            start += T
