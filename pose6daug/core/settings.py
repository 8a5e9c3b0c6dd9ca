"""Settings: one frozen pattern for every stage's parameters.

Every stage takes its parameters as a dataclass built from one config section by :func:`settings_from_dict`, which
refuses unknown keys (naming the section) and turns YAML lists into the tuples the fields declare.  Constraints that
the schema cannot express are checked in each dataclass's ``__post_init__``, with an error that names the key.
"""

from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np


class ConfigError(ValueError):
    pass


def settings_from_dict(cls, d: dict, section: str):
    """A settings dataclass from a config mapping; unknown keys fail, naming the section."""
    unknown = set(d) - {f.name for f in dataclasses.fields(cls)}
    if unknown:
        raise ConfigError(
            f"{section}: unknown keys {sorted(unknown)}; known: {sorted(f.name for f in dataclasses.fields(cls))}"
        )
    hints = typing.get_type_hints(cls)
    kwargs = {}
    for k, v in d.items():
        if isinstance(v, list) and typing.get_origin(hints[k]) is tuple:
            v = tuple(v)
        kwargs[k] = v
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{section}: {e}") from None


class Settings:
    """Base of the settings dataclasses: ``SECTION`` is the config section they are built from."""

    SECTION: ClassVar[str] = ""
    # Fields set from elsewhere (another section, the data, the rule), not keys of SECTION.
    NOT_IN_SECTION: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def from_dict(cls, d: dict | None):
        return settings_from_dict(cls, dict(d or {}), cls.SECTION)


# Filled below: every stage's settings dataclass, for checks and tests (a policy's own settings are its
# configuration class, listed by pose6daug.learn.policies.registry).
SETTINGS: list[type[Settings]] = []


def check_setting(ok: bool, section: str, key: str, msg: str, got) -> None:
    if not ok:
        raise ConfigError(f"{section}.{key}: {msg}. Got {got!r}")


