"""Load a library object into MuJoCo through robosuite's object API, drop it on a plane, render a thumbnail."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pose6daug.core import runtime


def load_xml_object(mjcf: Path, name: str):
    """The library object as a robosuite ``MujocoXMLObject`` with a free joint."""
    from robosuite.models.objects import MujocoXMLObject

    return MujocoXMLObject(
        str(mjcf),
        name=name,
        joints=[dict(type="free", damping="0.0005")],
        obj_type="all",
        duplicate_collision_geoms=False,
    )


def drop_test_and_thumbnail(
    mjcf: Path, thumb_path: Path, height_m: float, seconds: float = 1.5, size: int = 160
) -> dict:
    """Drop the object from 1 cm onto a plane; report whether it settled upright; save a rendered thumbnail."""
    runtime.configure_gl()
    import mujoco
    from PIL import Image
    from robosuite.models.world import MujocoWorldBase
    from robosuite.utils.mjcf_utils import new_element

    world = MujocoWorldBase()
    world.asset.append(
        new_element(
            "texture",
            name="grid",
            type="2d",
            builtin="checker",
            rgb1=".85 .85 .85",
            rgb2=".7 .7 .7",
            width="64",
            height="64",
        )
    )
    world.asset.append(new_element("material", name="grid", texture="grid", texrepeat="8 8"))
    world.worldbody.append(new_element("geom", name="floor", type="plane", size="1 1 0.1", material="grid"))
    world.worldbody.append(
        new_element("light", name="sun", pos="0.3 -0.3 1.0", dir="-0.3 0.3 -1", directional="true")
    )
    obj = load_xml_object(mjcf, "obj")
    world.merge_assets(obj)
    world.worldbody.append(obj.get_obj())
    model = mujoco.MjModel.from_xml_string(world.get_xml())
    data = mujoco.MjData(model)
    joint = model.joint("obj_joint0")
    adr = joint.qposadr[0]
    data.qpos[adr : adr + 7] = [0, 0, 0.01, 1, 0, 0, 0]
    mujoco.mj_forward(model, data)
    for _ in range(int(seconds / model.opt.timestep)):
        mujoco.mj_step(model, data)
    body = model.body(obj.root_body)
    z_axis = data.xmat[body.id].reshape(3, 3)[:, 2]
    tilt_deg = float(np.rad2deg(np.arccos(np.clip(z_axis[2], -1, 1))))
    height = float(data.xpos[body.id][2])
    speed = float(np.linalg.norm(data.qvel[joint.dofadr[0] : joint.dofadr[0] + 3]))
    drift = float(np.linalg.norm(data.xpos[body.id][:2]))
    result = {
        "rest_height_m": height,
        "tilt_deg": tilt_deg,
        "speed_m_s": speed,
        "drift_m": drift,
        "settled": bool(abs(height) < 0.005 and tilt_deg < 5.0 and speed < 0.01 and drift < 0.01),
    }

    top = height_m
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [data.xpos[body.id][0], data.xpos[body.id][1], top / 2]
    cam.distance, cam.azimuth, cam.elevation = 0.15 + 2.2 * max(top, 0.05), 135.0, -25.0
    with mujoco.Renderer(model, size, size) as renderer:
        renderer.update_scene(data, cam)
        Image.fromarray(renderer.render()).save(thumb_path)
    return result
