"""Everything the swap decides before rendering, from the episode, its poses and the target: shared with the per-view
2D editing baseline."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pose6daug.core.contract import load_episode
from pose6daug.core.geometry import T_obj_canon_at_rest, inv_T
from pose6daug.core.io_utils import load_npz
from pose6daug.core.settings import SwapParams
from pose6daug.objects import load_object
from pose6daug.objects.library import load_mesh_file
from pose6daug.sim.gripper import pad_gaps, pad_gaps_many
from pose6daug.swap import feasible, fingers
from pose6daug.swap.grasp import GraspGeometry, grasp_geometry, penetration_depths, plan_swap
from pose6daug.swap.perturb import draw_perturbation, perturbation_rng
from pose6daug.swap.pose_files import load_gripper, load_hand, load_optional, load_poses


@dataclass
class SwapPlan:
    """Everything the swap decides before rendering (shared with the per-view 2D editing baseline)."""

    ep: object  # pose6daug.core.contract.Episode
    target: object  # pose6daug.objects.ObjectInfo
    T_world_tgt: np.ndarray  # (T, 4, 4) pose of the baked target mesh: the source's canonical frame
    onset: int
    release: int
    grasp: GraspGeometry
    vertices: np.ndarray  # baked target mesh (perturbed and scaled)
    faces: np.ndarray
    visual: object  # the target's trimesh visual (texture), valid for ``vertices``
    record: dict
    src_mesh: object  # the source's mesh in its canonical frame (pose ``T_world_tgt``)
    pads_world: np.ndarray  # (T, P, 3) points on the finger pads
    checks: tuple | None = None  # grasp_checks' result, where the plan was drawn by them
    hand: tuple | None = None  # (points (F, M, 3) on the hand at the hand frames, those frames, source depth)
    fingers: dict | None = None  # retargeted fingers (pose6daug.swap.fingers.retarget); None: as recorded


@dataclass
class PairInputs:
    """What one (episode, target) pair's plans share, whatever the perturbation."""

    ep: object
    target: object
    T_world_obj: np.ndarray  # (T, 4, 4) the source's canonical frame
    onset: int
    release: int
    grasp: GraspGeometry
    tgt_vertices: np.ndarray  # the target's canonical mesh, unperturbed
    tgt_faces: np.ndarray
    visual: object
    src_mesh: object
    pads_world: np.ndarray
    pose: dict  # pose_check's record
    screened: tuple | None = None  # feasible_poses', once computed
    hand: tuple | None = None  # hand_inputs': the hand's points at the frames checked, those frames, source depth
    fingers_note: str | None = None  # why the fingers keep the recording's closure; None: they are retargeted
    _source_contact: np.ndarray | None = None
    _source_gaps: dict | None = None

    def source_contact(self) -> np.ndarray:
        """The recorded pads' contact offsets with the source object (:func:`pose6daug.swap.fingers.contact_offsets`):
        how deep they were in it, which retargeted pads keep in the target."""
        if self._source_contact is None:
            v, f = np.asarray(self.src_mesh.vertices), np.asarray(self.src_mesh.faces)
            self._source_contact = fingers.contact_offsets(self.pads_world, self.T_world_obj, v, f)
        return self._source_contact

    def source_gaps(self) -> dict:
        """Each recorded pad's distance to the source's surface (:func:`pose6daug.sim.gripper.pad_gaps_many`, the
        surface itself) at the frames the retargeted pads are checked at (:func:`pose6daug.swap.fingers.grasp_frames`)."""
        if self._source_gaps is None:
            v, f = np.asarray(self.src_mesh.vertices), np.asarray(self.src_mesh.faces)
            frames = fingers.grasp_frames(self.onset, self.release, len(self.T_world_obj))
            gaps = pad_gaps_many(self.pads_world[frames], self.T_world_obj[frames], v, f, hull=False)
            self._source_gaps = {int(t): tuple(g) for t, g in zip(frames, gaps, strict=True)}
        return self._source_gaps

    @property
    def retarget(self) -> bool:
        return self.fingers_note is None

    def source_penetration(self) -> np.ndarray:
        """The pads' depth inside the source object over the trajectory (every 30th of it): what the penetration
        bound is counted from."""
        frames = np.arange(len(self.T_world_obj))
        v, f = np.asarray(self.src_mesh.vertices), np.asarray(self.src_mesh.faces)
        return penetration_depths(self.pads_world, self.T_world_obj, v, f, frames[:: max(1, len(frames) // 30)])


def load_pair(ep_dir, poses_dir, target_dir, params: SwapParams, frames: bool = True) -> PairInputs:
    """Load a source episode, its poses and the target (no simulator: the gripper geometry comes from
    ``results/poses``; ``frames=False``: without the episode's images, for checks before rendering)."""
    ep = load_episode(ep_dir, frames=frames)
    target = load_object(target_dir)
    T_world_obj, (onset, release) = load_poses(poses_dir, params.pose_source)
    pose = pose_check(poses_dir, params)
    if pose["used"] != params.pose_source:
        T_world_obj, _ = load_poses(poses_dir, pose["used"])
    if len(T_world_obj) != ep.n_frames:
        raise ValueError(f"{poses_dir}/poses.npz: {len(T_world_obj)} poses for an episode of {ep.n_frames} frames")
    pads, closing_axis = load_gripper(poses_dir, ep.n_frames)
    src_mesh = load_mesh_file(Path(ep_dir) / "object_mesh.glb")
    # the source in its canonical frame at rest (base at the origin, z up), whatever its mesh's origin: the
    # target's canonical mesh takes the source's canonical pose
    T_obj_canon = load_optional(poses_dir, "T_obj_canon")  # the poses stage's; else from the first pose
    if T_obj_canon is None:
        T_obj_canon = T_obj_canon_at_rest(np.asarray(src_mesh.vertices), T_world_obj[0])
    src_mesh.apply_transform(inv_T(T_obj_canon))
    T_world_obj = T_world_obj @ T_obj_canon
    tgt_mesh = target.load_mesh()
    grasp = grasp_geometry(
        T_world_obj[onset],
        ep.matrices("T_world_eef")[onset],
        closing_axis,
        np.asarray(src_mesh.vertices),
        np.asarray(src_mesh.faces),
        ep.trajectory["gripper_opening_m"].iloc[onset],
        float(ep.trajectory["gripper_opening_m"].max()),
    )
    note = ("swap.fingers is 'recorded'" if params.fingers == "recorded"
            else "swap.renderer is 'raycast': the robot is not re-rendered" if params.renderer == "raycast"
            else fingers.unsupported(ep))  # fmt: skip
    pair = PairInputs(ep, target, T_world_obj, onset, release, grasp, np.asarray(tgt_mesh.vertices),
                      np.asarray(tgt_mesh.faces), tgt_mesh.visual, src_mesh, pads, pose, fingers_note=note)  # fmt: skip
    hand_eef = load_hand(poses_dir)
    if hand_eef is not None:
        pair.hand = hand_inputs(hand_eef, ep.matrices("T_world_eef"), T_world_obj, src_mesh, onset, release)
    return pair


def hand_frames(n_frames: int, onset: int, release: int) -> np.ndarray:
    """The frames the hand is checked at: 12 over its approach, the grasp's onset (while it holds the object the
    hand does not move against it, and at the onset it is nearest), and 6 after the release."""
    after = np.linspace(release, n_frames - 1, 6) if release < n_frames else []
    return np.unique(np.round(np.r_[np.linspace(0, onset, 13), after]).astype(int))


def hand_inputs(hand_eef, T_world_eef, T_world_obj, src_mesh, onset: int, release: int) -> tuple:
    """``(hand points (F, M, 3) in the world at the hand frames, the frames, the hand's depth inside the source)``:
    the depth inside a target is counted from the source's (the hand's geometry is a box about its mesh)."""
    frames = hand_frames(len(T_world_eef), onset, release)
    T = np.asarray(T_world_eef, float)[frames]
    points = np.einsum("fij,mj->fmi", T[:, :3, :3], hand_eef) + T[:, None, :3, 3]
    v, f = np.asarray(src_mesh.vertices), np.asarray(src_mesh.faces)
    src = penetration_depths(points, np.asarray(T_world_obj)[frames], v, f, np.arange(len(frames)))
    return points, frames, float(src.max())


def plan_pose(pair: PairInputs, params: SwapParams, pose: tuple[float, bool, float]) -> SwapPlan:
    """The plan of ``pair`` with the target perturbed by ``pose`` (``(yaw_rad, flip, shift_m)``)."""
    vertices, record = plan_swap(pair.tgt_vertices, pair.tgt_faces, pair.grasp, params, pose=pose,
                                 retarget=pair.retarget)  # fmt: skip
    if params.fingers == "retarget" and not pair.retarget:  # say why the fingers could not close on it
        record["reasons"] = [f"{r}; fingers not retargeted: {pair.fingers_note}" if r.startswith("width:") else r
                             for r in record["reasons"]]  # fmt: skip
    record["pose"] = pair.pose
    if pair.pose["reason"]:
        record["reasons"].append(pair.pose["reason"])
    plan = SwapPlan(pair.ep, pair.target, pair.T_world_obj, pair.onset, pair.release, pair.grasp, vertices,
                    pair.tgt_faces, pair.visual, record, pair.src_mesh, pair.pads_world, hand=pair.hand)  # fmt: skip
    record["fingers"] = {"mode": "retarget" if pair.retarget else "recorded", "note": pair.fingers_note}
    if pair.retarget and not record["reasons"]:
        traj = pair.ep.trajectory
        plan.fingers = fingers.retarget(pair.pads_world, traj["gripper_opening_m"].to_numpy(),
                                        traj["gripper_closed"].to_numpy(), pair.onset, pair.release,
                                        pair.T_world_obj, vertices, pair.tgt_faces, pair.source_contact())  # fmt: skip
        plan.pads_world = plan.fingers["pads_world"]
        plan.fingers["source_gaps"] = pair.source_gaps()
        plan.fingers["recorded_pads_world"] = pair.pads_world
        record["reasons"] += plan.fingers["reasons"]
        held = slice(pair.onset, pair.release)
        opening = plan.fingers["opening_m"]
        record["fingers"].update(
            opening_held_m=[float(opening[held].min()), float(opening[held].max())],
            recorded_opening_held_m=[float(traj["gripper_opening_m"].iloc[held].min()),
                                     float(traj["gripper_opening_m"].iloc[held].max())],
        )  # fmt: skip
    return plan


def feasible_poses(pair: PairInputs, params: SwapParams) -> tuple[feasible.PoseGrid, list[dict], np.ndarray]:
    """The pair's candidate poses, screened (:mod:`pose6daug.swap.feasible`), and the source's penetration."""
    grid = feasible.pose_grid(params, pair.grasp.approach_xy)
    pen_src = pair.source_penetration()
    return grid, feasible.screen(pair, params, grid, float(pen_src.max())), pen_src


def plan_target(ep_dir, poses_dir, target_dir, seed: int, params: SwapParams, frames: bool = True, pair=None):
    """The plan of the target for ``seed``: its perturbation drawn uniformly (``swap.perturbation: uniform``) or
    among the poses that pass the grasp checks (``feasible``, :mod:`pose6daug.swap.feasible`: the plan comes with
    its checks, ``plan.checks``).  ``record["draw"]`` says how it was drawn.  ``pair``: the loaded inputs
    (:func:`load_pair`), with their screened poses, to plan several seeds from."""
    pair = pair or load_pair(ep_dir, poses_dir, target_dir, params, frames=frames)
    rng = perturbation_rng(seed, pair.ep.meta["episode"], pair.target.id)
    if params.perturbation == "uniform":
        plan = plan_pose(pair, params, draw_perturbation(rng, params, pair.grasp.approach_xy))
        plan.record["draw"] = {"mode": "uniform"}
        return plan
    if pair.screened is None:
        pair.screened = feasible_poses(pair, params)
    grid, candidates, pen_src = pair.screened
    record = {"mode": "feasible", **feasible.summary(grid, candidates)}
    pool = [c for c in candidates if c["feasible"]]
    while pool:
        k, tries = feasible.draw(rng, params, grid, pool)
        for p, where in zip(tries, ("within the cell", "within a quarter of the cell", "centre"), strict=True):
            plan = plan_pose(pair, params, p)
            plan.checks = grasp_checks(plan, params, pen_src)
            if not plan.checks[0]:
                plan.record["draw"] = {**record, "drawn": where, "cell": pool[k]}
                return plan
        pool.pop(k)  # its centre fails the full checks: the screen's bound at the pads let it through
        record["failed_full_checks"] = record.get("failed_full_checks", 0) + 1
    # no pose passes: the uniform draw's plan, rejected with its own reasons
    plan = plan_pose(pair, params, draw_perturbation(rng, params, pair.grasp.approach_xy))
    plan.record["draw"] = {**record, "drawn": "uniform: no candidate pose passes the grasp checks"}
    plan.checks = grasp_checks(plan, params, pen_src)
    if plan.checks[0]:
        plan.checks[0].append(
            f"{plan.checks[0][0].split(':', 1)[0]}: no perturbation fits ({record['feasible']} of "
            f"{record['candidates']} candidate poses pass; rejected by {record['rejected_by']})"
        )
    return plan


def grasp_checks(plan: SwapPlan, params: SwapParams, pen_src=None) -> tuple[list[str], dict]:
    """The grasp's QC of a planned target, before any rendering: ``(reasons, measures)``.  The reasons are the
    plan's (height, width, pose) and: ``penetration``, the finger pads deeper inside the target than inside the
    source over the whole trajectory (descending around a too-wide target is caught as well as squeezing it), and
    ``pads``, either pad farther than ``max_pad_gap_m`` from the target at grasp onset (a target too narrow for
    the grasp), and ``hand``, the gripper's hand deeper inside the target than ``max_hand_penetration_m`` beyond
    its depth inside the source, at any of the frames checked (a target too tall for a grasp from above reaches into
    the palm; no check where the episode's gripper record has no hand)."""
    if plan.checks is not None:
        return plan.checks
    frames = np.arange(len(plan.T_world_tgt))
    pen = penetration_depths(plan.pads_world, plan.T_world_tgt, plan.vertices, plan.faces, frames)
    if pen_src is None:  # the recorded pads in the source
        src_v, src_f = np.asarray(plan.src_mesh.vertices), np.asarray(plan.src_mesh.faces)
        recorded = plan.pads_world if plan.fingers is None else plan.fingers["recorded_pads_world"]
        pen_src = penetration_depths(
            recorded, plan.T_world_tgt, src_v, src_f, frames[:: max(1, len(frames) // 30)]
        )
    gaps = pad_gaps(plan.pads_world[plan.onset], plan.T_world_tgt[plan.onset], plan.vertices, plan.faces)
    reasons = list(plan.record["reasons"])
    contact = None
    if plan.fingers is not None:
        # retargeted: each pad as near the target's surface as the recorded one was to the source's, over the grasp
        worst = (0.0, plan.onset, 0.0)
        frames_held = np.array(list(plan.fingers["source_gaps"]))
        held_gaps = pad_gaps_many(plan.pads_world[frames_held], plan.T_world_tgt[frames_held], plan.vertices,
                                  plan.faces, hull=False)  # fmt: skip
        for t, gaps_t in zip(frames_held, held_gaps, strict=True):
            src_gaps = plan.fingers["source_gaps"][int(t)]
            k = int(np.argmax(np.subtract(gaps_t, src_gaps)))
            if gaps_t[k] - src_gaps[k] > worst[0]:
                worst = (float(gaps_t[k] - src_gaps[k]), int(t), float(gaps_t[k]))
        contact = {"max_excess_gap_m": float(worst[0]), "frame": int(worst[1]), "gap_m": float(worst[2]),
                   "bound": params.max_finger_gap_m, "frames": len(plan.fingers["source_gaps"])}  # fmt: skip
        if worst[0] > params.max_finger_gap_m:
            reasons.append(
                f"pads: retargeted, a finger pad is {worst[2] * 1000:.1f} mm from the target's surface at frame "
                f"{worst[1]}, {worst[0] * 1000:.1f} mm farther than the recorded pad from the source's (bound "
                f"{params.max_finger_gap_m * 1000:g} mm): the target's hull touches it, its surface does not"
            )
    hand = None
    if plan.hand is not None:
        points, hframes, hand_src = plan.hand
        depth = penetration_depths(
            points, plan.T_world_tgt[hframes], plan.vertices, plan.faces, np.arange(len(hframes))
        )
        k = int(depth.argmax())
        hand = {"max": float(depth[k]), "frame_of_max": int(hframes[k]), "source_max": hand_src,
                "bound": params.max_hand_penetration_m}  # fmt: skip
        if hand["max"] > params.max_hand_penetration_m + hand_src:
            reasons.append(
                f"hand: the gripper's hand is {hand['max'] * 1000:.1f} mm inside the target at frame "
                f"{hand['frame_of_max']} (source object: {hand_src * 1000:.1f} mm, bound "
                f"+{params.max_hand_penetration_m * 1000:g} mm): the target reaches into the hand"
            )
    if pen.max() > params.max_penetration_m + pen_src.max():
        reasons.append(
            f"penetration: finger pads {pen.max() * 1000:.1f} mm inside the target (source object: "
            f"{pen_src.max() * 1000:.1f} mm)"
        )
    if max(gaps) > params.max_pad_gap_m:
        reasons.append(
            f"pads: at grasp onset (frame {plan.onset}) the finger pads are {gaps[0] * 1000:.1f} and "
            f"{gaps[1] * 1000:.1f} mm from the target (bound {params.max_pad_gap_m * 1000:g} mm)"
        )
    return reasons, {"penetration": pen, "penetration_source": pen_src, "pad_gaps": gaps, "hand": hand,
                     "finger_contact": contact}  # fmt: skip


def pose_check(poses_dir, params: SwapParams) -> dict:
    """The kinematic trajectory against the recorded (simulated) one: its largest error (mm) over the episode, the
    bound (``max_pose_error_mm``), the source used and why.  Beyond the bound the kinematic pose is wrong (an object
    let go onto something else, a wrong object body): the swap follows the recorded pose instead
    (``on_pose_error: sim``) or is rejected with the reason (``reject``)."""
    error_mm = load_optional(poses_dir, "error_mm")
    err = float(error_mm.max()) if error_mm is not None else 0.0
    frame = int(error_mm.argmax()) if error_mm is not None else 0
    out = {"max_error_mm": err, "frame_of_max": frame, "bound_mm": params.max_pose_error_mm,
           "used": params.pose_source, "reason": None}  # fmt: skip
    if params.pose_source != "kinematic" or err <= params.max_pose_error_mm:
        return out
    what = f"the kinematic pose is {err:.0f} mm from the recorded one at frame {frame} (bound {params.max_pose_error_mm:g} mm)"
    if params.on_pose_error == "sim":
        out["used"] = "sim"
        out["note"] = what + "; the recorded pose is used"
    else:
        out["reason"] = "pose: " + what
    return out


def load_plates(plates_dir, ep) -> dict:
    plates = {}
    for c in ep.cameras:
        path = Path(plates_dir) / f"{c}.npz"
        if not path.exists():
            raise FileNotFoundError(f"{path}: no plate for camera {c!r}")
        plates[c] = load_npz(path, ("rgb", "depth", "seg", "hole"))
        H, W = ep.meta["image_size"]
        if plates[c]["rgb"].shape != (ep.n_frames, H, W, 3):
            raise ValueError(
                f"{path}: rgb of shape {plates[c]['rgb'].shape}; the episode has {ep.n_frames} frames of {H}x{W}"
            )
    return plates
