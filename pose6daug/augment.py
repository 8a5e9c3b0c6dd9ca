"""The swap (rule ``augment``, DESIGN.md section 4): one augmented episode per (source episode, target, seed).

1. Pose: the source object's trajectory ``T_world_obj(t)`` (kinematic by default, or the simulator's) from
   ``results/poses``.
2. Perturbation, drawn from the seed in the source's canonical frame: rotation about z, a flip (upside down, with a
   config probability), a shift along the horizontal part of the gripper's approach axis, and a vertical rescale
   that brings the target's top into a band above the fingertips; always re-seated on z = 0.  The perturbation and
   the scale are baked into the target mesh, so ``T_world_tgt(t) = T_world_obj(t)`` holds for that mesh.
3. Grasp compatibility at grasp onset: the target's width across the finger-closing axis at fingertip height against
   the source's (the gap the fingers closed to); a horizontal rescale within bounds, or rejection with a reason.
   Gripper-object penetration over the whole trajectory, with the finger pads posed by the recorded robot state.
4. Render the target in every camera (``pose6daug.mesh_render``) and composite over the plate: the target shows where
   it is nearer than the plate (whose robot pixels keep their depth), so the robot stays on top where it is in front.

Rejected swaps are written too, with ``qc.json`` saying ``"pass": false`` and why.

    python -m pose6daug.augment --episode results/episodes/ep000 --poses results/poses/ep000 \
        --plates results/plates/ep000 --target results/objects/jar_3 --seed 0 --params '{...}' \
        --out results/augmented/ep000/jar_3/0
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
import zlib
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from pose6daug.geometry import inv_T, rot_z
from pose6daug.render import LABEL_OBJECT, LABEL_ROBOT

log = logging.getLogger("pose6daug.augment")


@dataclass
class SwapParams:
    """Perturbation and grasp-compatibility settings (config section ``swap``)."""

    pose_source: str = "kinematic"
    rotation_deg: float = 180.0  # yaw drawn uniformly in [-rotation_deg, rotation_deg]
    flip_prob: float = 0.0
    shift_m: float = 0.02  # along the horizontal part of the approach axis, uniformly in [-shift_m, shift_m]
    rescale: bool = True
    grasp_band_m: tuple[float, float] = (0.015, 0.04)  # target top above the fingertips
    vertical_scale_bounds: tuple[float, float] = (0.5, 2.0)
    width_tolerance_m: float = 0.004
    width_scale_bounds: tuple[float, float] = (0.7, 1.3)
    max_penetration_m: float = 0.004

    @classmethod
    def from_dict(cls, d: dict) -> "SwapParams":
        p = cls()
        for k, v in d.items():
            if not hasattr(p, k):
                raise ValueError(f"swap: unknown key {k!r}")
            setattr(p, k, tuple(v) if isinstance(v, list) else v)
        if p.pose_source not in ("kinematic", "sim"):
            raise ValueError(f"swap.pose_source must be 'kinematic' or 'sim'. Got {p.pose_source!r}")
        return p


def perturbation_rng(seed: int, episode: str, target: str) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(episode.encode()), zlib.crc32(target.encode())])


def draw_perturbation(rng: np.random.Generator, params, approach_xy: np.ndarray) -> tuple[float, bool, float]:
    """``(yaw_rad, flip, shift_m)``: the seeded perturbation (also drawn by the MimicGen-style baseline)."""
    yaw = float(rng.uniform(-1, 1) * np.deg2rad(params.rotation_deg))
    flip = bool(rng.uniform() < params.flip_prob)
    shift = float(rng.uniform(-1, 1) * params.shift_m) if np.any(approach_xy) else 0.0
    return yaw, flip, shift


def perturbation_rotation(yaw: float, flip: bool) -> np.ndarray:
    R = rot_z(yaw)
    if flip:
        R = R @ np.diag([1.0, -1.0, -1.0])  # upside down: a half turn about the canonical x axis
    return R


def approach_xy(T_canon_eef: np.ndarray) -> np.ndarray:
    """Unit horizontal part of the approach axis (eef z) in the object's canonical frame; zeros when vertical."""
    a_xy = T_canon_eef[:2, 2]
    n = np.linalg.norm(a_xy)
    return a_xy / n if n > 0.2 else np.zeros(2)


