"""Multi-camera offscreen rendering straight through MuJoCo's renderer: RGB, metric depth and segmentation labels.

One OpenGL context and one ``MjrContext`` (without multisampling) serve every camera.  Colour and depth come from
the same render pass (one ``mjr_readPixels`` reads both); the segmentation pass renders geom ids, which a lookup
table turns into the labels of DESIGN.md section 3.  Camera parameters are converted to the OpenCV convention here, once.
"""

from __future__ import annotations

import numpy as np

from pose6daug.core import runtime
from pose6daug.core.geometry import T_cam_world_from_mujoco, intrinsics_from_fovy

runtime.configure_gl()

import mujoco  # noqa: E402

from pose6daug.core.contract import LABEL_FIXTURE, LABEL_OBJECT, LABEL_ROBOT  # noqa: E402
from pose6daug.sim.jit import ensure_jit_warm  # noqa: E402

ROBOT_PREFIXES = ("robot0_", "gripper0_", "mount0_", "fixed_mount0_")
FIXTURE_BODIES = ("table", "cabinet")


def geom_labels(model: mujoco.MjModel, object_body_prefix: str = "obj_") -> np.ndarray:
    """Label of every geom (ngeom,) uint8, from the name of the geom's body."""
    labels = np.zeros(model.ngeom, np.uint8)
    for g in range(model.ngeom):
        body = model.body(model.geom_bodyid[g]).name
        if body.startswith(ROBOT_PREFIXES):
            labels[g] = LABEL_ROBOT
        elif body.startswith(object_body_prefix):
            labels[g] = LABEL_OBJECT
        elif body in FIXTURE_BODIES:
            labels[g] = LABEL_FIXTURE
    return labels


class MultiCameraRenderer:
    """Renders named MuJoCo cameras of one model; ``render(data)`` returns per camera ``(rgb, depth_m, seg)``."""

    def __init__(
        self,
        model: mujoco.MjModel,
        cameras: dict[str, str],
        width: int,
        height: int,
        shadows: bool = True,
        reflections: bool = False,
        labels: np.ndarray | None = None,
    ):
        """``labels``: the segmentation label of every geom (ngeom,) uint8; default: :func:`geom_labels`, the
        project's scene's naming."""
        ensure_jit_warm()  # see pose6daug.sim.jit: no numba compilation once a context exists
        from mujoco.rendering.classic.gl_context import GLContext

        self.model, self.width, self.height = model, width, height
        self.cameras = dict(cameras)
        self.cam_ids = {}
        for name, mj_name in self.cameras.items():
            cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, mj_name)
            if cid < 0:
                known = [model.camera(i).name for i in range(model.ncam)]
                raise ValueError(f"camera {name!r}: no MuJoCo camera {mj_name!r}; the model has {known}")
            self.cam_ids[name] = cid
        # No multisampling: resolving a multisampled depth buffer keeps one sample per pixel, off the pixel centre
        # (measured here: 2-3 mm of depth error at 1 m on oblique surfaces, with robosuite's default of 4 samples),
        # and averaging segmentation colours at edges would invent ids.  Without it, depth and labels are exact at
        # pixel centres, which is what reprojection and compositing rely on.
        model.vis.quality.offsamples = 0
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        self._gl = GLContext(width, height)
        self._gl.make_current()
        self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._con)
        self._con.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._scene = mujoco.MjvScene(model, maxgeom=2000)
        # Each shadow-casting light and each reflective surface re-renders the whole scene (180k mesh faces
        # here); on a software rasteriser that is most of the cost.
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
        self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = reflections
        self._opt = mujoco.MjvOption()
        self._opt.geomgroup[:] = [0, 1, 1, 0, 0, 0]  # visual geoms only, as robosuite renders
        self._opt.sitegroup[:] = 0  # no site markers (grip-site cylinders) in the images
        self._cam = mujoco.MjvCamera()
        self._cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._labels = geom_labels(model) if labels is None else np.asarray(labels, np.uint8)
        extent = model.stat.extent
        self._near, self._far = model.vis.map.znear * extent, model.vis.map.zfar * extent

    def intrinsics(self) -> dict[str, np.ndarray]:
        return {
            n: intrinsics_from_fovy(self.model.cam_fovy[c], self.width, self.height)
            for n, c in self.cam_ids.items()
        }

    def extrinsics(self, data: mujoco.MjData) -> dict[str, np.ndarray]:
        """``T_cam_world`` (4, 4), OpenCV convention, of every camera for the current ``data`` (after forward)."""
        return {n: T_cam_world_from_mujoco(data.cam_xpos[c], data.cam_xmat[c]) for n, c in self.cam_ids.items()}

    def _linear_depth(self, zbuf: np.ndarray) -> np.ndarray:
        # Same mapping as mujoco.Renderer for mjDEPTH_ZEROFAR: z-buffer value -> distance along the camera axis.
        f, n = np.float64(self._far), np.float64(self._near)
        c = -0.5 * (-(f + n) / (f - n)) - 0.5
        d = -0.5 * (-(2.0 * f * n) / (f - n))
        return (d / (zbuf.astype(np.float64) + c)).astype(np.float32)

    def render(
        self, data: mujoco.MjData, segmentation: bool = True, depth: bool = True, cameras=None
    ) -> dict[str, tuple]:
        """Per camera (``cameras``: all by default) ``(rgb, depth_m or None, seg or None)``; a policy in the loop
        needs only RGB."""
        self._gl.make_current()
        h, w = self.height, self.width
        out = {}
        for name in self.cam_ids if cameras is None else cameras:
            cid = self.cam_ids[name]
            self._cam.fixedcamid = cid
            mujoco.mjv_updateScene(
                self.model, data, self._opt, None, self._cam, mujoco.mjtCatBit.mjCAT_ALL, self._scene
            )
            rgb = np.empty((h, w, 3), np.uint8)
            zbuf = np.empty((h, w), np.float32) if depth else None
            mujoco.mjr_render(self._rect, self._scene, self._con)
            mujoco.mjr_readPixels(rgb, zbuf, self._rect, self._con)
            seg = None
            if segmentation:
                # ids need no shadow maps or reflections: each would re-render the whole scene once more
                flags = {
                    f: self._scene.flags[f]
                    for f in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION)
                }
                for f in flags:
                    self._scene.flags[f] = False
                self._scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
                self._scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
                ids = np.empty((h, w, 3), np.uint8)
                mujoco.mjr_render(self._rect, self._scene, self._con)
                mujoco.mjr_readPixels(ids, None, self._rect, self._con)
                self._scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = False
                self._scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = False
                for f, v in flags.items():
                    self._scene.flags[f] = v
                seg = np.flipud(self._decode_labels(ids))
            out[name] = (np.flipud(rgb), np.flipud(self._linear_depth(zbuf)) if depth else None, seg)
        return out

    def _decode_labels(self, ids: np.ndarray) -> np.ndarray:
        segid = (
            ids[..., 0].astype(np.int32)
            + (ids[..., 1].astype(np.int32) << 8)
            + (ids[..., 2].astype(np.int32) << 16)
        )
        n = self._scene.ngeom
        table = np.zeros(n + 1, np.uint8)  # segid 0: nothing drawn
        for i in range(n):
            g = self._scene.geoms[i]
            if g.segid >= 0 and g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                table[g.segid + 1] = self._labels[g.objid]
        return table[np.clip(segid, 0, n)]

    def close(self) -> None:
        if self._con is not None:
            self._con.free()
            self._gl.free()
            self._con = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
