"""Import one demonstration of a robosuite, robomimic or MimicGen HDF5 file as a source episode (rule
``import_episode``): replayed in the dataset's *own* environment, rebuilt from its env args and its model XML, as
robomimic's ``dataset_states_to_obs`` does, and rendered in the chosen cameras with depth and labels.

The file's layout (robosuite's ``collect_human_demonstrations`` / robomimic / MimicGen):

* ``data`` attributes: ``env_args`` (robomimic, MimicGen: JSON with ``env_name`` and ``env_kwargs``) or ``env`` and
  ``env_info`` (robosuite: the env name, and JSON with its ``robots`` and ``controller_configs``);
* ``data/<demo>``: attribute ``model_file`` (the MJCF of the demo's task instance), datasets ``states`` (T, n)
  (MuJoCo states flattened as ``[time, qpos, qvel]``, each before the step's action) and ``actions`` (T, a);
* MimicGen adds ``data/<demo>/datagen_info``: ``eef_pose`` (T, 4, 4), ``gripper_action`` (T, 1),
  ``object_poses/<name>`` (T, 4, 4) and ``subtask_term_signals/<name>`` (T,).  Where present, the gripper action
  gives the grasp, the object names pick the object body, and the subtask boundaries are kept in ``meta.json``.

What the episode records, from the replay (DESIGN.md section 3): every camera's ``K`` and ``T_cam_world`` per frame,
RGB, metric depth and labels (robot, object and fixtures, from the model's body tree), the eef pose (robosuite's
eef site), the gripper opening (the gap between its finger pads) and closing command (the action's last entry > 0), the
object body's pose, the finger-pad points (``gripper.npz``), the object's mesh from its geoms in its body frame, and
the supports (the top faces of the model's fixed boxes).  The resolved model XML is kept as ``source_model.xml``.
With ``render.robot_visual: lowpoly`` (the config's ``scene.geometry.robot_visual``), the robot's visual-only
meshes are decimated as in the project's scene (``pose6daug.sim.robot_mesh``); physics and collision meshes are
untouched.

    python -m pose6daug.sources.hdf5 --spec '{"episode": "lift0", "hdf5": "demo.hdf5", "demo": "demo_1", ...}' \\
        --out results/episodes/lift0
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd

import pose6daug
from pose6daug.core import cli, runtime
from pose6daug.core.contract import SEGMENTATION_LABELS, Episode, write_episode_files
from pose6daug.core.io_utils import atomic
from pose6daug.sim.episode import render_states, robot_joints
from pose6daug.sim.gripper import eef_pose, finger_pad_geoms, grasp_interval, pad_gaps, record_gripper
from pose6daug.sim.render import ROBOT_PREFIXES
from pose6daug.sim.robot_mesh import use_lowpoly_visuals_xml
from pose6daug.sim.scene import quat_wxyz_look_at
from pose6daug.sources.demos import read_demo
from pose6daug.sources.model import (
    T_world_body,
    body_id,
    free_bodies,
    marker_bodies,
    model_lighting,
    model_supports,
    object_mesh,
    resolve_assets,
    subtree,
    tree_labels,
)

log = logging.getLogger("pose6daug.sources.hdf5")

DEFAULT_CAMERAS = ["agentview", "robot0_eye_in_hand"]  # an entry without ``cameras``: robosuite's usual two


def make_source_env(env_name: str, env_kwargs: dict, where: str):
    """The dataset's environment, camera-less (rendering is the import's own), with its robots and controller.
    A controller config of another robosuite version gives way to the BASIC composite controller: replaying
    states does not use it."""
    import robosuite as suite
    from robosuite.controllers import load_composite_controller_config

    kw = {k: v for k, v in env_kwargs.items() if k not in ("has_renderer", "has_offscreen_renderer", "use_camera_obs",
                                                          "camera_names", "camera_heights", "camera_widths",
                                                          "camera_depths", "camera_segmentations", "renderer")}  # fmt: skip
    kw.update(has_renderer=False, has_offscreen_renderer=False, use_camera_obs=False, ignore_done=True)
    if env_name not in suite.ALL_ENVIRONMENTS:
        raise ValueError(f"{where}: unknown robosuite environment {env_name!r}")
    try:
        return suite.make(env_name, **kw)
    except Exception as e:  # noqa: BLE001 - robosuite raises many kinds for a foreign controller config
        if "controller_configs" not in kw:
            raise ValueError(f"{where}: robosuite cannot make {env_name!r} with {sorted(kw)} ({e})") from None
        log.warning("%s: controller config not usable here (%s); the BASIC controller stands in", where, e)
        kw["controller_configs"] = load_composite_controller_config(controller="BASIC")
        return suite.make(env_name, **kw)


def add_cameras(xml: str, cameras: list) -> tuple[str, dict[str, str]]:
    """The model XML with the added cameras (entries ``{"name", "pos", "lookat", "fovy"}`` of ``cameras``) in its
    world body, and the map from each episode camera to its MuJoCo camera (a string entry names one of the
    model's own)."""
    root = ET.fromstring(xml)
    world = root.find("worldbody")
    out = {}
    for c in cameras:
        if isinstance(c, str):
            out[c] = c
            continue
        q = quat_wxyz_look_at(np.asarray(c["pos"], float), np.asarray(c["lookat"], float))
        ET.SubElement(world, "camera", name=c["name"], mode="fixed", pos=" ".join(map(str, c["pos"])),
                      quat=" ".join(map(str, q)), fovy=str(c.get("fovy", 45.0)))  # fmt: skip
        out[c["name"]] = c["name"]
    return ET.tostring(root, encoding="unicode"), out


def moving_body(model, data, states, env, closed: np.ndarray, where: str) -> int:
    """The body that moves with the gripper: of the free bodies that move more than 1 cm over the demo, the one whose
    position in the eef frame varies least while the gripper is closed."""
    names = free_bodies(model)
    ids = [body_id(model, n, where) for n in names]
    pos, rel = {b: [] for b in ids}, {b: [] for b in ids}
    for t in range(len(states)):
        env.sim.set_state_from_flattened(states[t])
        env.sim.forward()
        e = eef_pose(env)
        for b in ids:
            pos[b].append(data.xpos[b].copy())
            if closed[t]:
                rel[b].append(np.linalg.solve(e, T_world_body(data, b))[:3, 3])
    moving = [b for b in ids if np.ptp(np.array(pos[b]), 0).max() > 0.01]
    if not moving:
        raise ValueError(f"{where}: no free body moves with the gripper (free bodies: {names}); name object_body")
    return min(moving, key=lambda b: float(np.linalg.norm(np.ptp(np.array(rel[b]), 0))))


# At grasp onset both finger pads touch what the gripper holds: a body farther than this from either pad is not it.
PAD_GAP_BOUND_M = 0.006


def check_held(rows: list[dict], gripper: dict, mesh, name: str, find_moving, model, where: str) -> None:
    """The object body is what the gripper holds: at grasp onset (the fingers stopped closing) both finger pads are
    within ``PAD_GAP_BOUND_M`` of its surface.  Otherwise a clear error naming the body and the one that does move
    with the gripper (``find_moving()``: a body id)."""
    closed = np.array([r["gripper_closed"] for r in rows])
    onset, _ = grasp_interval(closed, np.array([r["gripper_opening_m"] for r in rows]))
    gaps = pad_gaps(gripper["pads_world"][onset], rows[onset]["T_world_obj"], mesh.vertices, mesh.faces)
    if max(gaps) <= PAD_GAP_BOUND_M:
        return
    try:
        moving = model.body(find_moving()).name
    except ValueError:
        moving = None
    hint = (f"; the body that moves with the gripper is {moving!r}: name it as object_body" if moving and moving != name
            else "")  # fmt: skip
    raise ValueError(
        f"{where}: object body {name!r} is not what the gripper holds: at grasp onset (frame {onset}) its finger pads "
        f"are {gaps[0] * 1000:.0f} and {gaps[1] * 1000:.0f} mm from it (at most {PAD_GAP_BOUND_M * 1000:g} mm){hint}"
    )


def import_demo(spec: dict, out_dir) -> dict:
    """Replay, render and write one demo as an episode folder (nothing is written when anything fails)."""
    t0 = time.process_time()
    path, demo = Path(spec["hdf5"]), spec["demo"]
    where = f"{path}: data/{demo}"
    d = read_demo(path, demo)
    states, actions = d["states"], d["actions"]
    env = make_source_env(d["env_name"], d["env_kwargs"], str(path))
    xml = resolve_assets(d["xml"], env, where=f"{where}.attrs['model_file']")
    xml, cameras = add_cameras(xml, spec.get("cameras") or DEFAULT_CAMERAS)
    render = spec.get("render", {})
    if render.get("robot_visual", "full") == "lowpoly":  # as the project's scene: a third of a render pass
        root = ET.fromstring(xml)
        use_lowpoly_visuals_xml(root, int(render.get("robot_visual_faces", 20000)), ROBOT_PREFIXES)
        xml = ET.tostring(root, encoding="unicode")
    env.reset_from_xml_string(xml)
    n = env.sim.get_state().flatten().shape[0]
    if states.shape[1] != n:
        raise ValueError(
            f"{where}/states: {states.shape[1]} values per state, but the model of its model_file has {n} "
            "(states of another model?)"
        )
    model, data = env.sim.model._model, env.sim.data._data
    missing = [c for c, m in cameras.items() if m not in [model.camera(i).name for i in range(model.ncam)]]
    if missing:
        known = [model.camera(i).name for i in range(model.ncam)]
        raise ValueError(f"{where}: cameras {missing} are not in the model (its cameras: {known})")
    dg = d["datagen"] or {}
    command = dg.get("gripper_action") if dg.get("gripper_action") is not None else actions[:, -1:]
    closed = command[:, -1] > 0
    if not closed.any():
        raise ValueError(
            f"{where}: the gripper never closes (the last action entry is never > 0): no grasp to swap"
        )
    if spec.get("object_body"):
        obj = body_id(model, spec["object_body"], where)
    else:
        named = [f"{o}_main" for o in dg.get("objects", [])] + list(dg.get("objects", []))
        hit = [n for n in named if n in free_bodies(model)]
        obj = body_id(model, hit[0], where) if hit else moving_body(model, data, states, env, closed, where)
    rows = []
    for t, s in enumerate(states):
        env.sim.set_state_from_flattened(s)
        env.sim.forward()
        joint_pos, opening = robot_joints(env)  # as the project's recorder writes them
        rows.append(
            {
                "frame": t,
                "time_s": t / float(env.control_freq),
                "action": actions[t],
                "joint_pos": joint_pos,
                "T_world_eef": eef_pose(env),
                "gripper_opening_m": opening,
                "gripper_closed": bool(closed[t]),
                "T_world_obj": T_world_body(data, obj),
                "sim_state": s,
            }
        )
    success = bool(env._check_success())  # at the last state (a stock robosuite environment)
    jitter = np.ptp([r["T_world_obj"][:3, 3] for r in rows], 0).max()
    if jitter < 0.005:
        raise ValueError(f"{where}: object body {model.body(obj).name!r} never moves (by {jitter * 1000:.1f} mm)")
    t1 = time.process_time()
    frames, K, T_cam_world = render_states(
        env, states, cameras, render.get("width", 128), render.get("height", 128), render.get("shadows", True),
        render.get("reflections", False), labels=tree_labels(model, obj),
    )  # fmt: skip
    gripper = record_gripper(env, states, geoms=finger_pad_geoms(env))
    env.sim.set_state_from_flattened(states[0])
    env.sim.forward()
    mesh = object_mesh(model, data, obj)
    check_held(rows, gripper, mesh, model.body(obj).name, lambda: moving_body(model, data, states, env, closed, where),
               model, where)  # fmt: skip
    supports = model_supports(model, data, subtree(model, obj))
    lighting = model_lighting(model, data)
    render_cpu = time.process_time() - t1
    subtasks = {k: int(np.argmax(v > 0)) if (v > 0).any() else None for k, v in dg.get("subtasks", {}).items()}
    meta = {
        "episode": spec["episode"],
        "task": spec.get("task") or d["env_name"],
        "object_id": spec.get("object_id") or model.body(obj).name,
        "object_category": spec.get("object_category", "unknown"),
        "object_split": "id",
        "object_body": model.body(obj).name,
        "fps": int(env.control_freq) if float(env.control_freq).is_integer() else float(env.control_freq),
        "cameras": list(cameras),
        "mujoco_cameras": cameras,
        "image_size": [render.get("height", 128), render.get("width", 128)],
        "n_frames": len(rows),
        "success": success,
        "segmentation_labels": SEGMENTATION_LABELS,
        "visual_markers": [model.body(b).name for b in marker_bodies(model, obj)],
        "supports": supports,
        "lighting": lighting,
        "source": {
            "kind": "mimicgen" if d["datagen"] else "robosuite/robomimic hdf5",
            "file": str(path),
            "demo": demo,
            "env_name": d["env_name"],
            "env_kwargs": d["env_kwargs"],
            "subtask_term_frames": subtasks,
        },
        "software": {
            "pose6daug": pose6daug.__version__,
            "robosuite": __import__("robosuite").__version__,
            "mujoco": __import__("mujoco").__version__,
            "gl": runtime.configure_gl(),
        },
        "cpu_seconds": {"replay": t1 - t0, "render": render_cpu},
    }
    env.close()
    ep = Episode(None, meta, K, T_cam_world, frames, pd.DataFrame(rows), gripper)
    with atomic(out_dir, folder=True) as tmp, tempfile.TemporaryDirectory() as scratch:
        glb = Path(scratch) / "object_mesh.glb"
        mesh.export(glb)
        write_episode_files(tmp, ep, glb)
        (tmp / "source_model.xml").write_text(xml)
    log.info("%s -> %s: %d frames, object %s, %.1f s CPU", where, out_dir, len(rows), model.body(obj).name,
             time.process_time() - t0)  # fmt: skip
    return meta


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spec", required=True, help="the episode's import spec as JSON (what the workflow passes)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    import_demo(json.loads(args.spec), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
