"""The GR00T-style policy: it can overfit one episode, training is deterministic, checkpoints are safe to load."""

import json

import numpy as np
import pytest
import torch

from pose6daug.learn.modeling_groot import (
    PolicyConfig,
    action_chunks,
    load_arrays,
    load_checkpoint,
    random_shift,
    train,
)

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


def test_random_shift_translates_each_image_by_at_most_pad():
    imgs = torch.arange(2 * 3 * 1 * 8 * 8, dtype=torch.float32).reshape(2, 3, 1, 8, 8).to(torch.uint8)
    assert torch.equal(random_shift(imgs, 0, np.random.default_rng(0)), imgs)
    out = random_shift(imgs, 2, np.random.default_rng(0))
    assert out.shape == imgs.shape and out.dtype == torch.uint8
    moved = 0
    for a, b in zip(imgs.reshape(-1, 8, 8), out.reshape(-1, 8, 8)):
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
    cfg = PolicyConfig(image_size=32, d_model=64, n_layers=2, chunk=8, steps=1200, batch_size=16, lr=1e-3, shift_px=0,
                       warmup_steps=20)  # fmt: skip
    model, stats, losses = train(arrays, cfg, progress=False)
    assert np.mean(losses[-20:]) < np.mean(losses[:10]) / 10, (np.mean(losses[:10]), np.mean(losses[-20:]))
    chunks, _ = action_chunks(arrays["action"], arrays["episode"], cfg.chunk)
    idx = np.arange(0, len(chunks), 10)
    pred = model.predict(
        torch.from_numpy(arrays["images"][idx]),
        torch.from_numpy(arrays["state"][idx]),
        torch.zeros(len(idx), dtype=torch.long),
        torch.Generator().manual_seed(0),
    ).numpy()
    err = np.abs(pred - chunks[idx]).mean()
    baseline = np.abs(chunks[idx] - arrays["action"].mean(0)).mean()  # predicting the mean action
    assert err < 0.3 * baseline, (err, baseline)


def test_training_is_deterministic(arrays):
    cfg = PolicyConfig(image_size=32, d_model=32, n_layers=1, chunk=4, steps=5, batch_size=4)
    a, _, la = train(arrays, cfg, progress=False)
    b, _, lb = train(arrays, cfg, progress=False)
    assert la == lb
    for (k, x), (_, y) in zip(a.state_dict().items(), b.state_dict().items()):
        assert torch.equal(x, y), k


def test_workflow_checkpoints_record_config_dataset_and_init(workflow_run, tmp_path):
    from pose6daug.learn.train import train_groot_style

    pol = workflow_run["dir"] / "results" / "policies"
    model, ckpt = load_checkpoint(pol / "base" / "0" / "checkpoint.pt")  # weights_only=True inside
    assert ckpt["config"]["d_model"] == 32 and ckpt["code_version"]
    assert ckpt["dataset"]["repo_id"] == "pose6daug/original" and ckpt["dataset"]["n_episodes"] == 1
    ft = json.loads((pol / "hard_ft" / "0" / "train.json").read_text())
    assert ft["regime"] == "finetune" and ft["init"].endswith("policies/base/0")
    assert ft["dataset"]["repo_id"] == "pose6daug/hard"
    with pytest.raises(ValueError, match="another architecture"):
        train_groot_style(
            workflow_run["dir"] / "results" / "datasets" / "swap", "pose6daug/swap",
            {"image_size": 32, "d_model": 64, "steps": 1}, 0, pol / "base" / "0", tmp_path / "x",
        )  # fmt: skip
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="bad.pt: not a loadable checkpoint"):
        load_checkpoint(tmp_path / "bad.pt")


def test_lerobot_policy_route_trains_through_lerobot_train(workflow_run, tmp_path):
    """``policy: lerobot:<type>``: one of lerobot's own policies trained through its entry point, offline."""
    from pose6daug.learn.train import main

    root = workflow_run["dir"] / "results" / "datasets" / "original"
    params = {
        "policy.pretrained_backbone_weights": "null", "policy.dim_model": 32, "policy.dim_feedforward": 64,
        "policy.n_encoder_layers": 1, "policy.n_decoder_layers": 1, "policy.chunk_size": 5,
        "policy.n_action_steps": 5, "steps": 2, "batch_size": 2, "num_workers": 0, "save_freq": 2,
    }  # fmt: skip
    out = tmp_path / "act"
    args = ["--dataset", str(root), "--repo-id", "pose6daug/original", "--policy", "lerobot:act"]
    assert main(args + ["--params", json.dumps(params), "--out", str(out)]) == 0
    rec = json.loads((out / "train.json").read_text())
    assert rec["policy"] == "lerobot:act" and rec["dataset"]["repo_id"] == "pose6daug/original"
    assert list((out / "lerobot").rglob("model.safetensors")), "lerobot-train saved no checkpoint"


def test_rollout_observes_what_training_saw(workflow_run, arrays):
    """Put the rollout env in the recorded episode's first state: the policy's images and state through the rollout
    path equal the dataset's first frame as training loads it (video codec aside).  A camera order, flip, colour
    order, resize or state layout that differs between the two would break it."""
    from pose6daug.core.contract import load_episode
    from pose6daug.core.settings import SceneParams
    from pose6daug.learn.rollout import observe
    from pose6daug.sim.render import MultiCameraRenderer
    from pose6daug.sim.scene import CAMERAS, make_env

    wd = workflow_run["dir"] / "results"
    ep = load_episode(wd / "episodes" / "t000")
    env = make_env(wd / "objects" / ep.meta["object_id"], seed=ep.meta["scene_seed"], horizon=10,
                   scene=SceneParams.from_dict(ep.meta["scene"]), control_freq=ep.meta["fps"])  # fmt: skip
    env.reset()
    env.step(np.zeros(env.action_dim))
    env.sim.set_state_from_flattened(np.asarray(ep.trajectory["sim_state"].iloc[0]))
    env.sim.forward()
    H, W = ep.meta["image_size"]
    cams = ["left", "right", "wrist"]
    with MultiCameraRenderer(env.sim.model._model, {c: CAMERAS[c] for c in cams}, W, H) as r:
        imgs, state, _ = observe(env, r, cams, 32)
    env.close()
    train_imgs = arrays["images"][0].astype(np.float64)  # (views, 3, 32, 32), decoded from the dataset's videos
    err = np.abs(imgs[0].numpy() - train_imgs).mean(axis=(1, 2, 3))
    assert (err < 6).all(), err
    other = np.abs(imgs[0].numpy()[[1, 2, 0]] - train_imgs).mean(axis=(1, 2, 3))
    assert (other > 3 * err).all(), (err, other)  # the check tells the views apart
    np.testing.assert_allclose(state[0].numpy(), arrays["state"][0], atol=1e-6)
