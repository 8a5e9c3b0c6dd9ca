"""Demonstrations the project did not make: robosuite's stock Lift and PickPlaceCan, recorded with a scripted grasp
through robosuite's own collection path (DataCollectionWrapper, gather_demonstrations_as_hdf5), imported, swapped,
and checked against MuJoCo's own render of the swap in that stock model."""

import json

import h5py
import numpy as np
import pytest
import trimesh

from pose6daug.core.contract import LABEL_OBJECT, load_episode
from pose6daug.core.geometry import inv_T, transform_points
from pose6daug.core.settings import SwapParams

CAMERAS = ["agentview", "robot0_eye_in_hand", {"name": "side", "pos": [0.6, -0.9, 1.4], "lookat": [0, 0, 0.85]}]
STOCK = {"lift": ("Lift", None), "pickplace": ("PickPlaceCan", None)}


def _spec(name, path, demo="demo_1", **kw):
    return {"episode": name, "hdf5": str(path), "demo": demo, "cameras": CAMERAS,
            "render": {"width": 96, "height": 96}, **kw}  # fmt: skip


@pytest.fixture(scope="session")
def stock_demos(tmp_path_factory):
    """One scripted demo of each stock task, as robosuite's collection script writes them."""
    from tests.stock_demos import record

    root = tmp_path_factory.mktemp("stock")
    return {k: record(env, [0], root / k) for k, (env, _) in STOCK.items()}


@pytest.fixture(scope="session")
def imported(stock_demos, tmp_path_factory):
    """Each stock demo imported, its poses and plates made, and a library can swapped in."""
    from pose6daug.objects.library import build_object, library_specs
    from pose6daug.plan.config import validate_config
    from pose6daug.sources.hdf5 import import_demo
    from pose6daug.swap.augment import augment_episode
    from pose6daug.swap.plates import main as plates_main
    from pose6daug.swap.poses import main as poses_main

    root = tmp_path_factory.mktemp("imported")
    # the grasps are from above: a target taller than the source would reach into the hand (check "hand")
    objects = {
        "robosuite_assets": ["lemon", "can"],
        "procedural": {"categories": ["can", "box"], "per_category": 1},
    }
    specs = library_specs(validate_config({"objects": objects})["objects"])
    out = {}
    for k, path in stock_demos.items():
        ep = root / "episodes" / k
        import_demo(_spec(k, path), ep)
        assert poses_main(["--episode", str(ep), "--out", str(root / "poses" / k)]) == 0
        assert plates_main(["--episode", str(ep), "--out", str(root / "plates" / k)]) == 0
        for name in specs:  # the first library target the source grasp fits
            target = root / "objects" / name
            if not target.exists():
                build_object(specs[name], target)
            aug = root / "augmented" / k / name
            res = augment_episode(ep, root / "poses" / k, root / "plates" / k, target, 0, SwapParams(), aug)
            if res["qc"]["pass"]:
                break
        out[k] = {"episode": ep, "poses": root / "poses" / k, "augmented": aug, "result": res}
    return out


@pytest.mark.slow
@pytest.mark.parametrize("task", list(STOCK))
def test_an_imported_demo_is_an_episode_of_its_own_model(imported, stock_demos, task):
    ep = load_episode(imported[task]["episode"])
    with h5py.File(stock_demos[task], "r") as f:
        states = np.asarray(f["data/demo_1/states"])
        actions = np.asarray(f["data/demo_1/actions"])
    assert ep.n_frames == len(states) and ep.meta["cameras"] == ["agentview", "robot0_eye_in_hand", "side"]
    np.testing.assert_array_equal(ep.vectors("sim_state"), states)
    np.testing.assert_array_equal(ep.vectors("action"), actions)
    assert ep.meta["object_body"] == {"lift": "cube_main", "pickplace": "Can_main"}[task]  # found, not named
    assert ep.meta["success"] and ep.gripper is not None
    for c in ep.cameras:  # the object is labelled where it is seen, the robot in the wrist view
        assert (ep.frames[c].seg[0] == LABEL_OBJECT).any() or c == "robot0_eye_in_hand"
    # the eye-in-hand camera moves with the hand; the added and agentview cameras stay put
    assert np.ptp(ep.T_cam_world["robot0_eye_in_hand"][:, :3, 3], 0).max() > 0.05
    assert np.ptp(ep.T_cam_world["side"][:, :3, 3], 0).max() == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("task", list(STOCK))
def test_at_grasp_onset_the_pads_lie_on_the_gripped_objects_surface(imported, task):
    ep = load_episode(imported[task]["episode"], frames=False)
    with np.load(imported[task]["poses"] / "poses.npz") as z:
        onset = int(z["grasp"][0])
    mesh = trimesh.load(ep.dir / "object_mesh.glb", force="mesh")
    pads = transform_points(inv_T(ep.matrices("T_world_obj")[onset]), ep.gripper["pads_world"][onset])
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(np.asarray(mesh.vertices, np.float32), np.asarray(mesh.faces, np.uint32))
    half = len(pads) // 2
    for side in (pads[:half], pads[half:]):  # distance to the surface of the object's mesh
        dist = scene.compute_distance(o3d.core.Tensor(side.astype(np.float32))).numpy()
        assert dist.min() < 0.005, f"{task}: a pad is {dist.min() * 1000:.1f} mm from the object"


