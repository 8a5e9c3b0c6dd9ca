"""Fingers that close on the target (``swap.fingers: retarget``): a target wider or narrower than the gap the
recorded fingers closed to, but within the gripper's stroke, is grasped at its own width.

The arm keeps its recorded states; each finger slides along the closing axis, as a parallel-jaw gripper's do:

- while the object is held (grasp onset to release), each pad is moved along the closing axis until it is as deep
  in the target's convex hull (what MuJoCo collides a mesh with) as the recorded pad was in the source's (MuJoCo's
  soft contacts let a closed pad a few millimetres in), at each frame: the source itself gets its recorded fingers;
- outside the grasp, a pad is only moved out of the target where the recorded one would be deeper inside it than
  in the source;
- a narrower target needs the fingers to close further than recorded: the extra closure is spread over the frames
  from the close command to the onset, and undone over as many frames after the release, so that the fingers move
  smoothly and the grasp's timing is the recording's.

The new gap may not exceed the widest the fingers opened in the recording (the gripper's stroke is at least that).
What the recording's actions command of the gripper (close, open) does not depend on the object's width, so the
actions are unchanged; ``observation.state``'s gripper opening and the simulator states' finger joints are
rewritten (:mod:`pose6daug.swap.augment`).  Rendering re-draws the robot in the episode's model wherever its pixels
change (:func:`pose6daug.swap.mjrender.render_composite_mujoco`), so this needs the episode's model and states, and
a gripper whose pads each slide on one joint (robosuite's Panda gripper, :data:`PAD_SUFFIXES`).  An episode without
them (a real rig's folder) keeps its recorded fingers and today's width check, with the reason recorded.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

# robosuite's Panda gripper: each pad (left, right) is a box in a body below one finger's slide joint
PAD_SUFFIXES = ("finger1_pad_collision", "finger2_pad_collision")
OPENING_TOLERANCE_M = 1e-3
_ROUND_M = 1e-4  # pad positions (object frame) that round alike share their contact
MIN_OFFSET_M = 2e-4  # a pad moved less than this keeps its recorded place (a tenth of a pixel where the wrist
# camera sees it at 128 px): the source itself, re-meshed, keeps its recorded fingers  # the new gap may exceed the widest recorded by this much (the record's rounding)


def unsupported(ep) -> str | None:
    """Why ``ep`` cannot have its fingers retargeted (None when it can): it needs recorded simulator states, a
    model (the project's scene, or an import's ``source_model.xml``) and slide-jointed pads in it."""
    if "sim_state" not in ep.trajectory.columns:
        return "the episode records no simulator states (a rig's folder): its fingers stay as recorded"
    model = Path(ep.dir) / "source_model.xml"
    if model.exists():
        if pad_geom_names(ET.parse(model).getroot()) is None:
            return (f"{model}: no finger-pad geoms named '*{PAD_SUFFIXES[0]}' and '*{PAD_SUFFIXES[1]}' below a "
                    "slide joint each (retargeting moves parallel-jaw fingers): its fingers stay as recorded")  # fmt: skip
        return None
    if not ep.meta.get("scene"):
        return "the episode has no model to re-render its robot in: its fingers stay as recorded"
    return None


def pad_geom_names(root) -> tuple[str, str] | None:
    """The left and right pad geoms of a model's XML (``root``), each in a body whose own or an ancestor's first
    joint is a slide joint; None when the model has no such pair."""
    parent = {child: body for body in root.iter("body") for child in body}
    names = []
    for suffix in PAD_SUFFIXES:
        found = None
        for geom in root.iter("geom"):
            if (geom.get("name") or "").endswith(suffix):
                body = parent.get(geom)
                while body is not None and body.find("joint") is None:
                    body = parent.get(body)
                if body is not None and body.find("joint").get("type") == "slide":
                    found = geom.get("name")
                    break
        if found is None:
            return None
        names.append(found)
    return names[0], names[1]


def closing_axes(pads_world: np.ndarray) -> np.ndarray:
    """``(T, 3)`` unit directions from the right pad's centre to the left one's (the left pad opens along it)."""
    half = pads_world.shape[1] // 2
    a = pads_world[:, :half].mean(1) - pads_world[:, half:].mean(1)
    return a / np.maximum(np.linalg.norm(a, axis=1, keepdims=True), 1e-9)


def contact_offsets(pads_world, T_world_tgt, vertices, faces, reach_m: float = 0.1) -> np.ndarray:
    """``(T, 2)``: per frame, how far (m) the left and the right pad must move outward along the closing axis to
    just touch the target's convex hull (at ``T_world_tgt``): positive when the pad is inside it (it must open),
    negative when it could close by that much before touching, ``-inf`` when closing would never touch it.

    A point ``p + s u`` is inside the hull ``n . x + d <= 0`` for ``s`` in an interval (one bound per facet facing
    ``u`` or away from it); the left pad, on the ``+u`` side, touches from outside at the largest upper bound of its
    points (those not beyond the hull's far side), the right pad at the smallest lower bound.  Frames where both
    pads are farther than ``reach_m`` from the hull's bounding box get ``-inf``: no finger moves that far."""
    from scipy.spatial import ConvexHull

    v = np.asarray(vertices, float)
    eq = ConvexHull(v[np.unique(faces)]).equations
    n, d = eq[:, :3], eq[:, 3]
    T = np.asarray(T_world_tgt, float)
    pads = np.asarray(pads_world, float)
    u = np.einsum("tji,tj->ti", T[:, :3, :3], closing_axes(pads))  # in the target's frame
    p = np.einsum("tji,tpj->tpi", T[:, :3, :3], pads - T[:, None, :3, 3])
    half = p.shape[1] // 2
    # a pad first touches with its leading face: the left pad's points least far along u, the right's farthest
    along = np.einsum("tpi,ti->tp", p, u)
    lead = np.concatenate([np.argsort(along[:, :half], 1)[:, : max(1, half // 4)],
                           half + np.argsort(-along[:, half:], 1)[:, : max(1, half // 4)]], 1)  # fmt: skip
    p = np.take_along_axis(p, lead[..., None], 1)
    half = p.shape[1] // 2
    out = np.full((len(p), 2), -np.inf)
    lo_box, hi_box = v.min(0) - reach_m, v.max(0) + reach_m
    near = np.all((p >= lo_box) & (p <= hi_box), axis=2).any(1)
    done: dict = {}  # the carry is a few distinct pad positions in the object's frame: each solved once
    for t in np.flatnonzero(near):
        key = np.round(np.r_[p[t].ravel(), u[t] * 0.1] / _ROUND_M).astype(np.int64).tobytes()
        if key in done:
            out[t] = out[done[key]]
            continue
        done[key] = t
        nu = n @ u[t]  # (F,)
        g = p[t] @ n.T + d  # (P, F): <= 0 inside facet f
        with np.errstate(divide="ignore", invalid="ignore"):
            s = -g / nu
        hi = np.where(nu > 1e-12, s, np.inf).min(1)
        lo = np.where(nu < -1e-12, s, -np.inf).max(1)
        parallel_out = ((np.abs(nu) <= 1e-12) & (g > 0)).any(1)
        hits = (lo <= hi) & ~parallel_out
        # a pad's point beyond the hull on the pad's own side, or inside it; one on the far side is left out (the
        # pad closes away from it)
        left, right = (hits & (lo <= 0))[:half], (hits & (hi >= 0))[half:]
        if left.any():
            out[t, 0] = hi[:half][left].max()
        if right.any():
            out[t, 1] = -lo[half:][right].min()
    return out


def retarget(pads_world, opening_m, closed, onset: int, release: int, T_world_tgt, vertices, faces,
             source_delta) -> dict:  # fmt: skip
    """The fingers' new trajectory for the target mesh ``vertices, faces`` at ``T_world_tgt``: ``offsets (T, 2)``
    (m, outward along the closing axis, left then right), the new ``pads_world`` and ``opening_m (T,)``, and the
    ``reasons`` it cannot be done (the gripper would have to open wider than recorded, or a pad would close past
    the target).  ``source_delta (T, 2)``: :func:`contact_offsets` of the recorded pads and the source object."""
    pads = np.asarray(pads_world, float)
    opening = np.asarray(opening_m, float)
    n = len(pads)
    src = np.asarray(source_delta, float)
    # as deep in the target as the recorded pad was in the source (no deeper than that outside the grasp)
    depth = np.where(np.isfinite(src), src, 0.0)
    held = np.arange(onset, min(release, n))
    free = np.ones(n, bool)
    free[held] = False
    depth[free] = np.maximum(depth[free], 0.0)
    delta = contact_offsets(pads, T_world_tgt, vertices, faces) - depth
    offsets = np.zeros((n, 2))
    reasons = []
    missed = [k for k in range(2) if not np.isfinite(delta[held, k]).all()]
    if missed:
        side = " and ".join(("left", "right")[k] for k in missed)
        frame = int(held[~np.isfinite(delta[held, missed[0]])][0])
        reasons.append(f"pads: retargeted, the {side} finger pad would close past the target at frame {frame} "
                       "(it is not between the pads there)")  # fmt: skip
        return {"offsets": offsets, "pads_world": pads, "opening_m": opening, "reasons": reasons, "delta": delta}
    offsets[held] = delta[held]
    # a narrower target: the extra closure spread over the closing frames, undone over as many after the release
    closing = np.flatnonzero(np.asarray(closed, bool)[: onset + 1])
    start = int(closing[0]) if len(closing) else onset
    ramp = onset - start + 1
    if len(held):
        extra_in, extra_out = np.minimum(delta[onset], 0.0), np.minimum(delta[held[-1]], 0.0)
        for k, t in enumerate(range(start, onset)):
            offsets[t] = extra_in * (k + 1) / ramp
        for k, t in enumerate(range(held[-1] + 1, min(n, held[-1] + 1 + ramp))):
            offsets[t] = extra_out * (1 - (k + 1) / (ramp + 1))
    offsets[free] = np.maximum(offsets[free], delta[free])
    # no wider than the fingers open: where a free pad would need more (the arm's path through the target), it
    # stays inside, and the penetration check says so
    widest = float(opening.max())
    room = np.maximum(widest - opening - np.minimum(offsets, 0).sum(1), 0.0)
    wanted = np.maximum(offsets, 0).sum(1)
    cut = free & (wanted > room)
    offsets[cut] = np.where(offsets[cut] > 0, offsets[cut] * (room[cut] / wanted[cut])[:, None], offsets[cut])
    new_opening = opening + offsets.sum(1)
    k = int(held[new_opening[held].argmax()]) if len(held) else 0
    if len(held) and new_opening[k] > widest + OPENING_TOLERANCE_M:
        reasons.append(
            f"width: retargeted, the fingers would open to {new_opening[k] * 100:.1f} cm at frame {k} to hold the "
            f"target, wider than the {widest * 100:.1f} cm they open to in the recording"
        )
    if new_opening.min() < 0:
        k = int(new_opening.argmin())
        reasons.append(f"pads: retargeted, the finger pads would pass each other at frame {k} (the target is "
                       "narrower than the pads can close on)")  # fmt: skip
    offsets[np.abs(offsets) < MIN_OFFSET_M] = 0.0
    new_opening = opening + offsets.sum(1)
    return {"offsets": offsets, "pads_world": move_pads(pads, offsets), "opening_m": new_opening, "reasons": reasons,
            "delta": delta}  # fmt: skip


def move_pads(pads_world: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """``pads_world (T, P, 3)`` (left pad's points first) with each pad moved outward along the closing axis by
    ``offsets (T, 2)``."""
    pads = np.asarray(pads_world, float)
    u, half = closing_axes(pads), pads.shape[1] // 2
    moved = pads.copy()
    moved[:, :half] += offsets[:, :1, None] * u[:, None]
    moved[:, half:] -= offsets[:, 1:, None] * u[:, None]
    return moved


def contact_excess(pads_world, T_world_tgt, vertices, faces, source_delta, source_gaps) -> float:
    """The most (m) that a retargeted pad is farther from the target's surface than the recorded one was from the
    source's, at the frames given (``pads_world (F, P, 3)``, ``T_world_tgt (F, 4, 4)``, the source's
    :func:`contact_offsets` and pad gaps ``(F, 2)`` there): the check of :func:`pose6daug.swap.plan.grasp_checks`
    at those frames, for the feasible screen."""
    from pose6daug.sim.gripper import pad_gaps_many

    pads = np.asarray(pads_world, float)
    delta = contact_offsets(pads, T_world_tgt, vertices, faces) - np.where(
        np.isfinite(source_delta), source_delta, 0
    )
    if not np.isfinite(delta).all():
        return float("inf")
    moved = move_pads(pads, delta)
    return float((pad_gaps_many(moved, T_world_tgt, vertices, faces, hull=False) - np.asarray(source_gaps)).max())


def grasp_frames(onset: int, release: int, n_frames: int, most: int = 24) -> np.ndarray:
    """At most ``most`` frames spread over the grasp (onset to release), the first and last included: where the
    retargeted pads' contact is checked."""
    end = min(release, n_frames) - 1
    return np.unique(np.round(np.linspace(onset, max(onset, end), most)).astype(int))


class FingerJoints:
    """The finger joints of a MuJoCo model's parallel-jaw gripper (:func:`pad_geom_names`): how a pad's offset along
    the closing axis maps onto its slide joint."""

    def __init__(self, model):
        import mujoco

        names = [model.geom(i).name for i in range(model.ngeom)]
        self.geoms, self.joints = [], []
        for suffix in PAD_SUFFIXES:
            g = next((i for i, nm in enumerate(names) if nm.endswith(suffix)), None)
            if g is None:
                raise ValueError(f"the model has no finger-pad geom named '*{suffix}'")
            b = model.geom_bodyid[g]
            while b > 0 and model.body_jntnum[b] == 0:
                b = model.body_parentid[b]
            j = model.body_jntadr[b]
            if b <= 0 or model.jnt_type[j] != mujoco.mjtJoint.mjJNT_SLIDE:
                raise ValueError(f"finger pad {names[g]!r} does not slide on a joint of its own")
            self.geoms.append(g)
            self.joints.append(j)
        self.qpos_adr = [int(model.jnt_qposadr[j]) for j in self.joints]
        self.range = [model.jnt_range[j].copy() for j in self.joints]

    def qpos(self, data, offsets) -> np.ndarray:
        """The finger joints' values that move the left and right pad outward by ``offsets (2,)`` from their
        positions in ``data`` (after ``mj_forward``)."""
        a = data.geom_xpos[self.geoms[0]] - data.geom_xpos[self.geoms[1]]
        a /= max(np.linalg.norm(a), 1e-9)
        q = np.empty(2)
        for k, (j, adr, sign) in enumerate(zip(self.joints, self.qpos_adr, (1.0, -1.0), strict=True)):
            along = float(data.xaxis[j] @ (sign * a))  # the pad's outward motion per unit of its joint
            q[k] = data.qpos[adr] + offsets[k] / along
        return q


def retargeted_states(mr, states: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """The recorded simulator states ``(T, 1 + nq + nv)`` with the finger joints moved by the pads' ``offsets
    (T, 2)``, posed in the episode's model (``mr``: a :class:`pose6daug.swap.mjrender.ModelRenderer`; the joints'
    velocities kept)."""
    out = np.array(states, float, copy=True)
    adr = np.asarray(mr.finger_joints.qpos_adr)
    for t in np.flatnonzero(np.abs(offsets).max(1) > 1e-9):
        mr.set_frame(t, None, offsets[t])
        out[t, 1 + adr] = mr.data.qpos[adr]
    return out


def replay_error(qpos_adr, states: np.ndarray, replayed: np.ndarray, onset: int, release: int) -> dict:
    """How far (mm) the finger joints of ``states`` (the frames') are from those the physics replay closed on the
    target (``replayed (T, 2)``), over the grasp: the largest and the median over both fingers."""
    held = slice(onset, release)
    err = 1000 * np.abs(states[held][:, 1 + np.asarray(qpos_adr)] - replayed[held])
    return {"max": float(err.max()), "median": float(np.median(err))} if err.size else {}
