"""Scripted expert for Counter-to-Cabinet: operational-space waypoints with a saturated P law.

Phases: approach (above the object, yaw aligned so the fingers close across its narrowest horizontal axis),
descend, grasp, lift, carry to the cabinet's opening, insert, lower, release, retreat.  Actions are robosuite's
OSC_POSE deltas (position and axis-angle, both in [-1, 1]) followed by the gripper command (-1 open, +1 close).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from pose6daug.core.geometry import rot_z
from pose6daug.core.state import OSC_POS_SCALE_M, OSC_ROT_SCALE_RAD
from pose6daug.sim.gripper import closing_axis_eef

# Top-down hand orientation: approach axis (eef z) pointing down.
R_TOP = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


@dataclass
class Waypoint:
    name: str
    p: np.ndarray  # (3,) world position of the eef site
    R: np.ndarray  # (3, 3) world orientation of the eef site
    gripper: float  # -1 open, +1 closed
    hold: int = 0  # steps to stay once reached (gripper actuation)
    tol_m: float = 0.006
    max_steps: int = 120


@dataclass
class ExpertParams:
    max_step_m: float = 0.03  # per control step (0.6 m/s at 20 Hz)
    max_rot_rad: float = 0.15
    grasp_below_top_m: float = 0.03  # grasp point below the object's top ...
    grasp_min_height_m: float = 0.018  # ... but fingertips clear the counter
    clearance_m: float = 0.04  # object bottom above the cabinet floor while carrying
    insert_depth_m: float = 0.10  # object centre behind the cabinet's opening


Q7_SAFE = 2.6  # |joint 7| kept below this (limit 2.9 rad)


def _pick_yaw(base: float, from_yaw: float, q7_from: float) -> float:
    """Among ``base + k*pi`` (the grasp is symmetric under a half turn), the yaw nearest ``from_yaw`` that keeps the
    wrist joint in range.  For a top-down hand, turning the hand by +psi about world z turns joint 7 by -psi."""
    candidates = [base + k * np.pi for k in (-2, -1, 0, 1, 2)]
    ok = [c for c in candidates if abs(q7_from - (c - from_yaw)) < Q7_SAFE]
    return float(min(ok or candidates, key=lambda c: abs(c - from_yaw)))


def _yaw_aligning(env, direction_angle: float) -> float:
    """Hand yaw (about world z, relative to R_TOP) that puts the finger-closing axis along ``direction_angle``."""
    a = R_TOP @ closing_axis_eef(env)
    return direction_angle - np.arctan2(a[1], a[0])


def grasp_yaw(env) -> float:
    """Yaw of the top-down hand so that the fingers close across the object's narrowest horizontal axis."""
    T = env.T_world_obj()
    dx, dy, _ = env.obj_dims
    narrow = T[:3, 0] if dx < dy else T[:3, 1]
    base = 0.0 if abs(dx - dy) < 0.004 else _yaw_aligning(env, np.arctan2(narrow[1], narrow[0]))
    return _pick_yaw(base, 0.0, _q7(env))


def carry_yaw(env, yaw_grasp: float) -> float:
    """Yaw that turns the finger-closing axis along world x, so the hand's thin side faces the cabinet opening."""
    q7_grasp = _q7(env) - yaw_grasp
    return _pick_yaw(_yaw_aligning(env, 0.0), yaw_grasp, q7_grasp)


def _q7(env) -> float:
    return float(env.sim.data.qpos[env.robots[0]._ref_joint_pos_indexes[-1]])


