"""The gr00t_flow policy: it can overfit one episode, training is deterministic, checkpoints are safe to load; and
lerobot's policies through the same training and rollout entry points."""

import json

import numpy as np
import pytest
import torch

from pose6daug.core.state import OBS_IMAGES, OBS_STATE
from pose6daug.learn.data_reader import action_chunks, load_arrays, policy_view
from pose6daug.learn.policies.gr00t_flow.configuration_gr00t_flow import Gr00tFlowConfig
from pose6daug.learn.policies.gr00t_flow.modeling_gr00t_flow import TASK_INDEX, Gr00tFlowPolicy
from pose6daug.learn.policies.gr00t_flow.training_gr00t_flow import random_shift, train, train_policy
from pose6daug.learn.policies.registry import TrainJob

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def arrays(workflow_run):
    root = workflow_run["dir"] / "results" / "datasets" / "original"
    return load_arrays(root, "pose6daug/original", ["left", "right", "wrist"], 32)


def test_action_chunks_stay_inside_their_episode():
    action = np.arange(10, dtype=np.float32)[:, None]
    episode = np.array([0] * 4 + [1] * 6)
    chunks, pad = action_chunks(action, episode, 3)
    np.testing.assert_array_equal(chunks[2, :, 0], [2, 3, 3])  # padded with the episode's last action
    np.testing.assert_array_equal(pad[2], [False, False, True])
    np.testing.assert_array_equal(chunks[4, :, 0], [4, 5, 6])


def test_policy_view_crops_x_then_y_as_fractions_of_the_frame():
    """A marker at a known pixel of a wide frame lands where the crop box puts it (x is the width, y the height;
    a swapped or inverted box would move it), and a view without a box is the whole frame resized."""
    frame = np.zeros((100, 200, 3), np.uint8)
    frame[20:30, 150:160] = 255  # y 20..30, x 150..160
    out = policy_view(frame, 16, [0.5, 0.0, 1.0, 0.5])  # x 100..200, y 0..50 -> x 8..9.6, y 6.4..9.6 at 16 px
    assert out.shape == (3, 16, 16)
    ys, xs = np.nonzero(out[0] > 64)
    assert set(xs) <= {8, 9} and set(ys) <= {6, 7, 8, 9} and len(xs) >= 4, (xs, ys)
    whole = policy_view(frame, 16)
    ys, xs = np.nonzero(whole[0] > 64)
    assert set(xs) <= {12} and set(ys) <= {3, 4}, (xs, ys)  # x 150..160 of 200, y 20..30 of 100


def test_random_shift_translates_each_image_by_at_most_pad():
    imgs = torch.arange(2 * 3 * 1 * 8 * 8, dtype=torch.float32).reshape(2, 3, 1, 8, 8).to(torch.uint8)
    assert torch.equal(random_shift(imgs, 0, np.random.default_rng(0)), imgs)
    out = random_shift(imgs, 2, np.random.default_rng(0))
    assert out.shape == imgs.shape and out.dtype == torch.uint8
    moved = 0
    for a, b in zip(imgs.reshape(-1, 8, 8), out.reshape(-1, 8, 8), strict=True):
        # the centre 4x4 of the shifted image is the original's, offset by (dy, dx) in [-2, 2]
        hits = [
            (dy, dx)
            for dy in range(-2, 3)
            for dx in range(-2, 3)
            if torch.equal(b[2:6, 2:6], a[2 + dy : 6 + dy, 2 + dx : 6 + dx])
        ]
        assert hits, "not a translation"
        moved += hits[0] != (0, 0)
    assert moved >= 4  # of 6 images, almost all move