def width_at_height(vertices: np.ndarray, faces: np.ndarray, z: float, axis_xy: np.ndarray) -> float:
    """Extent (m) of the mesh's horizontal cross-section at height ``z`` along the horizontal unit ``axis_xy``."""
    import trimesh

    section = trimesh.Trimesh(vertices, faces, process=False).section(
        plane_origin=[0, 0, z], plane_normal=[0, 0, 1]
    )
    if section is None:
        return 0.0
    proj = section.vertices[:, :2] @ axis_xy
    return float(proj.max() - proj.min())


def reseat(vertices: np.ndarray) -> np.ndarray:
    """Translate so the mesh rests on z = 0 (the perturbation never lifts or sinks the object)."""
    out = vertices.copy()
    out[:, 2] -= out[:, 2].min()
    return out


@dataclass
class GraspGeometry:
    """The source grasp at onset, in the source's canonical frame."""

    fingertip_canon: np.ndarray  # (3,) eef site position
    closing_axis_canon: np.ndarray  # (3,) unit, finger-closing direction
    approach_xy: np.ndarray  # (2,) unit horizontal part of the approach axis (zeros when vertical)
    source_width_m: float
    opening_m: float


def grasp_geometry(
    T_obj_onset, T_eef_onset, closing_axis_eef, src_vertices, src_faces, opening_m
) -> GraspGeometry:
    T_canon_eef = inv_T(T_obj_onset) @ T_eef_onset
    tip = T_canon_eef[:3, 3]
    closing = T_canon_eef[:3, :3] @ closing_axis_eef
    a_xy = approach_xy(T_canon_eef)
    c_xy = closing[:2] / max(np.linalg.norm(closing[:2]), 1e-9)
    w = width_at_height(
        src_vertices, src_faces, float(np.clip(tip[2], 1e-4, src_vertices[:, 2].max() - 1e-4)), c_xy
    )
    return GraspGeometry(tip, closing, a_xy, w, float(opening_m))


def plan_swap(tgt_vertices, tgt_faces, grasp: GraspGeometry, params: SwapParams, rng) -> tuple[np.ndarray, dict]:
    """Perturb and scale the target (canonical frame); returns its vertices and the record of what was done."""
    yaw, flip, shift = draw_perturbation(rng, params, grasp.approach_xy)
    v = reseat(tgt_vertices @ perturbation_rotation(yaw, flip).T)
    v[:, :2] -= (v[:, :2].max(0) + v[:, :2].min(0)) / 2  # footprint centred on the canonical origin
    v[:, :2] += shift * grasp.approach_xy
    record = {
        "yaw_rad": yaw,
        "flip": flip,
        "shift_m": shift,
        "approach_xy": grasp.approach_xy.tolist(),
        "scale_z": 1.0,
        "scale_xy": 1.0,
        "reasons": [],
    }
    gh = float(grasp.fingertip_canon[2])
    height = float(v[:, 2].max())
    lo, hi = params.grasp_band_m
    if params.rescale and not (gh + lo <= height <= gh + hi):
        s = (gh + lo) / height if height < gh + lo else (gh + hi) / height
        if params.vertical_scale_bounds[0] <= s <= params.vertical_scale_bounds[1]:
            v[:, 2] *= s
            record["scale_z"] = s
        else:
            record["reasons"].append(
                f"height: a vertical scale of {s:.2f} would be needed, outside the bounds "
                f"{list(params.vertical_scale_bounds)}"
            )
    c_xy = grasp.closing_axis_canon[:2] / max(np.linalg.norm(grasp.closing_axis_canon[:2]), 1e-9)
    z_tip = float(np.clip(gh, 1e-4, v[:, 2].max() - 1e-4))
    w = width_at_height(v, tgt_faces, z_tip, c_xy)
    record["target_width_m"] = w
    record["source_width_m"] = grasp.source_width_m
    if w <= 0:
        record["reasons"].append("width: the target has no cross-section at fingertip height")
    elif params.rescale and abs(w - grasp.source_width_m) > params.width_tolerance_m:
        s = grasp.source_width_m / w
        if params.width_scale_bounds[0] <= s <= params.width_scale_bounds[1]:
            centre = np.array([0.0, 0.0]) + shift * grasp.approach_xy
            v[:, :2] = (v[:, :2] - centre) * s + centre
            record["scale_xy"] = s
            record["target_width_m"] = w * s
        else:
            record["reasons"].append(
                f"width: {w * 100:.1f} cm across the fingers against the {grasp.source_width_m * 100:.1f}"
                f" cm they closed to; a scale of {s:.2f} is outside {list(params.width_scale_bounds)}"
            )
    elif abs(w - grasp.source_width_m) > params.width_tolerance_m:
        record["reasons"].append(
            f"width: {w * 100:.1f} cm across the fingers against {grasp.source_width_m * 100:.1f} cm "
            "(rescaling disabled)"
        )
    return v, record