@pytest.mark.slow
@pytest.mark.parametrize("task", list(STOCK))
def test_the_swap_matches_mujocos_own_render_in_the_stock_model(imported, task):
    from pose6daug.quality.reference import render_swap_reference

    assert imported[task]["result"]["qc"]["pass"], imported[task]["result"]["qc"]["reasons"]
    aug = load_episode(imported[task]["augmented"])
    frames = np.arange(0, aug.n_frames, 4)
    mesh = trimesh.load(aug.dir / "object_mesh.glb", force="mesh")
    ref = render_swap_reference(imported[task]["episode"], aug.matrices("T_world_obj"), mesh, frames)
    for c in aug.cameras:
        ious = []
        for a, b in zip(aug.frames[c].seg[frames] == LABEL_OBJECT, ref[c][2] == LABEL_OBJECT, strict=False):
            if a.any() or b.any():
                ious.append((a & b).sum() / (a | b).sum())
        assert np.median(ious) >= 0.9, f"{task}/{c}: median mask IoU {np.median(ious):.2f}"


@pytest.mark.slow
def test_an_imported_demo_is_physics_checked_in_its_own_model(imported, tmp_path):
    """The import's swap is replayed in the demo's own model with the target colliding in its object's place, as
    robosuite's playback does: the target that passed is carried (Lift's own success check). The same target at
    40 kg and slippery, which every geometric check passes, is rejected by physics alone."""
    import shutil

    from pose6daug.swap.augment import augment_episode

    lift = imported["lift"]
    qc = lift["result"]["qc"]
    assert qc["pass"] and qc["physics"]["run"] and qc["physics"]["success"], qc["physics"]
    assert qc["physics"]["check"] == "Lift._check_success" and qc["physics"]["final_position_error_m"] < 0.03
    name = lift["result"]["augment"]["target"]
    heavy = tmp_path / "objects" / name
    shutil.copytree(lift["episode"].parent.parent / "objects" / name, heavy)
    info = json.loads((heavy / "info.json").read_text())
    info["physics"]["mass_kg"], info["physics"]["friction"] = 40.0, [0.05, 0.005, 0.0001]
    (heavy / "info.json").write_text(json.dumps(info))
    plates = lift["episode"].parent.parent / "plates" / "lift"
    out = augment_episode(lift["episode"], lift["poses"], plates, heavy, 0, SwapParams(), tmp_path / "aug")["qc"]
    assert out["rejected_by"] == ["physics"], out["reasons"]
    assert "fail the task's own success check (Lift._check_success)" in out["reasons"][0]
    assert out["physics"]["mass_kg"] > 30 and not out["physics"]["success"]