def test_policy_overfits_one_episode(arrays):
    assert arrays["n_episodes"] == 1
    cfg = Gr00tFlowConfig(image_size=32, d_model=64, n_layers=2, chunk=8, steps=1200, batch_size=16, lr=1e-3,
                          shift_px=0, warmup_steps=20)  # fmt: skip
    model, stats, losses = train(arrays, cfg, progress=False)
    assert np.mean(losses[-20:]) < np.mean(losses[:10]) / 10, (np.mean(losses[:10]), np.mean(losses[-20:]))
    chunks, _ = action_chunks(arrays["action"], arrays["episode"], cfg.chunk)
    idx = np.arange(0, len(chunks), 10)
    batch = {
        OBS_IMAGES: torch.from_numpy(arrays["images"][idx]),
        OBS_STATE: torch.from_numpy(arrays["state"][idx]),
        TASK_INDEX: torch.zeros(len(idx), dtype=torch.long),
    }
    pred = model.select_action(batch, torch.Generator().manual_seed(0)).numpy()
    err = np.abs(pred - chunks[idx]).mean()
    baseline = np.abs(chunks[idx] - arrays["action"].mean(0)).mean()  # predicting the mean action
    assert err < 0.3 * baseline, (err, baseline)


def test_training_is_deterministic(arrays):
    cfg = Gr00tFlowConfig(image_size=32, d_model=32, n_layers=1, chunk=4, steps=5, batch_size=4)
    a, _, la = train(arrays, cfg, progress=False)
    b, _, lb = train(arrays, cfg, progress=False)
    assert la == lb
    for (k, x), (_, y) in zip(a.state_dict().items(), b.state_dict().items(), strict=True):
        assert torch.equal(x, y), k


def test_workflow_checkpoints_record_config_dataset_and_init(workflow_run, tmp_path):
    pol = workflow_run["dir"] / "results" / "policies"
    model, ckpt = Gr00tFlowPolicy.from_checkpoint(pol / "base" / "0" / "checkpoint.pt")  # weights_only=True inside
    assert ckpt["type"] == "gr00t_flow" and ckpt["config"]["d_model"] == 32 and ckpt["code_version"]
    assert json.loads((pol / "base" / "0" / "train.json").read_text())["policy"] == ckpt["type"]
    assert ckpt["dataset"]["repo_id"] == "pose6daug/original" and ckpt["dataset"]["n_episodes"] == 1
    ft = json.loads((pol / "hard_ft" / "0" / "train.json").read_text())
    assert ft["regime"] == "finetune" and ft["init"].endswith("policies/base/0")
    assert ft["dataset"]["repo_id"] == "pose6daug/hard"
    with pytest.raises(ValueError, match="another architecture"):
        train_policy(TrainJob("gr00t_flow", workflow_run["dir"] / "results" / "datasets" / "swap", "pose6daug/swap",
                              {"image_size": 32, "d_model": 64, "steps": 1}, 0, pol / "base" / "0", 1,
                              tmp_path / "x"))  # fmt: skip
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="bad.pt: not a loadable checkpoint"):
        Gr00tFlowPolicy.from_checkpoint(tmp_path / "bad.pt")


@pytest.fixture(scope="module")
def act_policy(workflow_run, tmp_path_factory):
    """``policy: lerobot:act``: lerobot's ACT trained for two steps through ``lerobot-train`` on the test dataset."""
    from pose6daug.learn.train import main

    root = workflow_run["dir"] / "results" / "datasets" / "original"
    params = {
        "policy.pretrained_backbone_weights": "null", "policy.dim_model": 32, "policy.dim_feedforward": 64,
        "policy.n_encoder_layers": 1, "policy.n_decoder_layers": 1, "policy.chunk_size": 5,
        "policy.n_action_steps": 5, "steps": 2, "batch_size": 2, "num_workers": 0, "save_freq": 2,
    }  # fmt: skip
    out = tmp_path_factory.mktemp("act") / "act"
    args = ["--dataset", str(root), "--repo-id", "pose6daug/original", "--policy", "lerobot:act"]
    assert main(args + ["--params", json.dumps(params), "--out", str(out)]) == 0
    return out


def test_lerobot_policy_route_trains_through_lerobot_train(act_policy):
    """``policy: lerobot:<type>``: one of lerobot's own policies trained through its entry point, offline."""
    from pose6daug.learn.policies.lerobot_policy import pretrained_dir

    rec = json.loads((act_policy / "train.json").read_text())
    assert rec["policy"] == "lerobot:act" and rec["dataset"]["repo_id"] == "pose6daug/original"
    assert (pretrained_dir(act_policy) / "model.safetensors").exists(), "lerobot-train saved no checkpoint"


