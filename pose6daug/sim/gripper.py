"""A gripper's geometry in a simulator state: finger-pad points, the finger-closing axis and the hand.

Whatever makes an episode (the project's recorder, an importer replaying a dataset in *its own* model) records both
with it (``gripper.npz``, DESIGN.md section 3), so the swap and the quality checks need no simulator.  An episode
that records neither gets :func:`default_pads`: the Panda gripper's pads about ``T_world_eef``, opened as recorded,
and :func:`default_hand`, the Panda hand.  The hand is what a target too tall for a top-down grasp runs into.
"""

from __future__ import annotations

import numpy as np

from pose6daug.core.geometry import T_from_pos_mat, inv_T, transform_points

PAD_GEOMS = ("gripper0_right_finger1_pad_collision", "gripper0_right_finger2_pad_collision")

# The Panda gripper's finger pads in its eef-site frame (robosuite's PandaGripper, measured in its model): boxes of
# half-sizes PANDA_PAD_HALF, centred at -/+ (opening / 2 + PANDA_PAD_OFFSET) along x (the closing axis points from
# the right finger to the left one, -x) and PANDA_PAD_Z along z (the approach axis); the opening is the gap between
# the pads' inner faces (:func:`pad_gap`), so the offset is a pad's half thickness.
PANDA_PAD_HALF = np.array([0.004, 0.008, 0.008])
PANDA_PAD_OFFSET = 0.004
PANDA_PAD_Z = -0.0036
PANDA_CLOSING_AXIS_EEF = np.array([-1.0, 0.0, 0.0])
# The Panda hand (the body the fingers slide in, its collision mesh's bounding box in the eef-site frame, measured in
# robosuite's PandaGripper): its face toward the fingers 2.6 cm behind the eef site along the approach axis (z).
PANDA_HAND_BOX = np.array([[-0.102, -0.032, -0.124], [0.106, 0.032, -0.026]])
HAND_GEOM = "hand_collision"  # a robosuite gripper's hand geom: <naming prefix>hand_collision
HAND_STEP_M = 0.005  # the hand's surface points are this far apart


def box_surface(lo, hi, step: float = HAND_STEP_M) -> np.ndarray:
    """Points on the faces of the axis-aligned box ``[lo, hi]``, at most ``step`` apart."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    axes = [np.linspace(lo[i], hi[i], max(2, int(np.ceil((hi[i] - lo[i]) / step)) + 1)) for i in range(3)]
    g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    return g[np.any(np.isclose(g, lo) | np.isclose(g, hi), axis=1)]


def default_hand() -> np.ndarray:
    """The Panda hand's surface points in the eef-site frame (:data:`PANDA_HAND_BOX`): the documented default for
    an episode that records no gripper."""
    return box_surface(*PANDA_HAND_BOX)


def hand_points_eef(env) -> np.ndarray | None:
    """Surface points of the gripper's hand (its geom ``<prefix>hand_collision``: the bounding box of that geom,
    rigid with the eef site) in the eef-site frame, in the env's current state; None for a gripper without one."""
    gripper = env.robots[0].gripper
    gripper = gripper["right"] if isinstance(gripper, dict) else gripper
    model, data = env.sim.model._model, env.sim.data._data
    name = f"{gripper.naming_prefix}{HAND_GEOM}"
    if name not in {model.geom(i).name for i in range(model.ngeom)}:
        return None
    i = model.geom(name).id
    centre, half = model.geom_aabb[i][:3], model.geom_aabb[i][3:]
    T_eef_geom = inv_T(eef_pose(env)) @ T_from_pos_mat(data.geom_xpos[i], data.geom_xmat[i].reshape(3, 3))
    local = box_surface(centre - half, centre + half)
    return transform_points(T_eef_geom, local)


def _grid(n: int) -> np.ndarray:
    g = np.linspace(-1, 1, n)
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)


def finger_pad_geoms(env) -> list[str]:
    """The left and right finger-pad geoms of the env's first robot's gripper (robosuite's ``important_geoms``):
    the first geom of each of ``left_fingerpad`` and ``right_fingerpad``."""
    gripper = env.robots[0].gripper
    gripper = gripper["right"] if isinstance(gripper, dict) else gripper
    geoms = gripper.important_geoms
    if not geoms.get("left_fingerpad") or not geoms.get("right_fingerpad"):
        raise ValueError(f"gripper {type(gripper).__name__} names no finger-pad geoms (important_geoms: {geoms})")
    return [geoms["left_fingerpad"][0], geoms["right_fingerpad"][0]]