@pytest.mark.slow
def test_imported_episodes_and_their_swaps_become_a_lerobot_dataset(imported, tmp_path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from pose6daug.learn.dataset import build_dataset
    from pose6daug.learn.export import load_calibration, write_exports

    folders = [str(imported["lift"]["episode"]), str(imported["lift"]["augmented"])]
    build_dataset(folders, "pose6daug/lift", tmp_path / "lift", "lift", {folders[1]: "pose6daug"})
    write_exports(tmp_path / "lift", [(0, folders[0]), (1, folders[1])], load_episode(folders[0], False).cameras)
    ds = LeRobotDataset("pose6daug/lift", root=tmp_path / "lift", video_backend="pyav")
    src = load_episode(folders[0])
    assert ds.num_episodes == 2 and len(ds) == 2 * src.n_frames and ds.fps == src.meta["fps"]
    item = ds[src.n_frames + 3]  # the swap's frame 3
    img = item["observation.images.side"].permute(1, 2, 0).numpy() * 255
    assert np.abs(img - load_episode(folders[1]).frames["side"].rgb[3]).mean() < 8
    K, T = load_calibration(tmp_path / "lift", 1)["robot0_eye_in_hand"]
    np.testing.assert_array_equal(T, src.T_cam_world["robot0_eye_in_hand"])
    # robomimic: the demo's own environment; one environment per file
    from pose6daug.learn.export import export_robomimic

    assert export_robomimic(folders, tmp_path / "lift.hdf5")["env_args"]["env_name"] == "Lift"
    with h5py.File(tmp_path / "lift.hdf5", "r") as f:
        assert (
            f["data/demo_1"].attrs["model_file"] == (imported["lift"]["episode"] / "source_model.xml").read_text()
        )
    mixed = [folders[0], str(imported["pickplace"]["episode"])]
    with pytest.raises(ValueError, match="holds one environment"):
        export_robomimic(mixed, tmp_path / "mixed.hdf5")
    assert not list(tmp_path.glob("*mixed*"))


def _copy_demo(src, dst, edit):
    """A copy of an HDF5 demo file with ``edit(file)`` applied."""
    import shutil

    shutil.copyfile(src, dst)
    with h5py.File(dst, "a") as f:
        edit(f)
    return dst


@pytest.mark.slow
def test_bad_hdf5_input_names_the_file_and_field_and_writes_nothing(stock_demos, tmp_path):
    from pose6daug.sources.hdf5 import import_demo

    src = stock_demos["lift"]

    def no_model(f):
        del f["data/demo_1"].attrs["model_file"]

    def no_env(f):
        for k in ("env", "env_info"):
            del f["data"].attrs[k]

    def other_states(f):
        s = np.asarray(f["data/demo_1/states"])
        del f["data/demo_1/states"]
        f["data/demo_1/states"] = s[:, :-3]

    def never_closes(f):
        a = np.asarray(f["data/demo_1/actions"])
        a[:, -1] = -1
        f["data/demo_1/actions"][...] = a

    cases = [
        (no_model, {}, "data/demo_1 has no attribute 'model_file'"),
        (no_env, {}, "no env args"),
        (other_states, {}, "states of another model"),
        (never_closes, {}, "never closes"),
        (lambda f: None, {"object_body": "teapot"}, "unknown object body 'teapot'.*cube_main"),
        (lambda f: None, {"demo": "demo_9"}, "no demo data/demo_9"),
    ]
    for k, (edit, extra, message) in enumerate(cases):
        path = _copy_demo(src, tmp_path / f"bad{k}.hdf5", edit)
        out = tmp_path / f"ep{k}"
        spec = _spec("bad", path) | extra
        with pytest.raises(ValueError, match=message) as e:
            import_demo(spec, out)
        assert str(path) in str(e.value)
        assert not out.exists() and not list(tmp_path.glob(f".ep{k}*"))


def test_a_demo_file_lists_its_demos_in_natural_order(tmp_path):
    from pose6daug.sources.demos import list_demos

    with h5py.File(tmp_path / "d.hdf5", "w") as f:
        for n in ("demo_10", "demo_2", "demo_1"):
            f.create_group(f"data/{n}")
        f["data"].attrs["env_args"] = json.dumps({"env_name": "Lift", "env_kwargs": {}})
    assert list_demos(tmp_path / "d.hdf5") == ["demo_1", "demo_2", "demo_10"]
    with pytest.raises(FileNotFoundError, match="missing.hdf5"):
        list_demos(tmp_path / "missing.hdf5")


@pytest.mark.slow
def test_an_episode_folder_is_validated_then_copied_as_it_is(workflow_run, tmp_path):
    import shutil

    from pose6daug.sources.folder import import_folder

    src = workflow_run["dir"] / "results" / "episodes" / "t000"
    meta = import_folder("lab0", src, tmp_path / "lab0", category="box")
    ep, orig = load_episode(tmp_path / "lab0"), load_episode(src)
    assert meta["episode"] == ep.meta["episode"] == "lab0" and ep.meta["source"]["episode"] == "t000"
    assert ep.meta["object_category"] == "box"
    for c in orig.cameras:
        np.testing.assert_array_equal(ep.frames[c].rgb, orig.frames[c].rgb)
        np.testing.assert_array_equal(ep.T_cam_world[c], orig.T_cam_world[c])

    def bad(name, edit):
        d = tmp_path / name
        shutil.copytree(src, d)
        edit(d)
        return d

    def drop_field(d):
        m = json.loads((d / "meta.json").read_text())
        del m["fps"]
        (d / "meta.json").write_text(json.dumps(m))

    def extra_camera(d):
        shutil.copyfile(d / "frames" / "left.npz", d / "frames" / "top.npz")

    cases = [
        (drop_field, r"meta.json: missing field 'fps'"),
        (extra_camera, r"frames: \['top.npz'\] are not cameras"),
    ]
    for k, (edit, message) in enumerate(cases):
        d = bad(f"bad{k}", edit)
        with pytest.raises(ValueError, match=message) as e:
            import_folder("x", d, tmp_path / f"out{k}")
        assert str(d) in str(e.value) and not (tmp_path / f"out{k}").exists()


@pytest.mark.slow
def test_mimicgens_datagen_info_gives_the_grasp_the_object_and_the_subtasks(stock_demos, tmp_path):
    from pose6daug.sources.hdf5 import import_demo

    def add_datagen(f):
        g = f["data/demo_1"]
        actions = np.asarray(g["actions"])
        d = g.create_group("datagen_info")
        T = len(actions)
        closed_from = int(np.argmax(actions[:, -1] > 0))
        d["gripper_action"] = np.where(np.arange(T) >= closed_from + 2, 1.0, -1.0)[:, None]  # two frames later
        d["eef_pose"] = np.tile(np.eye(4), (T, 1, 1))
        d["object_poses/cube"] = np.tile(np.eye(4), (T, 1, 1))
        signal = np.zeros(T)
        signal[closed_from + 5 :] = 1
        d["subtask_term_signals/grasp"] = signal

    path = _copy_demo(stock_demos["lift"], tmp_path / "mimicgen.hdf5", add_datagen)
    meta = import_demo(_spec("mg", path), tmp_path / "mg")
    ep = load_episode(tmp_path / "mg", frames=False)
    closed = ep.trajectory["gripper_closed"].to_numpy()
    with h5py.File(path, "r") as f:
        first = int(np.argmax(np.asarray(f["data/demo_1/actions"])[:, -1] > 0))
    assert int(np.argmax(closed)) == first + 2  # the datagen gripper action, not the action's last entry
    assert meta["object_body"] == "cube_main" and meta["source"]["kind"] == "mimicgen"
    assert meta["source"]["subtask_term_frames"] == {"grasp": first + 5}


def test_asset_paths_recorded_elsewhere_resolve_against_the_installed_robosuite(tmp_path):
    import robosuite

    from pose6daug.sources.model import resolve_assets

    assets = robosuite.models.assets_root
    rel = "textures/blue-wood.png"
    xml = (f'<mujoco><asset><texture name="t" type="2d" file="/old/machine/models/assets/{rel}"/></asset>'
           "<worldbody/></mujoco>")  # fmt: skip
    assert f'file="{assets}/{rel}"' in resolve_assets(xml)
    with pytest.raises(ValueError, match=r"model_file: 1 asset files found neither .*/nowhere/mesh.stl"):
        resolve_assets('<mujoco><asset><mesh name="m" file="/nowhere/mesh.stl"/></asset></mujoco>')


def test_a_whole_demo_file_expands_to_one_episode_per_demo(tmp_path, monkeypatch):
    from pose6daug.core.settings import ConfigError
    from pose6daug.plan.config import validate_config

    with h5py.File(tmp_path / "d.hdf5", "w") as f:
        for n in ("demo_1", "demo_2", "demo_10"):
            f.create_group(f"data/{n}")
    monkeypatch.chdir(tmp_path)  # paths are relative to the working directory
    cfg = validate_config({"episodes": {"lift": {"hdf5": "d.hdf5", "demos": "all"}, "two": {"hdf5": "d.hdf5",
                                                                                        "demos": ["demo_2"]}}})  # fmt: skip
    assert list(cfg["episodes"]) == ["lift_demo_1", "lift_demo_2", "lift_demo_10", "two_demo_2"]
    assert cfg["episodes"]["lift_demo_10"] == {"hdf5": "d.hdf5", "demo": "demo_10"}
    with pytest.raises(ConfigError, match=r"episodes.x.hdf5: .*missing.hdf5: HDF5 file not found"):
        validate_config({"episodes": {"x": {"hdf5": "missing.hdf5", "demos": "all"}}})
    with pytest.raises(ConfigError, match="episodes"):
        validate_config({"episodes": {"x": {"hdf5": "d.hdf5", "demo": "demo_1", "demos": "all"}}})


@pytest.mark.slow
def test_a_folder_written_to_the_contract_imports_and_swaps_through_the_workflow(workflow_run, tmp_path):
    """A folder with only what DESIGN.md section 3 asks for: no ``episode`` id in meta.json (the config's key names
    it), a ``source`` that is a string, no ``sim_state`` (a real rig has none), and no ``object_category`` in the
    config entry (an empty optional parameter must reach the command line as one word)."""
    import shutil

    import pandas as pd

    from tests.conftest import TEST_CONFIG, copy_tree, run_snakemake, write_config

    wd = workflow_run["dir"]
    rig = tmp_path / "rig_episode"
    shutil.copytree(wd / "results" / "episodes" / "t000", rig)
    meta = json.loads((rig / "meta.json").read_text())
    del meta["episode"]
    meta["source"] = "a calibrated RGB-D rig"
    (rig / "meta.json").write_text(json.dumps(meta))
    traj = pd.read_parquet(rig / "trajectory.parquet").drop(columns=["sim_state"])
    traj.to_parquet(rig / "trajectory.parquet")
    run_dir = tmp_path / "run"
    copy_tree(wd / "results" / "objects", run_dir / "results" / "objects")
    cfg = {
        **TEST_CONFIG,
        "episodes": {"lab0": {"path": str(rig)}},
        "swap": {**TEST_CONFIG["swap"], "episodes": ["lab0"]},
    }
    write_config(run_dir, cfg)
    run_snakemake(run_dir, "results/augmented/lab0/rs_can/0", "results/baselines/edit2d/lab0/rs_can/0")
    edited = load_episode(run_dir / "results" / "baselines" / "edit2d" / "lab0" / "rs_can" / "0", frames=False)
    assert "sim_state" not in edited.trajectory.columns and len(edited.trajectory) == len(traj)
    ep = load_episode(run_dir / "results" / "episodes" / "lab0", frames=False)
    assert ep.meta["episode"] == "lab0" and ep.meta["source"]["original"] == "a calibrated RGB-D rig"
    assert ep.meta["object_category"] == meta["object_category"]
    aug = load_episode(run_dir / "results" / "augmented" / "lab0" / "rs_can" / "0", frames=False)
    assert "sim_state" not in aug.trajectory.columns and len(aug.trajectory) == len(traj)
    # without recorded states there is no model to render in: the ray caster draws the target, no robot is restored
    assert (
        json.loads((run_dir / "results" / "augmented" / "lab0" / "rs_can" / "0" / "augment.json").read_text())[
            "renderer"
        ]
        == "raycast"
    )
    assert not (run_dir / "results" / "plates" / "lab0" / "model.xml").exists()
    # nor any states to replay: the physics check says why it did not run
    qc = json.loads((run_dir / "results" / "augmented" / "lab0" / "rs_can" / "0" / "qc.json").read_text())
    assert qc["physics"]["run"] is False and "recorded states and actions" in qc["physics"]["why"]


@pytest.mark.parametrize(
    "robot, gripper, open_range",
    [
        ("Panda", None, (0.07, 0.085)),
        ("UR5e", "Robotiq140Gripper", (0.12, 0.15)),
        ("Sawyer", "RethinkGripper", (0.03, 0.06)),
    ],
)
def test_the_gripper_opening_is_the_gap_between_the_pads_in_metres(robot, gripper, open_range):
    """A Robotiq gripper's joint angles rise as it closes (-0.05 open, 0.83 closed): an opening is measured between
    the pads, for every gripper.  Robotiq's 2F-140 opens to 140 mm."""
    from pose6daug.core import runtime

    runtime.configure_gl()  # before robosuite imports mujoco: later tests render
    import robosuite as suite

    from pose6daug.sim.episode import robot_joints

    kw = {"gripper_types": gripper} if gripper else {}
    env = suite.make(
        "Lift", robots=robot, has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False, **kw
    )
    env.reset()
    opening = {}
    for command in (-1.0, 1.0):
        for _ in range(15):
            env.step(np.r_[np.zeros(env.action_dim - 1), command])
        opening[command] = robot_joints(env)[1]
    env.close()
    assert open_range[0] < opening[-1.0] < open_range[1], opening
    assert opening[1.0] < 0.02 and opening[1.0] < opening[-1.0], opening  # closed on nothing: the pads may cross


@pytest.fixture(scope="session")
def stack_demo(tmp_path_factory):
    """robosuite's Stack (cubeA onto cubeB), one scripted demo through its collection path, imported."""
    from pose6daug.sources.hdf5 import import_demo
    from tests.stock_demos import record

    root = tmp_path_factory.mktemp("stack")
    path = record("Stack", [0], root / "demos")
    meta = import_demo(_spec("stack0", path, cameras=CAMERAS[:2]), root / "stack0")
    return {"hdf5": path, "episode": root / "stack0", "meta": meta, "root": root}


@pytest.mark.slow
def test_a_cube_stacked_on_another_rests_on_it_not_on_the_table(stack_demo):
    """Released onto cubeB, the kinematic pose seats cubeA on cubeB's top (where the simulator has it), not 4.5 cm
    lower on the table, inside cubeB."""
    from pose6daug.swap.pose_files import load_poses
    from pose6daug.swap.poses import main as poses_main

    assert stack_demo["meta"]["object_body"] == "cubeA_main"  # found without object_body
    out = stack_demo["root"] / "poses"
    assert poses_main(["--episode", str(stack_demo["episode"]), "--out", str(out)]) == 0
    ep = load_episode(stack_demo["episode"], frames=False)
    mesh = trimesh.load(stack_demo["episode"] / "object_mesh.glb", force="mesh")
    T_kin, (_, release) = load_poses(out, "kinematic")
    T_sim = ep.matrices("T_world_obj")
    low = lambda T: transform_points(T, np.asarray(mesh.vertices))[:, 2].min()  # noqa: E731
    assert abs(low(T_kin[-1]) - low(T_sim[-1])) < 0.005
    assert low(T_kin[-1]) > low(T_sim[0]) + 0.03  # on cubeB (5 cm tall), not on the table cubeA started on
    with np.load(out / "poses.npz") as z:
        assert z["error_mm"][release + 15 :].max() < 10.0  # once it has settled (seated on the table: 50 mm)


@pytest.mark.slow
def test_an_object_body_the_gripper_does_not_hold_is_refused_naming_the_one_it_does(stack_demo, tmp_path):
    """cubeB settles 1 cm at reset, so "it never moves" does not catch it; its distance from the pads does."""
    from pose6daug.sources.hdf5 import import_demo

    with pytest.raises(ValueError) as e:
        import_demo(
            _spec("bad", stack_demo["hdf5"], cameras=CAMERAS[:1], object_body="cubeB_main"), tmp_path / "b"
        )
    msg = str(e.value)
    assert "'cubeB_main' is not what the gripper holds" in msg and "'cubeA_main'" in msg
    assert str(stack_demo["hdf5"]) in msg and not (tmp_path / "b").exists()


@pytest.fixture(scope="session")
def milk_demo(tmp_path_factory):
    """robosuite's PickPlaceMilk (the milk into its bin, where the visual-only VisualMilk marker stands), one
    scripted demo through its collection path, imported with a fixed and the eye-in-hand camera, and its plates."""
    from pose6daug.sources.hdf5 import import_demo
    from pose6daug.swap.plates import main as plates_main
    from tests.stock_demos import record

    root = tmp_path_factory.mktemp("milk")
    path = record(
        "PickPlaceMilk", [0, 1, 2], root / "demos"
    )  # the scripted drop into the bin may miss; the first success
    meta = import_demo(_spec("milk0", path, cameras=CAMERAS[:2]), root / "milk0")
    assert plates_main(["--episode", str(root / "milk0"), "--out", str(root / "plates")]) == 0
    return {"episode": root / "milk0", "plates": root / "plates", "meta": meta}


def _projection(ep, cam, mesh):
    """Per frame, the object's mesh ray-cast at its recorded pose: ``(depth (T, H, W), inf off it)``; an
    independent re-projection (open3d directly, no project code)."""
    import open3d as o3d

    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(np.asarray(mesh.vertices, np.float32)),
                        o3d.core.Tensor(np.asarray(mesh.faces, np.uint32)))  # fmt: skip
    H, W = ep.frames[cam].seg.shape[1:]
    v, u = np.mgrid[0:H, 0:W]
    rays_cam = np.stack([u, v, np.ones_like(u)], -1).reshape(-1, 3) @ np.linalg.inv(ep.K[cam]).T
    T_world_obj = ep.matrices("T_world_obj")
    out = []
    for t in range(ep.n_frames):
        T_obj_cam = inv_T(ep.T_cam_world[cam][t] @ T_world_obj[t])
        d = rays_cam @ T_obj_cam[:3, :3].T
        o = np.broadcast_to(T_obj_cam[:3, 3], d.shape)
        hit = scene.cast_rays(o3d.core.Tensor(np.concatenate([o, d], 1).astype(np.float32)))["t_hit"].numpy()
        out.append(hit.reshape(H, W))
    return np.stack(out)


