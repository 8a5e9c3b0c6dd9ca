"""Object 6D pose trajectories of a source episode (rule ``poses``, DESIGN.md section 4.1).

Two trajectories of ``T_world_obj (T, 4, 4)``:

* ``sim``: the simulator's truth, as recorded;
* ``kinematic``: rigid coupling, which needs no simulator: the grasp interval comes from the gripper state, the
  object is static before the grasp, where it sits when the gripper is told to close, follows
  ``T_world_eef(t) @ T_eef_obj`` while grasped (with ``T_eef_obj`` taken at grasp onset), and rests after release
  where it was let go, re-seated on the support below it: the episode's support surfaces, and whatever the object
  came to rest on in the recorded pose (``rest_support``: another object, a moving body), so that an object
  stacked on a cube is not seated through it onto the table.

The per-frame error of the kinematic trajectory against the truth is reported in millimetres and degrees.

The poses stage also stores the gripper's finger-pad points per frame and the finger-closing axis, as the episode
records them (or the Panda default about ``T_world_eef``), so that the swap needs no simulator.  It reads nothing
but the episode: it assumes no scene.

    python -m pose6daug.swap.poses --episode results/episodes/ep000 --out results/poses/ep000
"""

from __future__ import annotations

import argparse
import logging
import sys
import time

import numpy as np

from pose6daug.core import cli
from pose6daug.core.contract import GRIPPER_FILE, load_episode
from pose6daug.core.geometry import T_obj_canon_at_rest, inv_T, rotation_angle_deg, transform_points
from pose6daug.sim.gripper import default_hand, default_pads, grasp_interval
from pose6daug.swap.pose_files import write_poses
from pose6daug.swap.support import episode_supports

log = logging.getLogger("pose6daug.swap.poses")