def test_lerobot_fine_tuning_continues_from_the_init_policys_checkpoint(act_policy, tmp_path, monkeypatch):
    """``init`` with a lerobot policy: lerobot-train is pointed at the init policy's saved pretrained_model."""
    from pathlib import Path

    import pose6daug.learn.policies.lerobot_policy as lerobot_policy
    import pose6daug.learn.train as train

    seen = {}
    monkeypatch.setattr(lerobot_policy, "train_lerobot", lambda job, kind, params: seen.update(params) or {"wall_seconds": 0})  # fmt: skip
    args = ["--dataset", "d", "--repo-id", "x/y", "--policy", "lerobot:act", "--init", str(act_policy)]
    assert train.main(args + ["--params", "{}", "--out", str(tmp_path / "ft")]) == 0
    path = Path(seen["policy.pretrained_path"])
    assert (path / "config.json").exists() and (path / "model.safetensors").exists(), path


def test_lerobot_args_the_workflow_sets_itself_are_refused():
    from pose6daug.learn.policies.lerobot_policy import check_lerobot_args

    check_lerobot_args({"policy.chunk_size": 20, "steps": 1000, "policy.device": "cuda", "batch_size": 8})
    for key in ("output_dir", "seed", "dataset.root", "dataset.repo_id", "policy.type", "config_path"):
        with pytest.raises(ValueError, match=f"training.lerobot_args.{key}: set by the workflow"):
            check_lerobot_args({key: "x"})


def _env_at(wd, ep, t: int):
    """The scene of a recorded episode, set to its recorded simulator state at frame ``t``."""
    from pose6daug.core.settings import SceneParams
    from pose6daug.sim.scene import make_env

    env = make_env(wd / "objects" / ep.meta["object_id"], seed=ep.meta["scene_seed"], horizon=10,
                   scene=SceneParams.from_dict(ep.meta["scene"]), control_freq=ep.meta["fps"])  # fmt: skip
    env.reset()
    env.step(np.zeros(env.action_dim))
    env.sim.set_state_from_flattened(np.asarray(ep.trajectory["sim_state"].iloc[t]))
    env.sim.forward()
    return env