PAD_GEOMS = ("gripper0_right_finger1_pad_collision", "gripper0_right_finger2_pad_collision")


def pad_points(env, states: np.ndarray, n: int = 4) -> np.ndarray:
    """Points (world) on the two finger pads of the Panda gripper, ``(T, 2 * n**3, 3)``, in recorded simulator
    states ``(T, n_state)``."""
    model, data = env.sim.model._model, env.sim.data._data
    g = np.linspace(-1, 1, n)
    grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    gids = [model.geom(name).id for name in PAD_GEOMS]
    out = np.empty((len(states), 2 * len(grid), 3))
    for t, state in enumerate(states):
        env.sim.set_state_from_flattened(state)
        env.sim.forward()
        out[t] = np.concatenate(
            [data.geom_xpos[i] + (grid * model.geom_size[i]) @ data.geom_xmat[i].reshape(3, 3).T for i in gids]
        )
    return out


def penetration_depths(pads_world: np.ndarray, T_world_tgt, vertices, faces, frames) -> np.ndarray:
    """Deepest finger-pad point (``pads_world (T, P, 3)``, from :func:`pad_points`) inside the mesh at
    ``T_world_tgt`` (m, 0 when none) at each of ``frames``."""
    import open3d as o3d

    t = o3d.t.geometry.TriangleMesh()
    t.vertex.positions = o3d.core.Tensor(vertices.astype(np.float32))
    t.triangle.indices = o3d.core.Tensor(faces.astype(np.int32))
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(t)
    frames = np.asarray(frames)
    T = np.stack([inv_T(T_world_tgt[f]) for f in frames])
    p_obj = np.einsum("tij,tpj->tpi", T[:, :3, :3], pads_world[frames]) + T[:, None, :3, 3]
    sd = scene.compute_signed_distance(o3d.core.Tensor(p_obj.reshape(-1, 3).astype(np.float32))).numpy()
    return np.maximum(0.0, -sd.reshape(len(frames), -1).min(1)).astype(np.float64)


ROBOT_CONTACT_MARGIN_M = 0.002


def composite(plate_rgb, plate_depth, plate_seg, tgt_rgb, tgt_depth, tgt_mask):
    """Back to front: the plate, then the target wherever it is nearer than the plate (robot pixels in the plate keep
    their depth, so the robot stays on top where it is in front of the target).  Fingers in contact sink slightly
    into the object in simulation; within ``ROBOT_CONTACT_MARGIN_M`` the robot wins."""
    margin = np.where(plate_seg == LABEL_ROBOT, ROBOT_CONTACT_MARGIN_M, 0.0)
    show = tgt_mask & (tgt_depth < plate_depth - margin)
    rgb = np.where(show[..., None], tgt_rgb, plate_rgb)
    depth = np.where(show, tgt_depth, plate_depth).astype(np.float32)
    seg = np.where(show, LABEL_OBJECT, plate_seg).astype(np.uint8)
    return rgb, depth, seg


