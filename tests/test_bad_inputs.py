"""A catalogue of bad inputs: each fails with a message naming the file (or config key) and the problem, writes no
output, and leaves what was already computed as it was.  The README's troubleshooting section lists them."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from pose6daug.core.settings import SwapParams
from pose6daug.plan.config import ConfigError, validate_config
from pose6daug.swap.augment import augment_episode
from tests.conftest import TEST_CONFIG, run_snakemake

pytestmark = pytest.mark.slow


def _tree_digest(root: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        if p.is_file():
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def _rewrite_npz(path: Path, change) -> None:
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    change(arrays)
    with open(path, "wb") as f:  # np.savez would append .npz to a path without it
        np.savez(f, **arrays)


def _truncate(path: Path) -> None:
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 3])


def _meta(key, value=None, drop=False):
    def change(d: Path):
        m = json.loads((d / "episode" / "meta.json").read_text())
        if drop:
            m.pop(key)
        else:
            m[key] = value
        (d / "episode" / "meta.json").write_text(json.dumps(m))

    return change


def _traj(change_df):
    def change(d: Path):
        p = d / "episode" / "trajectory.parquet"
        change_df(pd.read_parquet(p)).to_parquet(p)

    return change


def _scale_first(key):
    def change(a):
        a[key] = a[key].copy()
        a[key][0, :3, :3] *= 2.0

    return change


def _nan_pose(a):
    a["T_world_obj_kinematic"] = a["T_world_obj_kinematic"].copy()
    a["T_world_obj_kinematic"][10, 0, 3] = np.nan


# (case, how to break a copy of the test episode's inputs, the expected message: file and problem)
EPISODE_CASES = [
    ("meta.json not JSON", lambda d: (d / "episode" / "meta.json").write_text("{"), r"meta\.json: not valid JSON"),
    ("meta.json missing field", _meta("fps", drop=True), r"meta\.json: missing field 'fps'"),
    ("trajectory missing column", _traj(lambda df: df.drop(columns=["T_world_eef"])),
     r"trajectory\.parquet: missing columns \['T_world_eef'\]"),
    ("trajectory corrupt", lambda d: _truncate(d / "episode" / "trajectory.parquet"),
     r"trajectory\.parquet: cannot be read as parquet"),
    ("trajectory non-rigid pose", _traj(lambda df: df.assign(T_world_eef=[np.r_[2 * r[:3], r[3:]] if i == 5 else r
                                                                         for i, r in enumerate(df["T_world_eef"])])),
     r"trajectory\.parquet: column 'T_world_eef': matrix 5 is not a rigid transform"),
    ("camera missing", lambda d: _rewrite_npz(d / "episode" / "cameras.npz", lambda a: a.pop("K_wrist")),
     r"cameras\.npz: missing array 'K_wrist' for camera 'wrist'"),
    ("camera extra", lambda d: _rewrite_npz(d / "episode" / "cameras.npz",
                                            lambda a: a.update(K_top=a["K_left"], T_cam_world_top=a["T_cam_world_left"])),
     r"cameras\.npz: arrays \['K_top', 'T_cam_world_top'\] for cameras that meta\.json does not list"),
    ("camera pose non-rigid", lambda d: _rewrite_npz(d / "episode" / "cameras.npz", _scale_first("T_cam_world_left")),
     r"cameras\.npz: T_cam_world_left: matrix 0 is not a rigid transform"),
    ("camera intrinsics invalid", lambda d: _rewrite_npz(d / "episode" / "cameras.npz",
                                                         lambda a: a.update(K_left=-a["K_left"])),
     r"cameras\.npz: K_left must be a finite \(3, 3\) intrinsic matrix with positive focal lengths"),
    ("frame count disagrees", lambda d: _rewrite_npz(d / "episode" / "frames" / "left.npz",
                                                     lambda a: a.update(rgb=a["rgb"][1:])),
     r"left\.npz: array 'rgb' must have shape \(\d+, 96, 96, 3\)"),
    ("frames corrupt", lambda d: _truncate(d / "episode" / "frames" / "right.npz"),
     r"right\.npz: cannot be read as \.npz"),
    ("frames wrong dtype", lambda d: _rewrite_npz(d / "episode" / "frames" / "wrist.npz",
                                                  lambda a: a.update(depth=a["depth"].astype(np.float64))),
     r"wrist\.npz: array 'depth' must be float32, got float64"),
    ("poses NaN", lambda d: _rewrite_npz(d / "poses" / "poses.npz", _nan_pose),
     r"poses\.npz: array 'T_world_obj_kinematic': matrix 10 holds non-finite values"),
    ("poses non-rigid", lambda d: _rewrite_npz(d / "poses" / "poses.npz", _scale_first("T_world_obj_kinematic")),
     r"poses\.npz: array 'T_world_obj_kinematic': matrix 0 is not a rigid transform"),
    ("poses of another episode", lambda d: _rewrite_npz(d / "poses" / "poses.npz",
                                                        lambda a: a.update(T_world_obj_kinematic=a["T_world_obj_kinematic"][:-7])),
     r"poses\.npz: \d+ poses for an episode of \d+ frames"),
    ("plate missing for a camera", lambda d: (d / "plates" / "wrist.npz").unlink(),
     r"wrist\.npz: no plate for camera 'wrist'"),
    ("plate of another episode", lambda d: _rewrite_npz(d / "plates" / "left.npz", lambda a: a.update(rgb=a["rgb"][:-3])),
     r"left\.npz: rgb of shape \(\d+, 96, 96, 3\); the episode has \d+ frames of 96x96"),
    ("target info.json missing field", lambda d: (d / "target" / "info.json").write_text(
        json.dumps({k: v for k, v in json.loads((d / "target" / "info.json").read_text()).items() if k != "dims_m"})),
     r"target/info\.json: missing field 'dims_m'"),
]  # fmt: skip


@pytest.fixture(scope="module")
def source_inputs(workflow_run):
    wd = workflow_run["dir"] / "results"
    return {
        "episode": wd / "episodes" / "t000",
        "poses": wd / "poses" / "t000",
        "plates": wd / "plates" / "t000",
        "target": wd / "objects" / "rs_can",
    }


@pytest.mark.parametrize("case,corrupt,message", EPISODE_CASES, ids=[c[0] for c in EPISODE_CASES])
def test_bad_episode_inputs_fail_naming_file_and_problem(source_inputs, tmp_path, case, corrupt, message):
    before = {k: _tree_digest(v) for k, v in source_inputs.items()}
    d = tmp_path / "in"
    for k, v in source_inputs.items():
        shutil.copytree(v, d / k)
    corrupt(d)
    out = tmp_path / "out"
    params = SwapParams.from_dict({k: v for k, v in TEST_CONFIG["swap"].items() if k not in ("targets", "seeds")})
    with pytest.raises((ValueError, FileNotFoundError), match=message):
        augment_episode(d / "episode", d / "poses", d / "plates", d / "target", 0, params, out)
    assert not out.exists() and not list(tmp_path.glob(".out.tmp-*"))  # nothing that looks complete
    assert {k: _tree_digest(v) for k, v in source_inputs.items()} == before  # the workflow's own files untouched


def _mesh_spec(path, **kw):
    phys = {"density_kg_m3": 400, "mass_range_kg": [0.05, 0.5], "friction": [1.2, 0.01, 0.002]}
    return {"id": "mine", "source": "file", "file": str(path), "category": "can", "split": "ood", "scale": 1.0,
            "color": [200, 30, 30], "max_faces": 200000, **phys, **kw}  # fmt: skip


def _write_cylinder(path: Path, **kw):
    import trimesh

    trimesh.creation.cylinder(radius=0.03, height=0.1, sections=24, **kw).export(path)


MESH_CASES = [
    ("empty mesh file", lambda p: p.write_bytes(b""), "mine.obj", r"mine\.obj: empty file"),
    ("corrupt mesh file", lambda p: p.write_bytes(b"glTF\x02\x00\x00\x00garbage" * 10), "mine.glb",
     r"mine\.glb: cannot be read as a mesh"),
    ("point cloud, no triangles", lambda p: p.write_text("".join(f"v {i} {i} {i}\n" for i in range(50))), "mine.obj",
     r"mine\.obj: no triangles in the mesh"),
    ("non-finite vertices", lambda p: p.write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"), "mine.obj",
     r"mine\.obj: vertex coordinates are not all finite"),
    ("million faces", lambda p: __import__("trimesh").creation.icosphere(subdivisions=8, radius=0.03).export(p),
     "mine.ply", r"mine\.ply: 1310720 faces, more than objects\.max_faces \(200000\)"),
    ("mesh in millimetres", lambda p: _write_cylinder(p, transform=np.diag([1000.0, 1000, 1000, 1])), "mine.stl",
     r"mine\.stl: extent .* m after scale 1\.0 is not a graspable object"),
]  # fmt: skip


@pytest.mark.parametrize("case,write,name,message", MESH_CASES, ids=[c[0] for c in MESH_CASES])
def test_bad_meshes_fail_naming_file_and_problem(tmp_path, case, write, name, message):
    from pose6daug.objects.library import build_object

    write(tmp_path / name)
    with pytest.raises(ValueError, match=message):
        build_object(_mesh_spec(tmp_path / name), tmp_path / "entry")
    assert not (tmp_path / "entry").exists()


def test_a_good_mesh_file_becomes_a_library_entry(tmp_path):
    from pose6daug.objects.library import build_object, load_object

    _write_cylinder(tmp_path / "mine.stl", transform=np.diag([10.0, 10, 10, 1]))  # decimetres
    info = build_object(_mesh_spec(tmp_path / "mine.stl", scale=0.1), tmp_path / "entry")
    obj = load_object(tmp_path / "entry")
    np.testing.assert_allclose(obj.dims_m, [0.06, 0.06, 0.1], atol=1e-3)
    assert info["source"]["kind"] == "file" and info["drop_test"]["settled"]


def test_workflow_keeps_good_objects_when_one_mesh_is_bad(tmp_path):
    cfg = yaml.safe_load(yaml.safe_dump(TEST_CONFIG))
    _write_cylinder(tmp_path / "good.stl")
    (tmp_path / "bad.obj").write_bytes(b"")
    cfg["objects"]["meshes"] = {"good": {"file": "good.stl", "category": "can"}, "bad": {"file": "bad.obj",
                                                                                       "category": "can"}}  # fmt: skip
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(cfg))
    out = run_snakemake(tmp_path, "--keep-going", "results/objects/good", "results/objects/bad", check=False)
    assert out.returncode != 0
    log = (tmp_path / "results" / "logs" / "objects" / "bad.log").read_text()
    assert "bad.obj: empty file (objects.meshes.bad.file)" in log
    assert not (tmp_path / "results" / "objects" / "bad").exists()
    from pose6daug.objects.library import load_object

    assert load_object(tmp_path / "results" / "objects" / "good").id == "good"


def _cfg(**changes):
    cfg = yaml.safe_load(yaml.safe_dump(TEST_CONFIG))
    for dotted, value in changes.items():
        *path, last = dotted.split("__")
        node = cfg
        for k in path:
            node = node[k]
        node[last] = value
    return cfg


CONFIG_CASES = [
    ("unknown object id", _cfg(episodes={"e1": {"object": "teapot", "seed": 0}}),
     r"episodes\.e1\.object: unknown object id 'teapot'"),
    ("id with a path separator", _cfg(episodes={"../e1": {"object": "box_0", "seed": 0}}),
     r"episodes: '\.\./e1' does not match"),
    ("id with shell characters", _cfg(swap__targets=["x; rm -rf ~"]), r"swap\.targets\.0: 'x; rm -rf ~' does not match"),
    ("value out of range", _cfg(render__width=0), r"render\.width: 0 is less than the minimum of 16"),
    ("unknown key", _cfg(swap__shift_mm=3), r"swap: Additional properties are not allowed \('shift_mm' was unexpected\)"),
    ("failure-driven data without a base policy", _cfg(evaluation__base_policy=""),
     r"datasets\.hard: failure-driven sources need evaluation\.base_policy"),
    ("base policy trained on its own failures", _cfg(training__policies={"base": {"dataset": "hard"}}),
     r"training\.policies\.base: the base policy .* trains on dataset 'hard'"),
]  # fmt: skip


@pytest.mark.parametrize("case,cfg,message", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_bad_config_fails_naming_the_key(case, cfg, message):
    with pytest.raises(ConfigError, match=message):
        validate_config(cfg, source="config.yaml")


def test_config_yaml_syntax_error_names_the_file(tmp_path):
    (tmp_path / "config.yaml").write_text("render: {width: 96\n")
    out = run_snakemake(tmp_path, "-n", check=False)
    text = out.stdout + out.stderr
    assert out.returncode != 0 and "config.yaml: not valid YAML" in text and 'in "config.yaml", line 2' in text


def test_existing_dataset_folder_is_refused_and_kept(workflow_run, tmp_path):
    from pose6daug.learn.dataset import build_dataset

    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("my data")
    with pytest.raises(FileExistsError, match=r"mine: already exists"):
        build_dataset([str(workflow_run["dir"] / "results" / "episodes" / "t000")], "x/y", out, "mine")
    assert [p.name for p in out.iterdir()] == ["notes.txt"] and (out / "notes.txt").read_text() == "my data"


def test_not_a_batch_manifest_is_refused(tmp_path):
    from pose6daug.learn.dataset import expand_manifests

    (tmp_path / "batch_0.json").write_text('{"rows": []}')
    with pytest.raises(ValueError, match=r"batch_0\.json: not a batch manifest"):
        expand_manifests([str(tmp_path / "batch_0.json")], {})


class _Evil:
    def __reduce__(self):
        return (print, ("unpickled!",))


def test_checkpoints_never_unpickle_code_and_other_configs_are_refused(workflow_run, tmp_path):
    import torch

    from pose6daug.learn.policies.gr00t_flow.modeling_gr00t_flow import Gr00tFlowPolicy
    from pose6daug.learn.policies.gr00t_flow.training_gr00t_flow import train_policy
    from pose6daug.learn.policies.registry import TrainJob

    torch.save({"state_dict": {}, "config": {}, "stats": _Evil()}, tmp_path / "evil.pt")
    with pytest.raises(ValueError, match=r"evil\.pt: not a loadable checkpoint \(UnpicklingError"):
        Gr00tFlowPolicy.from_checkpoint(tmp_path / "evil.pt")
    torch.save({"config": {}}, tmp_path / "partial.pt")
    with pytest.raises(ValueError, match=r"partial\.pt: missing field 'state_dict'"):
        Gr00tFlowPolicy.from_checkpoint(tmp_path / "partial.pt")
    torch.save({"state_dict": {}, "config": {}, "stats": {}, "type": "expert"}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match=r"other\.pt: a checkpoint of policy type 'expert', not 'gr00t_flow'"):
        Gr00tFlowPolicy.from_checkpoint(tmp_path / "other.pt")
    wd = workflow_run["dir"] / "results"
    with pytest.raises(ValueError, match="another architecture"):
        train_policy(TrainJob("gr00t_flow", wd / "datasets" / "original", "pose6daug/original",
                              {"image_size": 32, "d_model": 48, "steps": 1}, 0, wd / "policies" / "base" / "0", 1,
                              tmp_path / "x"))  # fmt: skip
    assert not (tmp_path / "x").exists()