def _iou_per_frame(a, b, min_px=10):
    union = (a | b).sum(axis=(1, 2))
    return np.where(union >= min_px, (a & b).sum(axis=(1, 2)) / np.maximum(union, 1), 1.0)


@pytest.mark.slow
def test_a_visual_marker_on_the_object_is_labelled_apart_and_erased_with_it(milk_demo):
    """VisualMilk ends up 1.2 cm from the placed milk, in front of it in the views: labelled fixture, it hid the
    milk's labels (per-frame IoU 0.10 from frame 210 on).  It is a marker now: labelled apart, counted with the
    object where it covers it, and erased with it from the plate, in every frame."""
    from pose6daug.core.contract import LABEL_MARKER

    ep = load_episode(milk_demo["episode"])
    assert "VisualMilk_main" in milk_demo["meta"]["visual_markers"]
    mesh = trimesh.load(milk_demo["episode"] / "object_mesh.glb", force="mesh")
    plates = json.loads((milk_demo["plates"] / "plates.json").read_text())
    for cam in ep.cameras:
        seg, depth = ep.frames[cam].seg, ep.frames[cam].depth_m
        assert (seg == LABEL_MARKER).any()
        hole = np.load(milk_demo["plates"] / f"{cam}.npz")["hole"]
        obj_depth = _projection(ep, cam, mesh)
        under_marker = np.isfinite(obj_depth) & (seg == LABEL_MARKER)  # a marker hides nothing physically
        visible = (obj_depth <= depth + 0.003) | under_marker
        own = _iou_per_frame(seg == LABEL_OBJECT, visible)  # the object's own labels
        iou = _iou_per_frame((seg == LABEL_OBJECT) | under_marker, visible)
        assert iou.min() > 0.85, (cam, iou.argmin(), iou.min())  # every frame, not the median
        assert hole[under_marker].all()  # the marker is erased where it covers the object
        assert plates["labels"][cam]["min_iou"] > 0.85
        if cam == "robot0_eye_in_hand":  # the marker covers the milk at the end of the carry
            assert own.min() < 0.6 and plates["labels"][cam]["marker_pixels_on_object"] > 0