def plan(env, params: ExpertParams) -> list[Waypoint]:
    p = env.scene
    T_world_obj = env.T_world_obj()
    H = float(env.obj_dims[2])
    table = p.counter_height
    gh = max(H - params.grasp_below_top_m, params.grasp_min_height_m)
    yaw = grasp_yaw(env)
    R = rot_z(yaw) @ R_TOP
    Rc = rot_z(carry_yaw(env, yaw)) @ R_TOP
    xo, yo = T_world_obj[0, 3], T_world_obj[1, 3]
    floor = p.interior_lo_hi[0][2]
    z_carry = floor + params.clearance_m + gh
    z_place = floor + 0.004 + gh
    half = 0.5 * float(max(env.obj_dims[:2]))
    x_out = p.cabinet_open_x - 0.12 - half  # the hand (about 0.2 m along the closing axis) stays clear
    x_in = p.cabinet_open_x + params.insert_depth_m
    yc = p.cabinet_y
    above = table + H + 0.06
    return [
        Waypoint("approach", np.array([xo, yo, max(above, table + gh + 0.1)]), R, -1.0, tol_m=0.01, max_steps=160),
        Waypoint("descend", np.array([xo, yo, table + gh]), R, -1.0, tol_m=0.004),
        Waypoint("grasp", np.array([xo, yo, table + gh]), R, 1.0, hold=12),
        Waypoint("lift", np.array([xo, yo, max(z_carry, above)]), R, 1.0, tol_m=0.01),
        Waypoint("turn", np.array([xo, yo, max(z_carry, above)]), Rc, 1.0, tol_m=0.01),
        Waypoint("back", np.array([x_out, yo, z_carry]), Rc, 1.0, tol_m=0.015),
        Waypoint("carry", np.array([x_out, yc, z_carry]), Rc, 1.0, tol_m=0.01, max_steps=160),
        Waypoint("insert", np.array([x_in, yc, z_carry]), Rc, 1.0),
        Waypoint("lower", np.array([x_in, yc, z_place]), Rc, 1.0, tol_m=0.004),
        Waypoint("release", np.array([x_in, yc, z_place]), Rc, -1.0, hold=12),
        # The fingers sit in front of and behind the object: rise above it before pulling out.
        Waypoint("rise", np.array([x_in, yc, z_place + (H - gh) + 0.04]), Rc, -1.0, tol_m=0.01),
        Waypoint("retreat", np.array([x_out, yc, z_place + (H - gh) + 0.04]), Rc, -1.0, tol_m=0.015),
    ]


class ScriptedExpert:
    """Closed-loop waypoint follower; call :meth:`reset` after ``env.reset()``, then :meth:`act` each step."""

    def __init__(self, params: ExpertParams | None = None):
        self.params = params or ExpertParams()

    def reset(self, env) -> None:
        self.waypoints = plan(env, self.params)
        self.k = 0
        self.steps_in = 0
        self.held = 0

    @property
    def done(self) -> bool:
        return self.k >= len(self.waypoints)

    @property
    def phase(self) -> str:
        return "done" if self.done else self.waypoints[self.k].name

    def act(self, env) -> np.ndarray:
        if self.done:
            return np.array([0, 0, 0, 0, 0, 0, -1.0])
        wp = self.waypoints[self.k]
        T = env.T_world_eef()
        dp = wp.p - T[:3, 3]
        drot = Rotation.from_matrix(wp.R @ T[:3, :3].T).as_rotvec()
        # Gripper waypoints (hold > 0 at the previous position) count time, not distance.
        reached = wp.hold > 0 or (np.linalg.norm(dp) < wp.tol_m and np.linalg.norm(drot) < np.deg2rad(4))
        self.steps_in += 1
        if reached or self.steps_in > wp.max_steps:
            self.held += 1
            if self.held > wp.hold:
                self.k, self.steps_in, self.held = self.k + 1, 0, 0
        pp = self.params
        step = dp * min(1.0, pp.max_step_m / max(np.linalg.norm(dp), 1e-9))
        rot = drot * min(1.0, pp.max_rot_rad / max(np.linalg.norm(drot), 1e-9))
        return np.concatenate(
            [np.clip(step / OSC_POS_SCALE_M, -1, 1), np.clip(rot / OSC_ROT_SCALE_RAD, -1, 1), [wp.gripper]]
        )