def contact_sheet(original: dict, augmented: dict, cameras: list[str], n_times: int = 4):
    """4 time steps x the views, original row above augmented row, per time step."""
    from PIL import Image

    T = original[cameras[0]].shape[0]
    idx = np.linspace(0, T - 1, n_times).round().astype(int)
    rows = []
    for t in idx:
        rows.append(np.concatenate([original[c][t] for c in cameras], 1))
        rows.append(np.concatenate([augmented[c][t] for c in cameras], 1))
    return Image.fromarray(np.concatenate(rows, 0))


@dataclass
class SwapPlan:
    """Everything the swap decides before rendering (shared with the per-view 2D editing baseline)."""

    ep: object  # pose6daug.episode_io.Episode
    target: object  # pose6daug.objects.ObjectInfo
    T_world_tgt: np.ndarray  # (T, 4, 4) pose of the baked target mesh
    onset: int
    release: int
    grasp: GraspGeometry
    vertices: np.ndarray  # baked target mesh (perturbed and scaled)
    faces: np.ndarray
    visual: object  # the target's trimesh visual (texture), valid for ``vertices``
    record: dict
    src_mesh: object
    states: np.ndarray  # (T, n) source simulator states
    pads_world: np.ndarray  # (T, P, 3) points on the finger pads


def plan_target(ep_dir, poses_dir, target_dir, seed: int, params: SwapParams):
    """Load a source episode and plan the target for ``seed`` (no simulator: the gripper geometry comes from
    ``results/poses``)."""
    from pose6daug.episode_io import load_episode
    from pose6daug.objects import load_object
    from pose6daug.objects.library import load_mesh_file
    from pose6daug.poses import load_gripper, load_poses

    ep = load_episode(ep_dir)
    target = load_object(target_dir)
    T_obj, (onset, release) = load_poses(poses_dir, params.pose_source)
    if len(T_obj) != ep.n_frames:
        raise ValueError(f"{poses_dir}/poses.npz: {len(T_obj)} poses for an episode of {ep.n_frames} frames")
    pads, closing_axis = load_gripper(poses_dir, ep.n_frames)
    src_mesh = load_mesh_file(Path(ep_dir) / "object_mesh.glb")
    tgt_mesh = target.load_mesh()
    states = np.stack(ep.trajectory["sim_state"].to_numpy())
    grasp = grasp_geometry(
        T_obj[onset],
        ep.matrices("T_world_eef")[onset],
        closing_axis,
        np.asarray(src_mesh.vertices),
        np.asarray(src_mesh.faces),
        ep.trajectory["gripper_opening_m"].iloc[onset],
    )
    rng = perturbation_rng(seed, ep.meta["episode"], target.id)
    vertices, record = plan_swap(np.asarray(tgt_mesh.vertices), np.asarray(tgt_mesh.faces), grasp, params, rng)
    plan = SwapPlan(
        ep,
        target,
        T_obj,
        onset,
        release,
        grasp,
        vertices,
        np.asarray(tgt_mesh.faces),
        tgt_mesh.visual,
        record,
        src_mesh,
        states,
        pads,
    )
    return plan


def load_plates(plates_dir, ep) -> dict:
    from pose6daug.io_utils import load_npz

    plates = {}
    for c in ep.cameras:
        path = Path(plates_dir) / f"{c}.npz"
        if not path.exists():
            raise FileNotFoundError(f"{path}: no plate for camera {c!r}")
        plates[c] = load_npz(path, ("rgb", "depth", "seg"))
        H, W = ep.meta["image_size"]
        if plates[c]["rgb"].shape != (ep.n_frames, H, W, 3):
            raise ValueError(
                f"{path}: rgb of shape {plates[c]['rgb'].shape}; the episode has {ep.n_frames} frames of {H}x{W}"
            )
    return plates


def augmented_meta(ep, target, vertices, seed: int, method: str) -> dict:
    meta = dict(ep.meta)
    meta.update(
        {
            "episode": f"{ep.meta['episode']}/{target.id}/{seed}",
            "object_id": target.id,
            "object_category": target.category,
            "object_split": target.split,
            "object_dims_m": (vertices.max(0) - vertices.min(0)).tolist(),
            "augmented": True,
            "method": method,
            "source_episode": ep.meta["episode"],
            "source_object_id": ep.meta["object_id"],
            "sim_state_describes": "the source episode (with the source object)",
        }
    )
    return meta