@pytest.mark.slow
def test_a_ur5e_with_a_robotiq_gripper_imports_with_its_opening_in_metres(tmp_path):
    """Lift with a UR5e and a Robotiq 2F-140 (a linkage gripper on revolute joints): the opening recorded is the
    gap between its pads, in metres: about 126 mm open, and while it holds the cube (the demo's last frame) no less
    than the cube's width, nor more than a finger's length above it (the scripted grasp takes the cube between the
    pads or deeper, between the inner links, whichever the demo gives)."""
    from pose6daug.core import runtime

    runtime.configure_gl()  # before robosuite imports mujoco
    from pose6daug.sources.hdf5 import import_demo
    from tests.stock_demos import record

    path = record("Lift", [0, 1], tmp_path / "demos", robot="UR5e", gripper="Robotiq140Gripper")
    import_demo(_spec("ur5e0", path, cameras=CAMERAS[:1]), tmp_path / "ur5e0")
    ep = load_episode(tmp_path / "ur5e0", frames=False)
    opening = ep.trajectory["gripper_opening_m"].to_numpy()
    extent = trimesh.load(tmp_path / "ur5e0" / "object_mesh.glb", force="mesh").extents
    cube = float(min(extent[:2]))  # this demo's cube (robosuite draws its size at reset)
    assert 0.10 < opening[0] < 0.15  # open: Robotiq's 2F-140 opens to 140 mm
    assert cube - 0.006 < opening[-1] < cube + 0.02, (opening[-1], cube)
    closing = np.flatnonzero(ep.trajectory["gripper_closed"].to_numpy())[0]
    assert opening[closing] > opening[-1]


