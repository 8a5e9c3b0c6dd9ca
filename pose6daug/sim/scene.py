"""The Counter-to-Cabinet scene: a registered robosuite environment (RoboCasa's PnPCounterToCab, reduced).

A Panda stands at a kitchen counter.  One object from the library rests on the counter at a seeded position and yaw
inside a placement region; a cabinet with an open front, facing the robot, stands on the counter within reach.
Cameras ``left`` and ``right`` are fixed exocentric views from either side of the robot (like RoboCasa's
``robot0_agentview_left/right``); ``wrist`` is robosuite's eye-in-hand camera.  Success follows RoboCasa: the object's
bounding box is inside the cabinet interior (with a tolerance), the gripper is open and away from the object.

Frames: world z up; the robot faces +x; the cabinet's opening faces -x.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import numpy as np

from pose6daug.core import runtime
from pose6daug.core.geometry import (
    T_from_pos_mat,
    T_world_cam_look_at,
    T_world_camgl_from_cv,
    inv_T,
    quat_wxyz_from_matrix,
    rot_z,
    transform_points,
)
from pose6daug.core.settings import SceneParams
from pose6daug.objects import load_object
from pose6daug.objects.physics_check import load_xml_object
from pose6daug.sim.robot_mesh import use_lowpoly_visuals

runtime.configure_gl()

import robosuite  # noqa: E402
from robosuite.controllers import load_composite_controller_config  # noqa: E402
from robosuite.environments.manipulation.manipulation_env import ManipulationEnv  # noqa: E402
from robosuite.models.arenas import TableArena  # noqa: E402
from robosuite.models.objects import BoxObject  # noqa: E402
from robosuite.models.tasks import ManipulationTask  # noqa: E402

# Names of the recorded cameras and the MuJoCo cameras behind them.
CAMERAS = {"left": "left", "right": "right", "wrist": "robot0_eye_in_hand"}
TASK = "pick the object from the counter and place it inside the cabinet"


def quat_wxyz_look_at(pos, lookat) -> np.ndarray:
    """Orientation of a MuJoCo camera (looks down -z, y up) at ``pos`` looking at ``lookat``."""
    return quat_wxyz_from_matrix(T_world_camgl_from_cv(T_world_cam_look_at(pos, lookat))[:3, :3])


def _cabinet_element(p: SceneParams) -> ET.Element:
    d, w, h = p.cabinet_inner
    t = p.cabinet_wall
    cx = p.cabinet_open_x + d / 2
    body = ET.Element("body", name="cabinet", pos=f"{cx} {p.cabinet_y} {p.counter_height}")
    panels = {  # name: (centre, half size) in the cabinet frame (origin at the counter, centre of the footprint)
        "bottom": ((t / 2, 0, t / 2), (d / 2 + t / 2, w / 2 + t, t / 2)),
        "top": ((t / 2, 0, t * 1.5 + h), (d / 2 + t / 2, w / 2 + t, t / 2)),
        "back": ((d / 2 + t / 2, 0, t + h / 2), (t / 2, w / 2 + t, h / 2)),
        "left": ((t / 2, w / 2 + t / 2, t + h / 2), (d / 2 + t / 2, t / 2, h / 2)),
        "right": ((t / 2, -w / 2 - t / 2, t + h / 2), (d / 2 + t / 2, t / 2, h / 2)),
    }
    for name, (c, s) in panels.items():
        attrs = dict(type="box", pos=" ".join(map(str, c)), size=" ".join(map(str, s)))
        ET.SubElement(body, "geom", name=f"cabinet_{name}", group="0", friction="1 0.005 0.0001", **attrs)
        ET.SubElement(
            body,
            "geom",
            name=f"cabinet_{name}_visual",
            group="1",
            contype="0",
            conaffinity="0",
            material="cabinet_mat",
            **attrs,
        )
    ET.SubElement(
        body,
        "site",
        name="cabinet_interior",
        type="box",
        pos=f"0 0 {t + h / 2}",
        size=f"{d / 2} {w / 2} {h / 2}",
        rgba="0 1 0 0",
        group="3",
    )
    return body


class CounterToCabinet(ManipulationEnv):
    """Pick the object from the counter and place it inside the cabinet.

    Args:
        object_dir: a library entry (``results/objects/{obj}``); ``None`` puts a small box (used for warm-up).
        scene: :class:`SceneParams`.
        placement_seed: seeds the object's position and yaw at every reset.
    """

    def __init__(
        self, robots="Panda", object_dir=None, scene: SceneParams | None = None, placement_seed=0, **kwargs
    ):
        self.object_dir = object_dir
        self.scene = scene or SceneParams()
        self.placement_seed = placement_seed
        self._placement_rng = np.random.default_rng(placement_seed)
        super().__init__(robots=robots, **kwargs)

    # --- model -----------------------------------------------------------------------------------------------
    def _load_model(self):
        super()._load_model()
        p = self.scene
        robot = self.robots[0].robot_model
        robot.set_base_xpos(robot.base_xpos_offset["table"](p.counter_size[0]))
        if p.robot_visual == "lowpoly":
            use_lowpoly_visuals(robot, p.robot_visual_faces)
        arena = TableArena(
            table_full_size=p.counter_size,
            table_offset=(0, 0, p.counter_height),
            table_friction=(1.0, 0.005, 0.0001),
        )
        arena.set_origin([0, 0, 0])
        for name, cam in p.cameras.items():
            arena.set_camera(
                name,
                cam["pos"],
                quat_wxyz_look_at(cam["pos"], cam["lookat"]),
                camera_attribs={"fovy": str(p.camera_fovy_deg)},
            )
        root = robosuite.models.assets_root
        arena.asset.append(
            ET.Element(
                "texture", name="cabinet_tex", type="cube", file=os.path.join(root, "textures", "light-wood.png")
            )
        )
        arena.asset.append(
            ET.Element("material", name="cabinet_mat", texture="cabinet_tex", specular="0.1", shininess="0.1")
        )
        arena.worldbody.append(_cabinet_element(p))

        if self.object_dir is None:
            self.obj = BoxObject(name="obj", size=[0.025, 0.025, 0.04], rgba=[0.8, 0.2, 0.2, 1])
            self.obj_dims = np.array([0.05, 0.05, 0.08])
            self.T_body_canon = np.eye(4)
            self.T_body_canon[2, 3] = -0.04  # BoxObject's body sits at its centre
        else:
            info = load_object(self.object_dir)
            self.obj = load_xml_object(info.mjcf, "obj")
            self.obj_dims = info.dims_m
            self.T_body_canon = info.T_body_canon
        self.model = ManipulationTask(mujoco_arena=arena, mujoco_robots=[robot], mujoco_objects=[self.obj])

    def _setup_references(self):
        super()._setup_references()
        self.obj_body_id = self.sim.model.body_name2id(self.obj.root_body)

    def _setup_observables(self):
        return super()._setup_observables()  # robot proprioception; images are rendered by pose6daug.sim.render

    def _reset_internal(self):
        super()._reset_internal()
        if self.deterministic_reset:
            return
        p, rng = self.scene, self._placement_rng
        xy = np.array([rng.uniform(*p.region_x), rng.uniform(*p.region_y)])
        yaw = rng.uniform(*p.yaw_range)
        T_world_canon = np.eye(4)
        T_world_canon[:3, :3] = rot_z(yaw)
        T_world_canon[:3, 3] = [xy[0], xy[1], p.counter_height + 0.0002]  # resting on the counter
        self.set_object_pose(T_world_canon)
        self.initial_object_pose = (xy, yaw)

    def set_object_pose(self, T_world_canon: np.ndarray) -> None:
        """Put the object's canonical frame at ``T_world_canon`` (at rest) and update the derived quantities."""
        T_world_body = T_world_canon @ inv_T(self.T_body_canon)
        quat_wxyz = quat_wxyz_from_matrix(T_world_body[:3, :3])
        self.sim.data.set_joint_qpos(self.obj.joints[0], np.concatenate([T_world_body[:3, 3], quat_wxyz]))
        self.sim.data.set_joint_qvel(self.obj.joints[0], np.zeros(6))
        self.sim.forward()

    def reseed_placement(self, seed: int) -> None:
        self._placement_rng = np.random.default_rng(seed)

    # --- state -----------------------------------------------------------------------------------------------
    def T_world_obj(self) -> np.ndarray:
        """Pose of the object's canonical frame (the frame of the library mesh)."""
        d = self.sim.data
        return T_from_pos_mat(d.body_xpos[self.obj_body_id], d.body_xmat[self.obj_body_id]) @ self.T_body_canon

    def T_world_eef(self) -> np.ndarray:
        sid = self.robots[0].eef_site_id["right"]
        return T_from_pos_mat(self.sim.data.site_xpos[sid], self.sim.data.site_xmat[sid])

    def gripper_opening(self) -> float:
        """Distance between the two finger joints' positions (metres; about 0.08 fully open)."""
        idx = self.robots[0]._ref_gripper_joint_pos_indexes["right"]
        q = self.sim.data.qpos[idx]
        return float(q[0] - q[1])

    def object_corners_world(self) -> np.ndarray:
        dx, dy, dz = self.obj_dims
        c = np.array([[sx * dx / 2, sy * dy / 2, z] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, dz)])
        return transform_points(self.T_world_obj(), c)

    def object_in_cabinet(self) -> bool:
        lo, hi = self.scene.interior_lo_hi
        tol = self.scene.success_tolerance_m
        c = self.object_corners_world()
        return bool(np.all(c >= lo - tol) and np.all(c <= hi + tol))

    def gripper_far(self) -> bool:
        p_obj = self.T_world_obj()[:3, 3] + np.array([0, 0, self.obj_dims[2] / 2])
        return bool(np.linalg.norm(self.T_world_eef()[:3, 3] - p_obj) > self.scene.gripper_far_m)

    def is_grasped(self) -> bool:
        """robosuite's grasp test on both fingers: each finger (its pad or the rest of it) touches the object.  The
        pads alone (robosuite's default) miss grasps whose contact on one side falls beside the pad: the expert's
        every grasp of the procedural bottle_0, which it carries into the cabinet."""
        g = self.robots[0].gripper["right"]
        fingers = [g.important_geoms["left_finger"], g.important_geoms["right_finger"]]
        return bool(self._check_grasp(gripper=fingers, object_geoms=self.obj))

    def lost_object(self) -> str | None:
        """Why the task can no longer succeed, if it cannot: ``"fell_off_counter"`` (the object's base is below the
        counter top, outside the cabinet) or ``"knocked_over"`` (its up axis tilted past 60 degrees while not in the
        gripper nor in the cabinet; the demonstrations never pick up a lying object).  Rollouts stop there."""
        if self.object_in_cabinet():
            return None
        T = self.T_world_obj()
        if T[2, 3] < self.scene.counter_height - 0.02:
            return "fell_off_counter"
        if T[2, 2] < 0.5 and not self.is_grasped():
            return "knocked_over"
        return None

    def is_success(self) -> bool:
        """The task is done: the object in the cabinet, the gripper open and withdrawn."""
        return bool(
            self.object_in_cabinet() and self.gripper_opening() > self.scene.gripper_open_m and self.gripper_far()
        )

    def _check_success(self):  # robosuite's hook
        return self.is_success()

    def reward(self, action=None):
        return float(self.is_success())


def make_env(
    object_dir=None, seed: int = 0, horizon: int = 500, scene: SceneParams | None = None, control_freq: int = 20
) -> CounterToCabinet:
    """A camera-less Counter-to-Cabinet environment with robosuite's default Panda OSC_POSE controller."""
    controller = load_composite_controller_config(controller="BASIC", robot="Panda")
    # the Panda's one arm (its gripper with it): the BASIC config's other parts (left, torso, head, base, legs)
    # would each be dropped with a warning at every build
    controller["body_parts"] = {"right": controller["body_parts"]["right"]}
    return robosuite.make(
        "CounterToCabinet",
        robots="Panda",
        object_dir=None if object_dir is None else str(object_dir),
        scene=scene,
        placement_seed=seed,
        controller_configs=controller,
        has_renderer=False,
        has_offscreen_renderer=False,
        use_camera_obs=False,
        control_freq=control_freq,
        horizon=horizon,
        ignore_done=True,
        hard_reset=False,
        initialization_noise=None,
        seed=seed,
    )