def pad_gap(env, geoms=None) -> float:
    """The gripper's opening now (m), for any gripper robosuite ships (parallel-jaw or linkage, prismatic or
    revolute joints): the distance between its two finger-pad geoms (MuJoCo's ``mj_geomDistance``; negative when
    they press into each other).  A joint-space difference is not a distance (a Robotiq gripper's joint angles rise
    as it closes); this is: closed on an object, it is the object's width.  ``geoms``: the left and right pad geoms
    (default: :func:`finger_pad_geoms`)."""
    import mujoco

    model, data = env.sim.model._model, env.sim.data._data
    left, right = (model.geom(name).id for name in (geoms or finger_pad_geoms(env)))
    return float(mujoco.mj_geomDistance(model, data, left, right, 1.0, None))


def pad_points(env, states: np.ndarray, n: int = 4, geoms=PAD_GEOMS) -> np.ndarray:
    """Points (world) on the two finger pads, ``(T, 2 * n**3, 3)``, in recorded simulator states ``(T, n_state)``:
    an ``n``-point grid over each pad geom's box (its half-sizes; a non-box geom: its bounding box), left pad first.
    ``geoms``: the pad geoms' names (default: the Panda gripper of the project's scene)."""
    model, data = env.sim.model._model, env.sim.data._data
    grid = _grid(n)
    gids = [model.geom(name).id for name in geoms]
    half = [model.geom_size[i] if model.geom_type[i] == 6 else model.geom_aabb[i][3:] for i in gids]
    out = np.empty((len(states), 2 * len(grid), 3))
    for t, state in enumerate(states):
        env.sim.set_state_from_flattened(state)
        env.sim.forward()
        out[t] = np.concatenate(
            [
                data.geom_xpos[i] + (grid * h) @ data.geom_xmat[i].reshape(3, 3).T
                for i, h in zip(gids, half, strict=False)
            ]
        )
    return out


def closing_axis_eef(env) -> np.ndarray:
    """Finger-closing direction in the eef-site frame (from the finger bodies)."""
    d = env.sim.data
    m = env.sim.model
    left = d.body_xpos[m.body_name2id("gripper0_right_leftfinger")]
    right = d.body_xpos[m.body_name2id("gripper0_right_rightfinger")]
    a = env.T_world_eef()[:3, :3].T @ (left - right)
    return a / np.linalg.norm(a)


def closing_axis_from_pads(pads_world: np.ndarray, T_world_eef: np.ndarray) -> np.ndarray:
    """The finger-closing direction in the eef frame from one frame's pad points (:func:`pad_points`: left pad
    first): from the right pad's centre to the left one's."""
    half = len(pads_world) // 2
    a = T_world_eef[:3, :3].T @ (pads_world[:half].mean(0) - pads_world[half:].mean(0))
    n = np.linalg.norm(a)
    if n < 1e-6:
        raise ValueError("the two finger pads coincide: no closing axis")
    return a / n


