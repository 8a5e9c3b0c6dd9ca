"""Writing augmented episodes: lossless and bit-identical on the way back (through load_episode and plain np.load),
deterministic, and the cheap paths (ISA-L deflate, time-major static depth, rays cast only around the target) give
exactly what the plain ones give."""

import zipfile

import numpy as np
import pytest

from pose6daug.core.contract import load_episode
from pose6daug.core.io_utils import load_npz, save_npz


def _frames(rng, T=40, H=24, W=32):
    static = np.repeat(rng.random((1, H, W), dtype=np.float32), T, 0)  # a fixed camera's depth
    static[10:20, 2:9, 3:5] = rng.random((10, 7, 2), dtype=np.float32)  # something moving through it
    static[0, 0, :3] = (np.nan, np.inf, -0.0)
    return {
        "rgb": rng.integers(0, 256, (T, H, W, 3), dtype=np.uint8),
        "depth": static,
        "moving": rng.random((T, H, W), dtype=np.float32),
        "seg": rng.integers(0, 4, (T, H, W), dtype=np.uint8),
        "hole": rng.random((T, H, W)) > 0.5,
        "strided": rng.random((T, H, 2 * W))[:, :, ::2],
        "scalar": np.float64(3.5),
        "empty": np.zeros((0, 3), np.int32),
    }


def test_npz_round_trip_is_bit_identical_through_load_npz_and_plain_numpy(tmp_path):
    arrays = _frames(np.random.default_rng(0))
    save_npz(tmp_path / "f.npz", **arrays)
    ours = load_npz(tmp_path / "f.npz")
    with np.load(tmp_path / "f.npz", allow_pickle=False) as z:
        plain = {k: z[k] for k in z.files}
    assert sorted(ours) == sorted(plain) == sorted(arrays)
    for k, a in arrays.items():
        for got in (ours[k], plain[k]):
            assert got.dtype == a.dtype and got.shape == a.shape, k
            assert got.tobytes() == np.ascontiguousarray(a).tobytes(), k  # NaN, inf and -0.0 included
        assert ours[k].flags.c_contiguous, k
    assert load_npz(tmp_path / "f.npz", ["seg"]).keys() == {"seg"}


def test_static_depth_is_stored_time_major_and_compact(tmp_path):
    arrays = _frames(np.random.default_rng(1), T=30, H=96, W=96)  # a frame is more than deflate's 32 KB window
    save_npz(tmp_path / "f.npz", depth=arrays["depth"], moving=arrays["moving"])
    with zipfile.ZipFile(tmp_path / "f.npz") as zf:
        ratio = {i.filename: i.file_size / i.compress_size for i in zf.infolist()}
    assert ratio["depth.npy"] > 10  # the repeats are found across frames
    assert ratio["moving.npy"] < 1.5  # noise stays noise (stored in C order)


@pytest.mark.slow
def test_written_frames_are_what_was_composited_and_reruns_give_the_same_arrays(
    workflow_run, tmp_path, monkeypatch
):
    import copy

    import pose6daug.swap.augment as augment
    from pose6daug.core.settings import SwapParams
    from pose6daug.swap.composite import composite
    from pose6daug.swap.plan import load_plates
    from pose6daug.swap.raycast import MeshRenderer

    wd = workflow_run["dir"] / "results"
    inputs = [wd / "episodes" / "t000", wd / "poses" / "t000", wd / "plates" / "t000", wd / "objects" / "rs_can"]
    composited = []
    write = augment.write_augmented_files

    def keep(tmp, ep, meta, frames, traj, mesh, **kw):
        composited.append(copy.deepcopy(frames))
        return write(tmp, ep, meta, frames, traj, mesh, **kw)

    monkeypatch.setattr(augment, "write_augmented_files", keep)
    for out in ("a", "b"):
        augment.augment_episode(*inputs, 0, SwapParams(), tmp_path / out)
    a, b = load_episode(tmp_path / "a"), load_episode(tmp_path / "b")
    for c in a.cameras:
        for key, name in (("rgb", "rgb"), ("depth_m", "depth"), ("seg", "seg")):
            made = getattr(composited[0][c], key)
            for got in (getattr(a.frames[c], key), np.load(tmp_path / "a" / "frames" / f"{c}.npz")[name]):
                assert got.dtype == made.dtype and got.tobytes() == made.tobytes(), (c, key)
            assert getattr(b.frames[c], key).tobytes() == made.tobytes(), (c, key)  # same config and seed

    # Rays cast only around the target give what a whole-image render and composite give (the ray caster's swap).
    augment.augment_episode(*inputs, 0, SwapParams(renderer="raycast"), tmp_path / "r")
    a = load_episode(tmp_path / "r")
    plan = augment.plan_target(*inputs[:2], inputs[3], 0, SwapParams())
    plates = load_plates(inputs[2], plan.ep)
    import trimesh

    renderer = MeshRenderer(trimesh.Trimesh(plan.vertices, plan.faces, visual=plan.visual, process=False))
    H, W = plan.ep.meta["image_size"]
    for c in plan.ep.cameras:
        for t in np.linspace(0, plan.ep.n_frames - 1, 6).round().astype(int):
            r = renderer.render(plan.ep.K[c], plan.ep.T_cam_world[c][t], plan.T_world_tgt[t], H, W)
            rgb, depth, seg = composite(plates[c]["rgb"][t], plates[c]["depth"][t], plates[c]["seg"][t], *r)
            np.testing.assert_array_equal(a.frames[c].rgb[t], rgb)
            np.testing.assert_array_equal(a.frames[c].depth_m[t], depth)
            np.testing.assert_array_equal(a.frames[c].seg[t], seg)