# --- scene.geometry --------------------------------------------------------------------------------------------
@dataclass
class SceneParams(Settings):
    """Geometry of the Counter-to-Cabinet scene (metres, radians); every field has a config key."""

    SECTION: ClassVar[str] = "scene.geometry"
    counter_size: tuple[float, float, float] = (0.8, 1.2, 0.05)
    counter_height: float = 0.8
    region_x: tuple[float, float] = (-0.24, -0.12)  # object placement region on the counter (world x, y)
    region_y: tuple[float, float] = (-0.26, -0.08)
    yaw_range: tuple[float, float] = (-np.pi, np.pi)
    cabinet_open_x: float = -0.12  # world x of the open front
    cabinet_y: float = 0.22
    cabinet_inner: tuple[float, float, float] = (0.22, 0.30, 0.60)  # interior depth (x), width (y), height (z)
    cabinet_wall: float = 0.015
    success_tolerance_m: float = 0.01
    gripper_far_m: float = 0.12
    gripper_open_m: float = 0.05  # finger opening above which the gripper counts as open
    camera_fovy_deg: float = 50.0
    cameras: dict = field(
        default_factory=lambda: {
            "left": {"pos": (-0.70, 0.62, 1.45), "lookat": (-0.12, 0.04, 0.88)},
            "right": {"pos": (-0.70, -0.62, 1.45), "lookat": (-0.12, -0.04, 0.88)},
        }
    )
    # The robot's visual meshes: "full" (robosuite's, ~168k faces) or "lowpoly" (decimated to robot_visual_faces in
    # all, see pose6daug.sim.robot_mesh; collision meshes and physics unchanged).
    robot_visual: str = "full"
    robot_visual_faces: int = 20000

    def __post_init__(self):
        for key in ("region_x", "region_y", "yaw_range"):
            lo, hi = getattr(self, key)
            check_setting(lo <= hi, self.SECTION, key, "needs low <= high", [lo, hi])
        for name, cam in self.cameras.items():
            check_setting(
                set(cam) == {"pos", "lookat"}, self.SECTION, f"cameras.{name}", "needs exactly pos and lookat", cam
            )
        check_setting(
            self.robot_visual in ("full", "lowpoly"),
            self.SECTION,
            "robot_visual",
            "must be 'full' or 'lowpoly'",
            self.robot_visual,
        )
        check_setting(
            isinstance(self.robot_visual_faces, int) and self.robot_visual_faces >= 1000,
            self.SECTION,
            "robot_visual_faces",
            "must be an integer of at least 1000",
            self.robot_visual_faces,
        )

    def supports(self) -> list[dict]:
        return _supports(self)

    @property
    def interior_lo_hi(self) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned cabinet interior (world): lower and upper corners."""
        d, w, h = self.cabinet_inner
        z0 = self.counter_height + self.cabinet_wall
        lo = np.array([self.cabinet_open_x, self.cabinet_y - w / 2, z0])
        return lo, lo + np.array([d, w, h])


def _supports(p: SceneParams) -> list[dict]:
    """Horizontal support surfaces (world): the counter top and the cabinet floor."""
    cx, cy, _ = p.counter_size
    lo, hi = p.interior_lo_hi
    return [
        {"name": "counter", "x": [-cx / 2, cx / 2], "y": [-cy / 2, cy / 2], "z": p.counter_height},
        {
            "name": "cabinet_floor",
            "x": [float(lo[0]), float(hi[0])],
            "y": [float(lo[1]), float(hi[1])],
            "z": float(lo[2]),
        },
    ]


# --- swap ------------------------------------------------------------------------------------------------------
@dataclass
class SwapParams(Settings):
    """Perturbation and grasp-compatibility settings (config section ``swap``)."""

    SECTION: ClassVar[str] = "swap"
    pose_source: str = "kinematic"
    rotation_deg: float = 180.0  # yaw drawn uniformly in [-rotation_deg, rotation_deg]
    flip_prob: float = 0.0
    shift_m: float = 0.02  # along the horizontal part of the approach axis, uniformly in [-shift_m, shift_m]
    # feasible: drawn among the poses that pass the grasp checks for the pair (pose6daug.swap.feasible); uniform:
    # drawn over the ranges, and rejected when the checks fail
    perturbation: str = "feasible"
    pose_grid: tuple[int, int] = (24, 5)  # feasible: the candidate cells, [yaw, shift]
    rescale: bool = True
    # paper: up only, when it is too short for the grasp, and its true width (wider than the gap: rejected);
    # fit: the target's height into the band above the fingertips and its width to the finger gap, both ways
    rescale_mode: str = "paper"
    grasp_band_m: tuple[float, float] = (0.015, 0.04)  # target top above the fingertips
    vertical_scale_bounds: tuple[float, float] = (0.5, 2.0)
    width_tolerance_m: float = 0.004
    width_scale_bounds: tuple[float, float] = (0.7, 1.3)
    max_penetration_m: float = 0.004
    max_hand_penetration_m: float = 0.005
    max_pose_error_mm: float = 20.0  # kinematic against recorded pose, beyond which on_pose_error applies
    on_pose_error: str = "sim"  # sim: follow the recorded pose; reject: reject the swap
    max_pad_gap_m: float = 0.006  # either finger pad's distance to the target at grasp onset
    # retarget: the fingers close on the target at its own width, within their stroke, where the episode has a model
    # and states to re-render the robot in (pose6daug.swap.fingers); recorded: they keep the recording's closure
    fingers: str = "retarget"
    max_finger_gap_m: float = 0.001  # retargeted: each pad's distance to the target over the grasp
    max_target_lost_to_plate: float = 0.01  # share of the target's interior pixels a filled plate hole may hide
    min_lost_to_plate_px: int = 4  # ... and at least this many pixels
    min_label_iou: float = 0.5  # the source object's labels against its projection, in every view and frame
    max_moving_scene_px: int = 50  # pixels labelled scene that move in a static view
    # the recorded actions replayed open loop with the target in the source's place must put it in the cabinet
    # (episodes of the project's scene; about 9 CPU s each)
    physics_check: bool = True
    # mujoco: the target drawn by MuJoCo in the episode's model (its lights, shadows, the robot restored where the
    # source hid it; pose6daug.swap.mjrender); raycast: open3d's ray caster (any episode, a folder's too)
    renderer: str = "mujoco"
    shadows: bool = True  # mujoco: the target's shadow in, the source's out (differential rendering)
    preview: bool = True  # write preview.mp4 (original and augmented views side by side), ~0.3 CPU s per episode

    def __post_init__(self):
        check_setting(
            self.pose_source in ("kinematic", "sim"),
            self.SECTION,
            "pose_source",
            "must be 'kinematic' or 'sim'",
            self.pose_source,
        )
        check_setting(
            self.rescale_mode in ("fit", "paper"),
            self.SECTION,
            "rescale_mode",
            "must be 'fit' or 'paper'",
            self.rescale_mode,
        )
        check_setting(
            self.renderer in ("mujoco", "raycast", "simulator"),
            self.SECTION,
            "renderer",
            "must be 'mujoco', 'raycast' or 'simulator'",
            self.renderer,
        )
        check_setting(
            self.fingers in ("retarget", "recorded"),
            self.SECTION,
            "fingers",
            "must be 'retarget' or 'recorded'",
            self.fingers,
        )
        check_setting(
            self.perturbation in ("feasible", "uniform"),
            self.SECTION,
            "perturbation",
            "must be 'feasible' or 'uniform'",
            self.perturbation,
        )
        check_setting(
            len(self.pose_grid) == 2 and min(self.pose_grid) >= 1,
            self.SECTION,
            "pose_grid",
            "needs [yaw cells, shift cells], each at least 1",
            list(self.pose_grid),
        )
        check_setting(
            self.on_pose_error in ("sim", "reject"),
            self.SECTION,
            "on_pose_error",
            "must be 'sim' or 'reject'",
            self.on_pose_error,
        )
        for key in ("grasp_band_m", "vertical_scale_bounds", "width_scale_bounds"):
            lo, hi = getattr(self, key)
            check_setting(lo <= hi, self.SECTION, key, "needs low <= high", [lo, hi])


# --- baselines.mimicgen ----------------------------------------------------------------------------------------
@dataclass
class MimicGenParams(Settings):
    """Config section ``baselines.mimicgen`` plus the perturbation ranges of section ``swap``."""

    SECTION: ClassVar[str] = "baselines.mimicgen"
    NOT_IN_SECTION: ClassVar[tuple[str, ...]] = ("rotation_deg", "flip_prob", "shift_m")  # section swap's
    attempts: int = 32
    interpolation_steps: int = 5  # at least; more when the move is longer than the speed limits allow
    max_step_m: float = 0.03  # the source expert's speed limits, per control step
    max_rot_rad: float = 0.15
    action_noise: float = 0.05
    settle_steps: int = 10
    rotation_deg: float = 180.0
    flip_prob: float = 0.0
    shift_m: float = 0.02


# --- quality ---------------------------------------------------------------------------------------------------
@dataclass
class QualityParams(Settings):
    SECTION: ClassVar[str] = "quality"
    frame_stride: int = 4
    min_mask_px: int = 10
    physics_replay: bool = True


# --- evaluation.params -----------------------------------------------------------------------------------------
@dataclass
class RolloutParams(Settings):
    SECTION: ClassVar[str] = "evaluation.params"
    NOT_IN_SECTION: ClassVar[tuple[str, ...]] = ("fps", "scene")  # the episodes' (sections scene, render)
    n: int = 2  # rollouts per job
    horizon: int = 400
    replan: int = 8  # actions executed per predicted chunk
    # the gr00t_flow policy's initial-noise scale when it samples a chunk: 1 draws from the learned distribution,
    # 0 integrates the flow from its centre (one chunk per observation: no mode switching between chunks)
    noise: float = 0.0
    width: int = 128
    height: int = 128
    videos: int = 1  # rollouts of the job kept as video
    early_stop: bool = True  # stop once the object fell off the counter or was knocked over
    shadows: bool = True  # rendered as the episodes were (config section render)
    reflections: bool = False
    fps: int = 20  # control frequency (the episodes')
    scene: dict = field(default_factory=dict)  # scene geometry overrides (the episodes')

    def __post_init__(self):
        check_setting(self.videos <= self.n, self.SECTION, "videos", f"must not exceed n ({self.n})", self.videos)


SETTINGS += [SceneParams, SwapParams, MimicGenParams, QualityParams, RolloutParams]