def default_pads(T_world_eef: np.ndarray, opening_m: np.ndarray, n: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """``(pads_world (T, 2 n**3, 3), closing_axis_eef (3,))`` of the Panda gripper about ``T_world_eef (T, 4, 4)``
    with the finger gap ``opening_m (T,)``: the documented default for an episode that records no gripper."""
    grid = _grid(n) * PANDA_PAD_HALF
    out = np.empty((len(T_world_eef), 2 * len(grid), 3))
    for t, (T, o) in enumerate(zip(T_world_eef, np.asarray(opening_m, float), strict=False)):
        x = float(o) / 2 + PANDA_PAD_OFFSET
        pads = np.concatenate([grid + [-x, 0.0, PANDA_PAD_Z], grid + [x, 0.0, PANDA_PAD_Z]])
        out[t] = transform_points(T, pads)
    return out, PANDA_CLOSING_AXIS_EEF.copy()


def record_gripper(env, states: np.ndarray, geoms=PAD_GEOMS) -> dict:
    """What an episode records of its gripper (``gripper.npz``): the pad points in every recorded state
    (:func:`pad_points`, replayed in the episode's own model), the closing axis in the eef frame, from the
    first state's pads and eef pose, and the hand's surface points in the eef frame (:func:`hand_points_eef`,
    where the gripper has a hand geom)."""
    pads = pad_points(env, states, geoms=geoms)
    env.sim.set_state_from_flattened(states[0])
    env.sim.forward()
    hand = hand_points_eef(env)
    return {
        "pads_world": pads.astype(np.float32),
        "closing_axis_eef": closing_axis_from_pads(pads[0], eef_pose(env)),
        **({"hand_eef": hand.astype(np.float32)} if hand is not None else {}),
    }


def eef_pose(env) -> np.ndarray:
    """``T_world_eef`` of the env's first robot's eef site in the current state."""
    sid = env.robots[0].eef_site_id["right"]
    return T_from_pos_mat(env.sim.data.site_xpos[sid], env.sim.data.site_xmat[sid])


def pad_gaps(pads_world: np.ndarray, T_world_obj: np.ndarray, vertices, faces) -> tuple[float, float]:
    """How far each finger pad is from the object's surface (m; 0 when it touches or presses in), in one frame:
    ``pads_world (P, 3)`` holds the left pad's points, then the right pad's (:func:`pad_points`),
    the object is the mesh at ``T_world_obj``.  At grasp onset both are within a few millimetres: a pad far from
    the object holds something else (a wrong object body, a target too narrow for the grasp)."""
    return tuple(float(g) for g in pad_gaps_many(np.asarray(pads_world)[None], np.asarray(T_world_obj)[None],
                                                 vertices, faces)[0])  # fmt: skip


def pad_gaps_many(
    pads_world: np.ndarray, T_world_obj: np.ndarray, vertices, faces, hull: bool = True
) -> np.ndarray:
    """:func:`pad_gaps` at several frames at once: ``pads_world (F, P, 3)``, ``T_world_obj (F, 4, 4)``; ``(F, 2)``.
    A point inside the mesh's convex hull (what MuJoCo collides) is at 0; one outside, at its distance to the
    surface (open3d's ray-casting scene, a bounding-volume hierarchy over the triangles).  ``hull=False``: every
    point at its distance to the surface itself, inside the hull or not (where the frames show the pad against the
    object: a pad in a concavity's hull, off its surface, is apart from it)."""
    import open3d as o3d
    from scipy.spatial import ConvexHull

    vertices, faces = np.asarray(vertices, float), np.asarray(faces)
    T = np.asarray(T_world_obj, float)
    pads = np.asarray(pads_world, float)
    n_frames, n_points = pads.shape[:2]
    p = np.einsum("fji,fpj->fpi", T[:, :3, :3], pads - T[:, None, :3, 3]).reshape(-1, 3)
    inside = np.zeros(len(p), bool)
    if hull:
        eq = ConvexHull(vertices[np.unique(faces)]).equations
        inside = (p @ eq[:, :3].T + eq[:, 3]).max(1) <= 0
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(o3d.core.Tensor(vertices.astype(np.float32)), o3d.core.Tensor(faces.astype(np.uint32)))
    dist = scene.compute_distance(o3d.core.Tensor(p.astype(np.float32))).numpy().astype(float)
    dist = np.where(inside, 0.0, dist).reshape(n_frames, n_points)
    half = n_points // 2
    return np.stack([dist[:, :half].min(1), dist[:, half:].min(1)], 1)


def grasp_interval(gripper_closed: np.ndarray, opening_m: np.ndarray, settle_m: float = 5e-4) -> tuple[int, int]:
    """``(onset, release)`` frame indices from the gripper state.

    Onset: the first frame after the close command at which the fingers have stopped closing (they hold the
    object).  Release: the first frame after onset at which the open command is given.  The object is coupled to
    the hand on frames ``onset <= t < release``.
    """
    closed = np.asarray(gripper_closed, bool)
    if not closed.any():
        raise ValueError("the gripper never closes: no grasp in this episode")
    start = int(np.argmax(closed))
    opening = np.asarray(opening_m, float)
    onset = start
    for t in range(start + 1, len(opening)):
        if not closed[t]:
            break
        onset = t
        if abs(opening[t] - opening[t - 1]) < settle_m:
            break
    after = np.flatnonzero(~closed[onset:])
    release = onset + int(after[0]) if len(after) else len(closed)
    return onset, release