@pytest.mark.slow
def test_a_robomimic_layout_copy_of_the_stack_file_imports_alike(stack_demo, tmp_path):
    """robomimic keeps the env in ``data.attrs['env_args']`` (env_name, env_kwargs, type), where robosuite's
    collection script writes ``env`` and ``env_info``: the same demo imports to the same episode."""
    from pose6daug.sources.hdf5 import import_demo

    def to_robomimic(f):
        info = json.loads(f["data"].attrs["env_info"])
        info.pop("env_name", None)
        env = f["data"].attrs["env"]
        for key in ("env", "env_info", "repository_version", "date", "time"):
            if key in f["data"].attrs:
                del f["data"].attrs[key]
        f["data"].attrs["env_args"] = json.dumps({"env_name": env, "type": 1, "env_kwargs": info})

    path = _copy_demo(stack_demo["hdf5"], tmp_path / "robomimic.hdf5", to_robomimic)
    import_demo(_spec("stack_rm", path, cameras=CAMERAS[:2]), tmp_path / "stack_rm")
    ours, theirs = load_episode(tmp_path / "stack_rm"), load_episode(stack_demo["episode"])
    assert ours.meta["object_body"] == "cubeA_main" and ours.meta["source"]["env_name"] == "Stack"
    np.testing.assert_allclose(ours.matrices("T_world_obj"), theirs.matrices("T_world_obj"))
    for c in theirs.cameras:
        np.testing.assert_array_equal(ours.frames[c].seg, theirs.frames[c].seg)
        assert np.abs(ours.frames[c].rgb.astype(int) - theirs.frames[c].rgb).mean() < 1.0


