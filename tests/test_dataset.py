"""LeRobot datasets: written with lerobot's API, read back offline, trainable with lerobot-train."""

import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from pose6daug.core.contract import load_episode
from pose6daug.core.state import to_env_action
from pose6daug.learn.dataset import assemble_dataset, build_dataset, build_part, episode_state

pytestmark = pytest.mark.slow


def _load(root, repo_id):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    return LeRobotDataset(repo_id, root=root, video_backend="pyav")


def test_dataset_round_trip_reads_back_what_was_written(workflow_run):
    wd = workflow_run["dir"] / "results"
    root = wd / "datasets" / "swap"
    sources = json.loads((root / "sources.json").read_text())
    ds = _load(root, "pose6daug/swap")
    included = [r for r in sources["episodes"] if r["included"]]
    assert ds.num_episodes == len(included) == sources["n_episodes"] >= 2
    assert [r["method"] for r in included] == ["original", "pose6daug"]
    # the source episode was encoded once, into its part, which both datasets copy
    original = json.loads((wd / "datasets" / "original" / "sources.json").read_text())
    part = workflow_run["dir"] / "results" / "dataset_parts" / "original" / "0"
    assert included[0]["part"] == original["episodes"][0]["part"] == "results/dataset_parts/original/0"
    for c in ("left", "right", "wrist"):
        rel = f"videos/observation.images.{c}/chunk-000/file-000.mp4"
        ours = _packets(part / rel)
        assert _packets(root / rel)[: len(ours)] == ours == _packets(wd / "datasets" / "original" / rel)
    start = 0
    for r in included:
        ep = load_episode(r["folder"] if os.path.isabs(r["folder"]) else workflow_run["dir"] / r["folder"])
        state, env_action = episode_state(ep), ep.vectors("action").astype(np.float32)
        eef = ep.matrices("T_world_eef")
        for t in (0, ep.n_frames // 2, ep.n_frames - 1):
            item = ds[start + t]
            assert int(item["episode_index"]) == r["index"] and int(item["frame_index"]) == t
            np.testing.assert_array_equal(item["env_action"].numpy(), env_action[t])
            # the action is the pose the step commands, and converts back to the env's action at that pose
            np.testing.assert_allclose(to_env_action(item["action"].numpy(), eef[t]), env_action[t], atol=1e-5)
            np.testing.assert_array_equal(item["observation.state"].numpy(), state[t])
            assert item["task"] == ep.meta["task"]
            for c in ep.cameras:
                img = (item[f"observation.images.{c}"].permute(1, 2, 0).numpy() * 255).astype(np.float64)
                err = np.abs(img - ep.frames[c].rgb[t]).mean()
                assert err < 8, (c, t, err)  # lossy video codec, within a few grey levels
        start += ep.n_frames


def _packets(path) -> list[tuple[bytes, int, int]]:
    import av

    with av.open(str(path)) as c:
        return [(bytes(p), p.pts, p.dts) for p in c.demux(c.streams.video[0]) if p.size]


@pytest.fixture(scope="module")
def two_ways(workflow_run, tmp_path_factory):
    """The source episode and its swap written both ways: encoded together into one dataset (the direct writer),
    and each encoded once into its source's part, then assembled."""
    wd, out = workflow_run["dir"], tmp_path_factory.mktemp("two_ways")
    entries = ["results/episodes/t000", "results/augmented/t000/rs_can/0"]
    folders = [str(wd / e) for e in entries]
    direct = build_dataset(folders, "pose6daug/d", out / "direct", "d", {folders[1]: "pose6daug"})
    parts = [out / "part0", out / "part1"]
    build_part("original", folders[:1], parts[0])
    build_part("pose6daug", folders[1:], parts[1])
    return {"out": out, "direct": direct, "parts": parts, "folders": folders}


def test_a_dataset_assembled_from_parts_reads_back_as_the_direct_build_without_reencoding(two_ways, monkeypatch):
    """Assembling copies the parts' encoded video: no encoder runs, the streams are the parts' packets back to
    back, byte for byte, and every decoded frame, state, action, task and index equals the direct build's."""
    from lerobot.datasets import video_utils

    from pose6daug.learn.data_reader import load_arrays

    def no_encoding(*args, **kwargs):
        raise AssertionError("assembling a dataset encoded video")

    monkeypatch.setattr(video_utils, "encode_video_frames", no_encoding)
    monkeypatch.setattr(video_utils.StreamingVideoEncoder, "__init__", no_encoding)
    out = two_ways["out"]
    src = assemble_dataset(two_ways["parts"], "pose6daug/a", out / "assembled", "a")
    assert [(r["folder"], r["index"], r["method"]) for r in src["episodes"]] == [
        (r["folder"], r["index"], r["method"]) for r in two_ways["direct"]["episodes"]
    ]
    assert [r["part"] for r in src["episodes"]] == [str(p) for p in two_ways["parts"]]
    cams = ["left", "right", "wrist"]
    for c in cams:
        rel = f"videos/observation.images.{c}/chunk-000/file-000.mp4"
        assembled = _packets(out / "assembled" / rel)
        from_parts = [p[0] for part in two_ways["parts"] for p in _packets(part / rel)]
        assert [p[0] for p in assembled] == from_parts
        assert assembled == _packets(out / "direct" / rel)  # the SVT-AV1 encode is deterministic here
    size = load_episode(two_ways["folders"][0]).meta["image_size"][0]
    a = load_arrays(out / "direct", "pose6daug/d", cams, size)  # every frame decoded, at the stored size
    b = load_arrays(out / "assembled", "pose6daug/a", cams, size)
    for k in ("images", "state", "action", "episode", "task"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert a["task_names"] == b["task_names"] and a["n_episodes"] == b["n_episodes"] == 2
    da, db = _load(out / "direct", "pose6daug/d"), _load(out / "assembled", "pose6daug/a")
    for i in (0, 329, 330, len(da) - 1):
        x, y = da[i], db[i]
        assert x["task"] == y["task"]
        for k in ("episode_index", "frame_index", "index", "timestamp", "observation.state", "action"):
            assert np.array_equal(x[k].numpy(), y[k].numpy()), (i, k)
        for c in cams:
            assert np.array_equal(x[f"observation.images.{c}"].numpy(), y[f"observation.images.{c}"].numpy())


def test_assembling_parts_keeps_the_video_span_check(two_ways, tmp_path):
    """A part whose video is a frame shorter than its episode (as a lost frame leaves it) fails the assembly,
    naming the video and the episode, and writes nothing."""
    import pandas as pd

    bad = tmp_path / "part1"
    shutil.copytree(two_ways["parts"][1], bad)
    ep_file = next((bad / "meta" / "episodes").rglob("*.parquet"))
    eps = pd.read_parquet(ep_file)
    eps["videos/observation.images.right/to_timestamp"] -= 1 / 20
    eps.to_parquet(ep_file)
    out = tmp_path / "ds"
    with pytest.raises(RuntimeError, match=r"ds/videos/observation.images.right: episode 1 has \d+ video frames"):
        assemble_dataset([two_ways["parts"][0], bad], "pose6daug/t", out, "t")
    assert not out.exists() and not list(tmp_path.glob(".ds.tmp-*"))


def test_a_slow_encoder_loses_no_frames(workflow_run, tmp_path, monkeypatch):
    """lerobot's streaming encoder drops a frame when its queue stays full for 0.1 s (live recording); a busy node
    once did that to a dataset.  Stall every camera's encoder for its first frames: nothing may be lost."""
    import threading
    import time

    from lerobot.datasets import video_utils

    real, seen, lock = video_utils.Image, {}, threading.Lock()

    class SlowImage:
        @staticmethod
        def fromarray(a):
            with lock:
                n = seen[threading.get_ident()] = seen.get(threading.get_ident(), 0) + 1
            if n <= 4:
                time.sleep(0.25)
            return real.fromarray(a)

    monkeypatch.setattr(video_utils, "Image", SlowImage)
    out = tmp_path / "ds"
    build_dataset([str(workflow_run["dir"] / "results" / "episodes" / "t000")], "pose6daug/t", out, "t")
    assert len(seen) == 3  # one encoder thread per camera, all stalled
    ds = _load(out, "pose6daug/t")
    ep = load_episode(workflow_run["dir"] / "results" / "episodes" / "t000")
    for t in (0, ep.n_frames // 2, ep.n_frames - 1):
        for c in ep.cameras:
            img = (ds[t][f"observation.images.{c}"].permute(1, 2, 0).numpy() * 255).astype(np.float64)
            assert np.abs(img - ep.frames[c].rgb[t]).mean() < 8, (c, t)


def test_a_lost_video_frame_fails_the_build(workflow_run, tmp_path, monkeypatch):
    from lerobot.datasets import video_utils

    real, fed = video_utils.StreamingVideoEncoder.feed_frame, {}

    def lossy(self, key, image):
        fed[key] = fed.get(key, 0) + 1
        if not (key.endswith(".right") and fed[key] == 7):
            real(self, key, image)

    monkeypatch.setattr(video_utils.StreamingVideoEncoder, "feed_frame", lossy)
    out = tmp_path / "ds"
    with pytest.raises(RuntimeError, match=r"ds/videos/observation.images.right: episode 0 has \d+ video frames"):
        build_dataset([str(workflow_run["dir"] / "results" / "episodes" / "t000")], "pose6daug/t", out, "t")
    assert not out.exists() and not list(tmp_path.glob(".ds.tmp-*"))


def test_rejected_episodes_are_left_out_and_recorded(workflow_run, two_ways, tmp_path):
    wd = workflow_run["dir"] / "results"
    bad = tmp_path / "rejected"
    shutil.copytree(wd / "augmented" / "t000" / "rs_can" / "0", bad)
    job = json.loads((bad / "job.json").read_text())
    job.update({"valid": False, "reasons": ["width: test"]})
    (bad / "job.json").write_text(json.dumps(job))
    out = tmp_path / "ds"
    src = build_dataset([str(wd / "episodes" / "t000"), str(bad)], "pose6daug/t", out, "t")
    assert src["n_episodes"] == 1 and src["episodes"][1]["included"] is False
    assert "width: test" in src["episodes"][1]["reason"]
    assert _load(out, "pose6daug/t").num_episodes == 1
    with pytest.raises(FileExistsError, match=str(out)):
        build_dataset([str(wd / "episodes" / "t000")], "pose6daug/t", out, "t")
    # through parts: the rejected episode's part holds only its record, and the dataset lists it with the reason
    part = build_part("pose6daug", [str(bad)], tmp_path / "part_rejected")
    assert part["n_episodes"] == 0 and [p.name for p in (tmp_path / "part_rejected").iterdir()] == ["sources.json"]
    src = assemble_dataset(
        [two_ways["parts"][0], tmp_path / "part_rejected"], "pose6daug/t", tmp_path / "ds2", "t"
    )
    assert [r["included"] for r in src["episodes"]] == [True, False] and src["n_episodes"] == 1
    assert "width: test" in src["episodes"][1]["reason"] and src["episodes"][1]["method"] == "pose6daug"
    assert _load(tmp_path / "ds2", "pose6daug/t").num_episodes == 1
    with pytest.raises(ValueError, match="none of the 1 episodes is valid"):
        assemble_dataset([tmp_path / "part_rejected"], "pose6daug/t", tmp_path / "ds3", "t")


def test_lerobot_train_runs_offline_on_the_dataset(workflow_run, tmp_path):
    root = workflow_run["dir"] / "results" / "datasets" / "original"
    cmd = [
        sys.executable, "-m", "lerobot.scripts.lerobot_train",
        "--dataset.repo_id=pose6daug/original", f"--dataset.root={root}", "--dataset.video_backend=pyav",
        "--policy.type=act", "--policy.pretrained_backbone_weights=null", "--policy.device=cpu",
        "--policy.push_to_hub=false", "--policy.dim_model=32", "--policy.dim_feedforward=64",
        "--policy.n_encoder_layers=1", "--policy.n_decoder_layers=1", "--policy.chunk_size=5",
        "--policy.n_action_steps=5", "--steps=2", "--batch_size=2", "--num_workers=0", "--log_freq=1",
        "--save_checkpoint=false", "--wandb.enable=false", f"--output_dir={tmp_path / 'train'}",
    ]  # fmt: skip
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled")
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600)
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, log[-3000:]
    assert "step:2" in log and "loss:" in log and "End of training" in log