def write_augmented_files(tmp: Path, ep, meta: dict, frames: dict, traj, target_mesh) -> None:
    """The episode files of an augmented episode (source layout, the target mesh as ``object_mesh.glb``), a
    preview of original and augmented views side by side, and the contact sheet, into the folder ``tmp``."""
    from pose6daug.episode_io import Episode, write_episode_files

    glb = tmp / ".target.glb"
    target_mesh.export(glb)
    original = {c: ep.frames[c].rgb for c in ep.cameras}
    augmented = {c: frames[c].rgb for c in ep.cameras}
    views = list(original.values()) + list(augmented.values())
    write_episode_files(tmp, Episode(None, meta, ep.K, ep.T_cam_world, frames, traj), glb, preview_views=views)
    glb.unlink()
    contact_sheet(original, augmented, ep.cameras).save(tmp / "contact_sheet.png")


def augment_episode(ep_dir, poses_dir, plates_dir, target_dir, seed: int, params: SwapParams, out_dir) -> dict:
    import trimesh

    from pose6daug.episode_io import CameraFrames
    from pose6daug.io_utils import atomic_dir, write_json
    from pose6daug.mesh_render import MeshRenderer

    t0 = time.process_time()
    plan = plan_target(ep_dir, poses_dir, target_dir, seed, params)
    ep, target, grasp = plan.ep, plan.target, plan.grasp
    onset, release, record = plan.onset, plan.release, plan.record
    vertices, faces, src_mesh = plan.vertices, plan.faces, plan.src_mesh
    T_world_tgt = plan.T_world_tgt  # the perturbation is baked into the target's vertices
    plates = load_plates(plates_dir, ep)

    # Penetration over the whole trajectory: descending around a too-wide target is caught as well as squeezing it.
    frames_all = np.arange(ep.n_frames)
    pen = penetration_depths(plan.pads_world, T_world_tgt, vertices, faces, frames_all)
    src_v, src_f = np.asarray(src_mesh.vertices), np.asarray(src_mesh.faces)
    pen_src = penetration_depths(
        plan.pads_world, T_world_tgt, src_v, src_f, frames_all[:: max(1, ep.n_frames // 30)]
    )
    lowest0 = (vertices @ T_world_tgt[0][:3, :3].T + T_world_tgt[0][:3, 3])[:, 2].min()
    support0 = min((s["z"] for s in ep.meta.get("supports", [])), key=lambda z: abs(z - lowest0), default=lowest0)
    reasons = list(record.pop("reasons"))
    if pen.max() > params.max_penetration_m + pen_src.max():
        reasons.append(
            f"penetration: finger pads {pen.max() * 1000:.1f} mm inside the target (source object: "
            f"{pen_src.max() * 1000:.1f} mm)"
        )

    tgt_tm = trimesh.Trimesh(vertices, faces, visual=plan.visual, process=False)
    renderer = MeshRenderer(tgt_tm)
    H, W = ep.meta["image_size"]
    frames = {}
    for c in ep.cameras:
        out_rgb = np.empty_like(ep.frames[c].rgb)
        out_depth = np.empty_like(ep.frames[c].depth_m)
        out_seg = np.empty_like(ep.frames[c].seg)
        for t in range(ep.n_frames):
            rgb, depth, mask = renderer.render(ep.K[c], ep.T_cam_world[c][t], T_world_tgt[t], H, W)
            out_rgb[t], out_depth[t], out_seg[t] = composite(
                plates[c]["rgb"][t], plates[c]["depth"][t], plates[c]["seg"][t], rgb, depth, mask
            )
        frames[c] = CameraFrames(out_rgb, out_depth, out_seg)

    traj = ep.trajectory.copy()
    traj["T_world_obj"] = list(T_world_tgt)
    meta = augmented_meta(ep, target, vertices, seed, "pose6daug")
    qc = {
        "pass": not reasons,
        "reasons": reasons,
        "grasp": {
            "onset": onset,
            "release": release,
            "fingertip_height_m": float(grasp.fingertip_canon[2]),
            "source_width_m": grasp.source_width_m,
            "target_width_m": record["target_width_m"],
            "finger_opening_m": grasp.opening_m,
        },
        "penetration_m": {
            "max": float(pen.max()),
            "mean": float(pen.mean()),
            "frame_of_max": int(pen.argmax()),
            "source_max": float(pen_src.max()),
            "per_frame": pen.round(5).tolist(),
        },
        "support_gap_m_at_t0": float(lowest0 - support0),
    }
    augment = {
        "seed": seed,
        "target": target.id,
        "pose_source": params.pose_source,
        "params": asdict(params),
        "perturbation": record,
        "T_world_tgt_equals_T_world_obj_with_baked_mesh": True,
        "cpu_seconds": time.process_time() - t0,
    }
    with atomic_dir(out_dir) as tmp:
        write_augmented_files(tmp, ep, meta, frames, traj, tgt_tm)
        write_json(tmp / "augment.json", augment)
        write_json(tmp / "qc.json", qc)
    return {"qc": qc, "augment": augment}


def augment_batch(
    ep_dir, poses_dir, plates_dir, objects_root, jobs, params: SwapParams, out_root, manifest
) -> dict:
    """Several augmented episodes of one source episode in one job (``swap.per_job`` > 1): ``jobs`` lists
    ``(target, seed)``; each episode goes to ``out_root/{target}/{seed}`` as the single-episode job writes it. A folder
    already there from an earlier, interrupted run with the same settings is kept, not recomputed. The manifest
    (written last, atomically) lists every folder and whether it passed."""
    from pose6daug.io_utils import read_json, write_json

    rows = []
    for target, seed in jobs:
        out = Path(out_root) / str(target) / str(seed)
        done = out / "augment.json"
        same = json.loads(json.dumps(asdict(params)))
        if done.exists() and read_json(done).get("params") == same and (out / "qc.json").exists():
            qc, reused = read_json(out / "qc.json"), True
        else:
            qc = augment_episode(ep_dir, poses_dir, plates_dir, Path(objects_root) / target, seed, params, out)[
                "qc"
            ]
            reused = False
        rows.append(
            {"target": target, "seed": int(seed), "folder": str(out), "pass": qc["pass"], "reused": reused}
        )
        log.info("%s: %s%s", out, "PASS" if qc["pass"] else "REJECTED", " (kept from an earlier run)" * reused)
    record = {"episode": str(ep_dir), "episodes": rows}
    write_json(Path(manifest), record)
    return record


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    for name in ("episode", "poses", "plates"):
        ap.add_argument(f"--{name}", required=True)
    ap.add_argument("--target", help="one augmented episode: the target's library entry (with --seed, --out)")
    ap.add_argument("--seed", type=int)
    ap.add_argument("--out")
    ap.add_argument("--jobs", help="a batch: JSON [[target, seed], ...] (with --objects, --out-root, --manifest)")
    ap.add_argument("--objects", help="the object library folder (batch)")
    ap.add_argument("--out-root", help="results/augmented/{episode} (batch)")
    ap.add_argument("--manifest", help="the batch's manifest (batch)")
    ap.add_argument("--params", default="{}", help="swap parameters as JSON (config section swap)")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    params = SwapParams.from_dict(json.loads(args.params))
    if args.jobs is not None:
        if not (args.objects and args.out_root and args.manifest):
            ap.error("--jobs needs --objects, --out-root and --manifest")
        augment_batch(
            args.episode, args.poses, args.plates, args.objects, json.loads(args.jobs), params, args.out_root,
            args.manifest,
        )  # fmt: skip
        return 0
    if args.target is None or args.seed is None or args.out is None:
        ap.error("one augmented episode needs --target, --seed and --out (or a batch: --jobs)")
    res = augment_episode(args.episode, args.poses, args.plates, args.target, args.seed, params, args.out)
    log.info(
        "%s: %s %s; perturbation %s",
        args.out,
        "PASS" if res["qc"]["pass"] else "REJECTED",
        res["qc"]["reasons"],
        res["augment"]["perturbation"],
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