def _as_rig_folder(episode, out, mislabel_robot: bool = False):
    """An imported episode written as a rig's folder would be: no model, no gripper record, no supports, no
    lighting; ``mislabel_robot``: the robot's pixels labelled fixture, as a careless recorder (or a segmentation
    model) may write them."""
    import shutil

    from pose6daug.core.contract import LABEL_FIXTURE, LABEL_ROBOT
    from pose6daug.core.io_utils import save_npz

    shutil.copytree(episode, out)
    for name in ("source_model.xml", "gripper.npz"):
        (out / name).unlink(missing_ok=True)
    meta = json.loads((out / "meta.json").read_text())
    for key in ("supports", "lighting", "mujoco_cameras", "visual_markers", "object_body"):
        meta.pop(key, None)
    (out / "meta.json").write_text(json.dumps(meta))
    if mislabel_robot:
        for c in meta["cameras"]:
            z = dict(np.load(out / "frames" / f"{c}.npz"))
            z["seg"] = np.where(z["seg"] == LABEL_ROBOT, LABEL_FIXTURE, z["seg"]).astype(z["seg"].dtype)
            (out / "frames" / f"{c}.npz").unlink()
            save_npz(out / "frames" / f"{c}.npz", **z)
    return out


@pytest.fixture(scope="session")
def lift_rig(stock_demos, tmp_path_factory):
    """robosuite's stock Lift demo as a rig's episode folder: agentview, eye-in-hand and a side view, 128 px (the
    cube 30-45 pixels in the side view), imported through the folder source, its poses and plates made; and the
    same folder with its robot labelled fixture."""
    from pose6daug.objects.library import build_object, library_specs
    from pose6daug.plan.config import validate_config
    from pose6daug.sources.folder import import_folder
    from pose6daug.sources.hdf5 import import_demo
    from pose6daug.swap.plates import main as plates_main
    from pose6daug.swap.poses import main as poses_main

    root = tmp_path_factory.mktemp("lift_rig")
    spec = {**_spec("lift", stock_demos["lift"]), "render": {"width": 128, "height": 128}}
    import_demo(spec, root / "imported")
    out = {}
    for name, mislabel in (("rig", False), ("mislabelled", True)):
        import_folder(name, _as_rig_folder(root / "imported", root / f"raw_{name}", mislabel), root / name, "box")
        assert poses_main(["--episode", str(root / name), "--out", str(root / f"poses_{name}")]) == 0
        assert plates_main(["--episode", str(root / name), "--out", str(root / f"plates_{name}")]) == 0
        out[name] = (root / name, root / f"poses_{name}", root / f"plates_{name}")
    cfg = validate_config(
        {"objects": {"robosuite_assets": ["lemon"], "procedural": {"categories": ["can"], "per_category": 1}}}
    )
    specs = library_specs(cfg["objects"])
    for name in ("rs_lemon", "can_0"):
        build_object(specs[name], root / "objects" / name)
    out["objects"] = root / "objects"
    return out


def _swap(rig, kind, target, tmp_path, **params):
    from pose6daug.swap.augment import augment_episode

    ep, poses, plates = rig[kind]
    out = tmp_path / kind / target
    return augment_episode(ep, poses, plates, rig["objects"] / target, 0, SwapParams(**params), out), out