def seat_on_support(
    T_world_obj: np.ndarray, vertices_obj: np.ndarray, supports: list[dict], level_below_deg: float = 15.0
) -> np.ndarray:
    """Where a released object comes to rest: levelled (if it was held within ``level_below_deg`` of upright, it
    lands on its base, keeping its heading) and moved vertically so that its lowest point rests on the highest
    support below it.

    ``supports``: axis-aligned rectangles ``{"x": [lo, hi], "y": [lo, hi], "z": height}`` in the world.
    """
    T_world_obj = T_world_obj.copy()
    R = T_world_obj[:3, :3]
    if np.rad2deg(np.arccos(np.clip(R[2, 2], -1.0, 1.0))) < level_below_deg:
        base = T_world_obj[:3, 3].copy()  # the canonical origin: the centre of the base
        heading = np.arctan2(R[1, 0], R[0, 0])
        c, s = np.cos(heading), np.sin(heading)
        T_world_obj[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
        T_world_obj[:3, 3] = base
    p = transform_points(T_world_obj, vertices_obj)
    lowest = p[:, 2].min()
    cx, cy = p[:, 0].mean(), p[:, 1].mean()
    under = [
        s["z"]
        for s in supports
        if s["x"][0] <= cx <= s["x"][1] and s["y"][0] <= cy <= s["y"][1] and s["z"] <= lowest + 0.02
    ]
    if not under:
        return T_world_obj
    T = T_world_obj.copy()
    T[2, 3] += max(under) - lowest
    return T


def rest_support(T_world_obj_end: np.ndarray, vertices_obj: np.ndarray, margin_m: float = 0.01) -> dict:
    """The surface the object rests on at the end of the recording (``T_world_obj_end``: the recorded pose at the
    last frame), whatever it is (a fixture, another object, a moving body): a support at the height of the object's
    lowest point, under its footprint (``margin_m`` around it)."""
    p = transform_points(T_world_obj_end, vertices_obj)
    lo, hi = p[:, :2].min(0) - margin_m, p[:, :2].max(0) + margin_m
    return {
        "name": "recorded_rest",
        "x": [float(lo[0]), float(hi[0])],
        "y": [float(lo[1]), float(hi[1])],
        "z": float(p[:, 2].min()),
    }


def kinematic_trajectory(
    T_world_eef: np.ndarray,
    T_world_obj0: np.ndarray,
    onset: int,
    release: int,
    vertices_obj: np.ndarray | None = None,
    supports: list[dict] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Rigid-coupling trajectory ``(T, 4, 4)`` and ``T_eef_obj (4, 4)`` from the hand trajectory and initial pose."""
    T = len(T_world_eef)
    T_eef_obj = inv_T(T_world_eef[onset]) @ T_world_obj0
    out = np.empty((T, 4, 4))
    out[:onset] = T_world_obj0
    out[onset:release] = T_world_eef[onset:release] @ T_eef_obj
    if release < T:
        rest = T_world_eef[release] @ T_eef_obj
        if vertices_obj is not None and supports:
            rest = seat_on_support(rest, vertices_obj, supports)
        out[release:] = rest
    return out, T_eef_obj


def pose_errors(T_est: np.ndarray, T_ref: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-frame translation error (mm) and rotation error (degrees) of ``T_est`` against ``T_ref``."""
    trans_mm = 1000.0 * np.linalg.norm(T_est[:, :3, 3] - T_ref[:, :3, 3], axis=1)
    return trans_mm, rotation_angle_deg(T_est[:, :3, :3], T_ref[:, :3, :3])


def compute_poses(ep) -> dict:
    """Both trajectories, the grasp interval and the errors of an episode (``pose6daug.core.contract.Episode``).

    The episode's mesh may have any origin: the kinematic trajectory is made in the mesh's canonical frame at rest
    (``T_obj_canon``, :func:`~pose6daug.core.geometry.T_obj_canon_at_rest`: base at the origin, z up at the first
    frame), where levelling and seating a released object are defined, and returned in the episode's object
    frame.  The supports are the episode's own, or estimated from its depth (needs its frames)."""
    import trimesh

    traj = ep.trajectory
    T_world_obj_sim = ep.matrices("T_world_obj")
    T_world_eef = ep.matrices("T_world_eef")
    onset, release = grasp_interval(traj["gripper_closed"].to_numpy(), traj["gripper_opening_m"].to_numpy())
    mesh = trimesh.load(ep.dir / "object_mesh.glb", force="mesh", process=False)
    vertices = np.asarray(mesh.vertices)
    # where the object sits when the gripper is told to close: settled (a recording may begin with it dropping
    # onto its support, robosuite's placements do) and not yet squeezed
    at_rest = int(np.argmax(traj["gripper_closed"].to_numpy().astype(bool)))
    T_obj_canon = T_obj_canon_at_rest(vertices, T_world_obj_sim[at_rest])
    canon = transform_points(inv_T(T_obj_canon), vertices)
    T_world_canon_sim = T_world_obj_sim @ T_obj_canon
    supports = ep.meta.get("supports")
    if not supports:
        # under the object where it starts, and where the hand lets it go (before it is seated: that needs these)
        rest, _ = kinematic_trajectory(T_world_eef, T_world_canon_sim[at_rest], onset, release)
        supports = episode_supports(ep, canon, rest, [at_rest, ep.n_frames - 1])
    # where the recorded object ends up resting (on another object, too) is a support for seating it
    seat_on = list(supports) + ([rest_support(T_world_canon_sim[-1], canon)] if release < ep.n_frames else [])
    T_world_canon_kin, T_eef_canon = kinematic_trajectory(
        T_world_eef, T_world_canon_sim[at_rest], onset, release, canon, seat_on
    )
    T_world_obj_kin = T_world_canon_kin @ inv_T(T_obj_canon)
    err_mm, err_deg = pose_errors(T_world_obj_kin, T_world_obj_sim)
    return {
        "T_world_obj_sim": T_world_obj_sim,
        "T_world_obj_kinematic": T_world_obj_kin,
        "T_eef_obj": T_eef_canon @ inv_T(T_obj_canon),
        "T_obj_canon": T_obj_canon,
        "grasp": np.array([onset, release]),
        "error_mm": err_mm,
        "error_deg": err_deg,
        "supports": supports,
    }


def gripper_geometry(ep) -> dict:
    """Finger-pad points per frame (world), the finger-closing axis and the hand's points (eef frame): the episode's
    own record (``gripper.npz``, made when the episode was made, in its own model; a record without the hand has
    no hand check), else the documented default, the Panda gripper's pads about the recorded ``T_world_eef`` at the
    recorded opening (:func:`default_pads`) and its hand (:func:`default_hand`).  No
    simulator: nothing is replayed here."""
    if ep.gripper is not None:
        g = ep.gripper
        hand = {"hand_eef": g["hand_eef"].astype(np.float32)} if "hand_eef" in g else {}
        return {
            "pads_world": g["pads_world"].astype(np.float32),
            "closing_axis_eef": g["closing_axis_eef"],
            **hand,
        }
    log.warning("%s: no %s; the Panda gripper about T_world_eef stands in for its gripper", ep.dir, GRIPPER_FILE)
    pads, axis = default_pads(ep.matrices("T_world_eef"), ep.trajectory["gripper_opening_m"].to_numpy())
    return {
        "pads_world": pads.astype(np.float32),
        "closing_axis_eef": axis,
        "hand_eef": default_hand().astype(np.float32),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episode", required=True, help="source episode folder")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    t0 = time.process_time()
    ep = load_episode(args.episode, frames=False)
    if not ep.meta.get("supports"):  # estimated from depth: the frames are needed
        ep = load_episode(args.episode)
    poses = compute_poses(ep) | gripper_geometry(ep)
    gripper = "recorded" if ep.gripper is not None else "default: the Panda gripper about T_world_eef"
    summary = write_poses(args.out, poses, ep.meta["episode"], time.process_time() - t0, gripper=gripper)
    log.info(
        "%s: grasp frames %d-%d, kinematic vs simulator: mean %.1f mm / %.2f deg, max %.1f mm / %.2f deg",
        args.episode,
        summary["grasp_onset"],
        summary["release"],
        summary["error_mm"]["mean"],
        summary["error_deg"]["mean"],
        summary["error_mm"]["max"],
        summary["error_deg"]["max"],
    )
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
