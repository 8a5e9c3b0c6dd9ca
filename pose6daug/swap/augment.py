"""The swap (rule ``augment``, DESIGN.md section 4): one augmented episode per (source episode, target, seed).

1. Pose: the source object's trajectory ``T_world_obj(t)`` (kinematic by default, or the simulator's) from
   ``results/poses``.
2. Perturbation, drawn from the seed in the source's canonical frame: rotation about z, a flip (upside down, with a
   config probability), a shift along the horizontal part of the gripper's approach axis, and a vertical rescale
   that brings the target's top into a band above the fingertips; always re-seated on z = 0.  The perturbation and
   the scale are baked into the target mesh, so ``T_world_tgt(t) = T_world_obj(t)`` holds for that mesh.
3. Grasp compatibility at grasp onset: the target's width across the finger-closing axis at fingertip height against
   the source's (the gap the fingers closed to); a horizontal rescale within bounds, or rejection with a reason.
   With ``swap.fingers: retarget`` (``pose6daug.swap.fingers``) the fingers close on the target at its own width
   instead, within the widest they open, and the robot is re-drawn where its fingers move.
   Gripper-object penetration over the whole trajectory, with the finger pads posed by the recorded robot state,
   and the hand: a target too tall for a grasp from above reaches into the palm.  The episode's labels, as the
   plates stage measured them (against the object's projection; scene pixels that move in a static view).
   Physics (``pose6daug.swap.physics``): the recorded actions replayed open loop with the target in the source's
   place must still put it in the cabinet (episodes of the project's scene), or pass the environment's own success
   check in the demo's own model (imported demos).
4. Render the target in every camera (MuJoCo in the episode's model, ``pose6daug.swap.mjrender``; without one,
   ``pose6daug.swap.raycast``) and composite over the plate: the target shows where
   it is nearer than the plate (whose robot pixels keep their depth), so the robot stays on top where it is in front.

Steps 1-3 run before anything is rendered, on the episode without its frames: a swap they reject is written as its
verdict alone (``augment.json``, ``qc.json`` saying ``"pass": false`` and why, ``job.json``); one rejected by a check
of the render (``plate``, ``depth``) is written whole.

    python -m pose6daug.swap.augment --episode results/episodes/ep000 --poses results/poses/ep000 \
        --plates results/plates/ep000 --target results/objects/jar_3 --seed 0 --params '{...}' \
        --out results/augmented/ep000/jar_3/0
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from pose6daug.core import cli
from pose6daug.core.contract import LABEL_OBJECT, CameraFrames, load_frames
from pose6daug.core.geometry import pixel_box, transform_points
from pose6daug.core.io_utils import atomic, folder_fingerprint, read_json, write_job, write_json
from pose6daug.core.settings import SwapParams
from pose6daug.swap import fingers
from pose6daug.swap.composite import composite, lost_to_plate
from pose6daug.swap.grasp import rejected_by
from pose6daug.swap.mjrender import MODEL_FILE, ModelRenderer, has_model, render_composite_mujoco, render_simulator
from pose6daug.swap.physics import physics_check
from pose6daug.swap.plan import grasp_checks, load_plates, plan_target
from pose6daug.swap.pose_files import load_summary
from pose6daug.swap.raycast import Lighting, MeshRenderer
from pose6daug.swap.writer import augmented_meta, write_augmented_files

log = logging.getLogger("pose6daug.swap.augment")


def input_fingerprints(ep_dir, poses_dir, plates_dir, target_dir) -> dict:
    """What an augmented episode is made from, by content (``folder_fingerprint``): a folder kept on resume must
    have been made from inputs with these fingerprints."""
    folders = {"episode": ep_dir, "poses": poses_dir, "plates": plates_dir, "target": target_dir}
    return {k: folder_fingerprint(v) for k, v in folders.items()}


def render_composite(renderer, K, T_cam_world, T_world_tgt, corners, plate: dict):
    """The target rendered into one camera and composited over its plate, frame by frame.  Rays are cast only
    inside the target's projected bounding box (a shifted principal point renders that crop); outside it the
    plate shows, as the whole-image composite would give.  The plate's arrays are overwritten.

    Returns the frames and, per frame ``(T,)``, the target's interior pixels (its mask eroded by one pixel, so
    that its silhouette's ties with the plate do not count) and how many of them the plate hides where the source
    object was seen (``plate["source_object"] (T, H, W)``; :func:`lost_to_plate`)."""
    rgb = plate["rgb"].astype(np.uint8, copy=False)
    depth = plate["depth"].astype(np.float32, copy=False)
    seg = plate["seg"].astype(np.uint8, copy=False)
    src_obj = plate.get("source_object")
    H, W = rgb.shape[1:3]
    interior, lost = np.zeros(len(rgb), np.int64), np.zeros(len(rgb), np.int64)
    for t in range(len(rgb)):
        T_cam_obj = T_cam_world[t] @ T_world_tgt[t]
        box = pixel_box(K, T_cam_obj, corners, H, W)
        if box is None:
            continue
        v0, v1, u0, u1 = box
        K_box = K.copy()
        K_box[:2, 2] -= (u0, v0)
        r_rgb, r_depth, r_mask = renderer.render(K_box, T_cam_world[t], T_world_tgt[t], v1 - v0, u1 - u0)
        crop = (slice(v0, v1), slice(u0, u1))
        if src_obj is not None:
            interior[t], lost[t] = lost_to_plate(r_mask, seg[t][crop], src_obj[t][crop], r_depth < depth[t][crop])
        rgb[t][crop], depth[t][crop], seg[t][crop] = composite(
            rgb[t][crop], depth[t][crop], seg[t][crop], r_rgb, r_depth, r_mask
        )
    return CameraFrames(rgb, depth, seg), interior, lost


def plate_loss(interior: np.ndarray, lost_px: np.ndarray, params: SwapParams) -> dict:
    """One view's loss of the target to the plate, per frame (``interior``, ``lost_px``: :func:`lost_to_plate`'s
    counts): its frame furthest past the bound, which is a share of the target's interior pixels
    (``max_target_lost_to_plate``) and at least ``min_lost_to_plate_px`` pixels (a share of an object of 20 pixels
    is a pixel or two, its boundary's noise), and by how many pixels (``past_bound_px``, > 0: rejected)."""
    share = lost_px / np.maximum(interior, 1)
    past = lost_px - np.maximum(params.min_lost_to_plate_px, params.max_target_lost_to_plate * interior)
    k = int(past.argmax())
    return {"max_share": float(share.max()), "frame_of_max": int(share.argmax()), "pixels": int(lost_px.sum()),
            "frame": k, "lost_px": int(lost_px[k]), "interior_px": int(interior[k]),
            "past_bound_px": float(past[k])}  # fmt: skip


def label_qc(plates_dir, min_agreement: float, max_moving_px: int) -> dict:
    """The source object's labels against its projection, per frame, as the plates stage measured them
    (``plates.json: labels``): the worst view and frame of their agreement within a pixel, and a reason when it is
    below ``min_agreement`` (labels that miss the object leave it in the plate, beside the target); and a reason
    when a static view has more than ``max_moving_px`` pixels labelled scene that move (``plates.json:
    scene_motion``: the robot labelled fixture; the plates then take it for the scene)."""
    info = read_json(Path(plates_dir) / "plates.json")
    per_view = info.get("labels") or {}
    key = "min_agreement" if all("min_agreement" in v for v in per_view.values()) else "min_iou"
    out = {"min_agreement": None, "view": None, "frame": None, "bound": min_agreement, "measure": key,
           "moving_scene_px": {}, "reasons": []}  # fmt: skip
    if per_view:
        view = min(per_view, key=lambda c: per_view[c][key])
        frame = per_view[view]["frame_of_min_agreement" if key == "min_agreement" else "frame_of_min"]
        out.update(min_agreement=per_view[view][key], view=view, frame=frame)
        if out["min_agreement"] < min_agreement:
            out["reasons"].append(
                f"labels: the source object's labels match its projection with agreement {out['min_agreement']:.2f} "
                f"(within a pixel) in view {view!r} at frame {frame} (bound {min_agreement:g})"
            )
    motion = {c: m for c, m in (info.get("scene_motion") or {}).items() if m.get("moving_pixels")}
    out["moving_scene_px"] = {c: m["moving_pixels"] for c, m in motion.items()}
    if motion and max(out["moving_scene_px"].values()) > max_moving_px:
        c = max(motion, key=lambda v: motion[v]["moving_pixels"])
        out["reasons"].append(
            f"labels: {motion[c]['moving_pixels']} pixels of static view {c!r} labelled background or fixture "
            f"change depth by up to {100 * motion[c]['max_change_m']:.0f} cm over the episode (bound "
            f"{max_moving_px} pixels): labelled fixture, yet they move: the robot?"
        )
    return out


def depth_invalid(depth: np.ndarray) -> int:
    """Pixels of a depth video that are not finite and positive."""
    return int((~(np.isfinite(depth) & (depth > 0))).sum())


def augment_episode(ep_dir, poses_dir, plates_dir, target_dir, seed: int, params: SwapParams, out_dir) -> dict:
    """One augmented episode.  The grasp checks and the physics check run first, on the episode without its frames:
    a swap they reject is written as its verdict alone (``augment.json``, ``qc.json``, ``job.json``), with nothing
    rendered, loaded or built beyond them."""
    import trimesh

    t0 = time.process_time()
    inputs = input_fingerprints(ep_dir, poses_dir, plates_dir, target_dir)
    # the episode's model, written by the plates stage, is rendered in; without one, the ray caster
    renderer = params.renderer if (Path(plates_dir) / MODEL_FILE).exists() else "raycast"
    if params.renderer == "simulator" and renderer != "simulator":
        raise ValueError(f"{plates_dir}: no {MODEL_FILE}; swap.renderer 'simulator' needs the episode's model")
    plan = plan_target(ep_dir, poses_dir, target_dir, seed, params, frames=False)
    ep, target, grasp, record = plan.ep, plan.target, plan.grasp, plan.record
    vertices, faces = plan.vertices, plan.faces
    T_world_tgt = plan.T_world_tgt  # the perturbation is baked into the target's vertices

    reasons, checks = grasp_checks(plan, params)
    reasons = list(reasons)  # the plan's cached checks stay as they are
    record.pop("reasons")
    # the episode's labels (the plates stage measured them): wrong ones reject before anything is rendered
    labels = label_qc(plates_dir, params.min_label_iou, params.max_moving_scene_px)
    reasons += labels["reasons"]
    pen, pen_src, gaps = checks["penetration"], checks["penetration_source"], checks["pad_gaps"]
    lowest0 = transform_points(T_world_tgt[0], vertices)[:, 2].min()
    # the episode's supports, or those the poses stage estimated from its depth
    supports = ep.meta.get("supports") or load_summary(poses_dir).get("supports", [])
    support0 = min((s["z"] for s in supports), key=lambda z: abs(z - lowest0), default=lowest0)
    tgt_tm = trimesh.Trimesh(vertices, faces, visual=plan.visual, process=False)
    physics = physics_check(ep_dir, ep, tgt_tm, target, T_world_tgt, params, reasons)
    if physics.get("reason"):
        reasons.append(physics["reason"])
    qc = {
        "pass": False,
        "reasons": reasons,
        "rejected_by": [],
        "grasp": {
            "onset": plan.onset,
            "release": plan.release,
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
        "pad_gap_m_at_onset": {"left": gaps[0], "right": gaps[1], "bound": params.max_pad_gap_m},
        "hand_penetration_m": checks["hand"],
        "fingers": {**record["fingers"], "contact": checks["finger_contact"]},
        "pose": record["pose"],
        "support_gap_m_at_t0": float(lowest0 - support0),
        "physics": physics,
        "source_labels": labels,
        "renderer": renderer,
    }
    augment = {
        "seed": seed,
        "target": target.id,
        "pose_source": record["pose"]["used"],
        "renderer": renderer,
        "params": asdict(params),
        "perturbation": record,
        "T_world_tgt_equals_T_world_obj_with_baked_mesh": True,
        "inputs": inputs,
    }
    files = None
    if not reasons:  # rendered only once nothing before rendering rejects it
        files = render_checked(ep, plan, tgt_tm, seed, supports, plates_dir, params, qc)
    qc["pass"], qc["rejected_by"] = not reasons, rejected_by(reasons)
    augment["cpu_seconds"] = time.process_time() - t0  # before writing; job.json's figure includes it
    with atomic(out_dir, folder=True) as tmp:
        if files is not None:
            write_augmented_files(tmp, *files, tgt_tm, preview=params.preview)
        write_json(tmp / "augment.json", augment)
        write_json(tmp / "qc.json", qc)
        job = write_job(tmp, "pose6daug", qc["pass"], t0, reasons)
    return {"qc": qc, "augment": augment, "job": job}


def render_checked(ep, plan, tgt_tm, seed: int, supports, plates_dir, params: SwapParams, qc: dict):
    """The target rendered into every view and composited over the plates, and the checks that need the render
    (``plate``, ``depth``): their measures go into ``qc``, their reasons into ``qc["reasons"]``.
    Returns what :func:`write_augmented_files` writes: ``(episode with its frames, meta, frames, trajectory)``."""
    from pose6daug.core.runtime import configure_gl
    from pose6daug.sim import jit

    configure_gl()  # before anything imports mujoco, which the MuJoCo renderer draws with
    # nothing of the swap compiles numba code once it renders: the physics check, which does, runs before the first
    # render of its process (this episode's, or of a batch's first episode that renders: all of one source alike)
    jit.mark_jit_warm()
    reasons, T_world_tgt, vertices = qc["reasons"], plan.T_world_tgt, plan.vertices
    ep = dataclasses.replace(ep, frames=load_frames(ep.dir, ep.meta, ep.n_frames))
    plates = load_plates(plates_dir, ep)
    model_xml, renderer = Path(plates_dir) / MODEL_FILE, qc["renderer"]
    frames, lost, counts = {}, {}, {}
    offsets = plan.fingers["offsets"] if plan.fingers is not None else None
    traj = ep.trajectory.copy()
    gripper = ep.gripper
    if renderer in ("mujoco", "simulator"):
        mr = ModelRenderer(ep, model_xml.read_text(), tgt_tm, shadows=params.shadows)
        try:
            if renderer == "mujoco":
                frames, counts, repainted = render_composite_mujoco(mr, T_world_tgt, plates, ep, offsets)
                if offsets is not None:
                    qc["fingers"]["robot_repainted_px"] = {c: int(v.sum()) for c, v in repainted.items()}
            else:  # nothing is composited: the plate plays no part
                frames = render_simulator(mr, T_world_tgt, ep, offsets)
                counts = {c: (np.ones(ep.n_frames, np.int64), np.zeros(ep.n_frames, np.int64)) for c in ep.cameras}
            states = ep.vectors("sim_state")
            if offsets is not None:  # the state the frames show: the finger joints and the opening retargeted
                states = fingers.retargeted_states(mr, states, offsets)
                traj["sim_state"] = list(states)
                traj["gripper_opening_m"] = plan.fingers["opening_m"]
                if gripper is not None:
                    gripper = {**gripper, "pads_world": plan.fingers["pads_world"].astype(np.float32)}
            replayed = qc["physics"].get("finger_qpos")
            if replayed is not None and has_model(ep) and ep.meta.get("scene"):
                qc["fingers"]["replay_error_mm"] = fingers.replay_error(
                    mr.finger_joints.qpos_adr, states, np.asarray(replayed), plan.onset, plan.release
                )
        finally:
            mr.close()
    elif offsets is not None:
        raise ValueError(f"{ep.dir}: retargeted fingers need the episode's model to render the robot in")
    else:
        # the lights of the episode's own model where its import recorded them (meta.json: lighting), else the default
        lighting = ep.meta.get("lighting")
        caster = MeshRenderer(tgt_tm, Lighting(**lighting) if lighting else None)
        corners = np.array(np.meshgrid(*zip(vertices.min(0), vertices.max(0), strict=False))).reshape(3, -1).T
        for c in ep.cameras:
            plates[c]["source_object"] = ep.frames[c].seg == LABEL_OBJECT
            frames[c], *counts[c] = render_composite(
                caster, ep.K[c], ep.T_cam_world[c], T_world_tgt, corners, plates[c]
            )
    for c in ep.cameras:
        lost[c] = plate_loss(*counts[c], params)
    worst = max(lost, key=lambda c: lost[c]["past_bound_px"])
    if lost[worst]["past_bound_px"] > 0:
        w = lost[worst]
        reasons.append(
            f"plate: {w['lost_px']} of the target's {w['interior_px']} interior pixels "
            f"({100 * w['lost_px'] / max(w['interior_px'], 1):.1f}%) in view {worst!r} at frame {w['frame']} are "
            f"hidden by the plate where the source object was (bound {100 * params.max_target_lost_to_plate:g}% "
            f"and at least {params.min_lost_to_plate_px} pixels)"
        )
    invalid = {c: depth_invalid(frames[c].depth_m) for c in ep.cameras}
    if any(invalid.values()):
        reasons.append(f"depth: pixels of invalid depth (not finite and > 0) in the written frames: {invalid}")
    qc.update(target_lost_to_plate=lost, depth_invalid_pixels=invalid)

    traj["T_world_obj"] = list(T_world_tgt)
    meta = augmented_meta(ep, plan.target, vertices, seed, "pose6daug")
    if offsets is not None:
        meta["sim_state_describes"] = "the source episode (with the source object), its finger joints retargeted"
        meta["fingers"] = {
            "mode": "retarget",
            "actions": "unchanged: the recorded gripper command (open, close) does not depend on the object's "
            "width; observation.state's gripper opening and the finger joints follow the retargeted fingers",
        }
    if supports:
        meta["supports"] = supports
    return dataclasses.replace(ep, gripper=gripper), meta, frames, traj


def augment_batch(
    ep_dir, poses_dir, plates_dir, objects_root, jobs, params: SwapParams, out_root, manifest
) -> dict:
    """Several augmented episodes of one source episode in one job (``swap.per_job`` > 1): ``jobs`` lists
    ``(target, seed)``; each episode goes to ``out_root/{target}/{seed}`` as the single-episode job writes it. A folder
    already there from an earlier, interrupted run with the same settings, made from the same inputs (episode,
    poses, plates and target, by content: ``input_fingerprints``), is kept, not recomputed. The manifest (written
    last, atomically) lists every folder and whether it passed."""

    rows = []
    same = json.loads(json.dumps(asdict(params)))
    for target, seed in jobs:
        out = Path(out_root) / str(target) / str(seed)
        done = out / "augment.json"
        inputs = input_fingerprints(ep_dir, poses_dir, plates_dir, Path(objects_root) / target)
        kept = read_json(done) if done.exists() and (out / "qc.json").exists() else {}
        if kept.get("params") == same and kept.get("inputs") == inputs:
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
    ap.add_argument("--out-root", help="the folder of the episode's augmented episodes (batch)")
    ap.add_argument("--manifest", help="the batch's manifest (batch)")
    ap.add_argument("--params", default="{}", help="swap parameters as JSON (config section swap)")
    args = ap.parse_args(argv)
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
    sys.exit(cli.run(main))