@pytest.mark.slow
def test_a_small_object_in_a_far_view_gets_a_valid_swap_whose_silhouettes_agree(lift_rig, tmp_path):
    """The cube covers 30-45 pixels of the side view. The lemon that fits the grasp is swapped in, not rejected by a
    share of a few boundary pixels; an independent re-projection of its mesh (open3d, the robot's pixels and what
    is nearer left out) agrees with its labels in every view, the far one included."""
    ep = load_episode(lift_rig["rig"][0])
    side = (ep.frames["side"].seg == LABEL_OBJECT).sum(axis=(1, 2))
    assert 20 <= side.min() and side.max() <= 60
    res, out = _swap(lift_rig, "rig", "rs_lemon", tmp_path)
    assert res["qc"]["pass"], res["qc"]["reasons"]
    aug = load_episode(out)
    mesh = trimesh.load(out / "object_mesh.glb", force="mesh")
    for cam in aug.cameras:
        seg, depth = aug.frames[cam].seg, aug.frames[cam].depth_m
        proj = _projection(aug, cam, mesh)
        visible = np.isfinite(proj) & (proj <= depth + 0.003) & (seg != 1)  # 1: the robot's label
        iou = _iou_per_frame(seg == LABEL_OBJECT, visible)
        assert np.median(iou) > 0.85, (cam, np.median(iou))


@pytest.mark.slow
def test_a_target_too_tall_for_a_grasp_from_above_is_rejected_by_the_hand(lift_rig, tmp_path):
    """The cube is grasped from above at its middle; a 10 cm can held there would rise 8 cm through the Panda's
    palm (2.6 cm above the fingertips): the hand check rejects it before anything is rendered, naming the hand."""
    res, out = _swap(lift_rig, "rig", "can_0", tmp_path, rescale_mode="paper")
    assert not res["qc"]["pass"] and "hand" in res["qc"]["rejected_by"], res["qc"]["reasons"]
    hand = res["qc"]["hand_penetration_m"]
    assert hand["max"] > 0.02 and hand["source_max"] < 0.002
    assert not (out / "frames").exists()  # a verdict alone


@pytest.mark.slow
def test_a_robot_labelled_fixture_is_rejected_for_its_labels(lift_rig, tmp_path):
    """The same folder with the robot labelled fixture: in the static views, pixels labelled scene change depth as
    the arm moves. plates.json counts them per view, and the swap that passes on the right labels is rejected with a
    reason that names the labels, before anything is rendered."""
    right = json.loads((lift_rig["rig"][2] / "plates.json").read_text())["scene_motion"]
    wrong = json.loads((lift_rig["mislabelled"][2] / "plates.json").read_text())["scene_motion"]
    assert all(m["moving_pixels"] == 0 for m in right.values() if m["static"])
    assert wrong["agentview"]["moving_pixels"] > 500 and wrong["side"]["moving_pixels"] > 500
    assert wrong["robot0_eye_in_hand"]["static"] is False  # a moving camera: no count
    res, out = _swap(lift_rig, "mislabelled", "rs_lemon", tmp_path)
    assert res["qc"]["rejected_by"] == ["labels"], res["qc"]["reasons"]
    assert "labelled fixture, yet they move" in res["qc"]["reasons"][0] and not (out / "frames").exists()


@pytest.mark.slow
def test_the_label_check_forgives_a_pixel_and_not_labels_that_miss(lift_rig, tmp_path):
    """The side view's cube labels shifted by two pixels (a rig's mask registered off) drop its strict IoU below
    the bound at 20-45 pixels, yet mostly agree within a pixel: no rejection. Shifted by six, they miss the cube,
    and the swap is rejected by its labels."""
    import shutil

    from pose6daug.core.io_utils import save_npz
    from pose6daug.swap.plates import main as plates_main

    ep_dir, poses, _ = lift_rig["rig"]
    verdicts = {}
    for shift in (2, 6):
        folder = tmp_path / f"shift{shift}"
        shutil.copytree(ep_dir, folder)
        z = dict(np.load(folder / "frames" / "side.npz"))
        obj = z["seg"] == LABEL_OBJECT
        moved = np.roll(obj, shift, axis=2)
        z["seg"] = np.where(obj & ~moved, 0, np.where(moved, LABEL_OBJECT, z["seg"])).astype(z["seg"].dtype)
        (folder / "frames" / "side.npz").unlink()
        save_npz(folder / "frames" / "side.npz", **z)
        assert plates_main(["--episode", str(folder), "--out", str(tmp_path / f"plates{shift}")]) == 0
        labels = json.loads((tmp_path / f"plates{shift}" / "plates.json").read_text())["labels"]["side"]
        from pose6daug.swap.augment import augment_episode

        res = augment_episode(folder, poses, tmp_path / f"plates{shift}", lift_rig["objects"] / "rs_lemon", 0,
                              SwapParams(), tmp_path / f"aug{shift}")  # fmt: skip
        verdicts[shift] = (labels, res["qc"])
    (two, qc2), (six, qc6) = verdicts[2], verdicts[6]
    assert two["min_iou"] < 0.5 <= two["min_agreement"] and "labels" not in qc2["rejected_by"], qc2["reasons"]
    assert six["min_agreement"] < 0.5 and "labels" in qc6["rejected_by"]