def test_lerobot_policy_rolls_out_through_lerobots_own_loading(workflow_run, act_policy, tmp_path):
    """A ``lerobot:<type>`` policy is rolled out: loaded with ``from_pretrained`` and its saved processors, one
    ``select_action`` per step, on observations shaped, scaled and keyed as its dataset's frames."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from pose6daug.core.contract import load_episode
    from pose6daug.core.settings import RolloutParams
    from pose6daug.learn.policies.lerobot_policy import LeRobotRunner
    from pose6daug.learn.rollout import observe, run_rollouts
    from pose6daug.sim.render import MultiCameraRenderer
    from pose6daug.sim.scene import CAMERAS, TASK

    wd = workflow_run["dir"] / "results"
    ep = load_episode(wd / "episodes" / "t000")
    H, W = ep.meta["image_size"]
    runner = LeRobotRunner(act_policy, TASK)
    assert type(runner.policy).__name__ == "ACTPolicy" and runner.cameras == ["left", "right", "wrist"]
    env = _env_at(wd, ep, 0)
    with MultiCameraRenderer(env.sim.model._model, {c: CAMERAS[c] for c in runner.cameras}, W, H) as r:
        views, state = observe(env, r, runner.cameras)
    env.close()
    obs = runner.observation(views, state)
    item = LeRobotDataset("pose6daug/original", root=wd / "datasets" / "original", video_backend="pyav")[0]
    assert obs["task"] == [item["task"]]
    np.testing.assert_array_equal(obs["observation.state"][0].numpy(), item["observation.state"].numpy())
    for c in runner.cameras:
        x, y = obs[f"observation.images.{c}"][0], item[f"observation.images.{c}"]
        assert x.shape == y.shape and x.dtype == y.dtype and float((x - y).abs().mean()) < 6 / 255, c
    runner.reset()
    actions = [runner.act(views, state)[0] for _ in range(6)]  # a new chunk after n_action_steps (5)
    assert all(a.shape == (10,) and np.isfinite(a).all() for a in actions)  # the dataset's absolute action
    env = _env_at(wd, ep, 0)
    step = runner.env_action(actions[0], env)  # the env's OSC_POSE action, against the pose now
    assert step.shape == (7,) and (np.abs(step) <= 1).all() and step[6] in (-1.0, 1.0)
    env.close()
    params = RolloutParams(n=1, horizon=6, replan=2, videos=1, width=W, height=H, fps=ep.meta["fps"],
                           scene=ep.meta["scene"])  # fmt: skip
    df = run_rollouts(act_policy, wd / "objects" / "box_0", 0, params, tmp_path / "0.parquet")
    assert list(df["steps"]) == [6] and (tmp_path / "0_rollout0.mp4").exists()


def test_rollout_observes_what_training_saw(workflow_run, arrays):
    """Put the rollout env in the recorded episode's state: the policy's images and state through the rollout
    path equal the dataset's frame as training loads it (video codec aside), the state exactly (one builder,
    :func:`pose6daug.core.state.robot_state`).  A camera order, flip, colour order, resize or state layout that
    differs between the two would break it."""
    from pose6daug.core.contract import load_episode
    from pose6daug.learn.policies.gr00t_flow.runner_gr00t_flow import policy_images
    from pose6daug.learn.rollout import observe
    from pose6daug.sim.render import MultiCameraRenderer
    from pose6daug.sim.scene import CAMERAS

    wd = workflow_run["dir"] / "results"
    ep = load_episode(wd / "episodes" / "t000")
    crop = {"left": [0.2, 0.2, 0.8, 0.8], "right": [0.1, 0.15, 0.7, 0.75]}
    cropped = load_arrays(
        wd / "datasets" / "original", "pose6daug/original", ["left", "right", "wrist"], 32, crop=crop
    )
    H, W = ep.meta["image_size"]
    cams = ["left", "right", "wrist"]
    closed = np.flatnonzero(ep.trajectory["gripper_closed"].to_numpy())
    closed = int(closed[len(closed) // 2])
    for t in (0, closed):  # open, and holding the object
        env = _env_at(wd, ep, t)
        with MultiCameraRenderer(env.sim.model._model, {c: CAMERAS[c] for c in cams}, W, H) as r:
            views, state = observe(env, r, cams)
        env.close()
        imgs = policy_images(views, cams, 32).astype(np.float64)
        train_imgs = arrays["images"][t].astype(
            np.float64
        )  # (views, 3, 32, 32), decoded from the dataset's videos
        err = np.abs(imgs - train_imgs).mean(axis=(1, 2, 3))
        assert (err < 6).all(), (t, err)
        other = np.abs(imgs[[1, 2, 0]] - train_imgs).mean(axis=(1, 2, 3))
        assert (other > 3 * err).all(), (t, err, other)  # the check tells the views apart
        assert state.dtype == np.float32 and state.shape == (17,)
        np.testing.assert_array_equal(state[:7], arrays["state"][t][:7])  # joints: exactly
        # the gripper's opening, the gap between its pads: from geom positions, a substep behind when recorded
        np.testing.assert_allclose(state[7], arrays["state"][t][7], atol=1e-6)
        # the end-effector pose as recorded is MuJoCo's after the step (kinematics of the last substep's start, as
        # the rollout loop sees it too); set from the state and forwarded here, it is at most a substep ahead
        np.testing.assert_allclose(state[8:], arrays["state"][t][8:], atol=2e-3)
        # a crop of the exocentric views: the same crop on both paths
        crop_imgs = policy_images(views, cams, 32, crop).astype(np.float64)
        err = np.abs(crop_imgs - cropped["images"][t].astype(np.float64)).mean(axis=(1, 2, 3))
        assert (err < 6).all(), (t, err)
        assert np.abs(crop_imgs[:2] - imgs[:2]).mean() > 3 * err.max()  # the crop changed what the views show
