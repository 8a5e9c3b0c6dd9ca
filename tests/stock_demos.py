"""Demonstrations of robosuite's stock tasks, recorded with a scripted grasp through robosuite's own collection
path: its ``DataCollectionWrapper`` writes the states, actions and model XML of each episode, and
``gather_demonstrations_as_hdf5`` (from its ``collect_human_demonstrations`` script) writes the HDF5 file, keeping
the successful ones, exactly as a person with a SpaceMouse would have made it.  The tests import these files; the
import benchmark times them.  The project's own scene and expert play no part.

    python -m tests.stock_demos --env Lift --seeds 0 1 --out demos/lift
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from pose6daug.core import runtime

runtime.configure_gl()  # before robosuite imports mujoco

GAIN = 12.0  # OSC_POSE delta command per metre of position error


class ScriptedGrasp:
    """Waypoints for the grip site, top-down: above the object, down to it, close, lift, then (PickPlace) carry over
    the target bin, lower and open, or (Stack) carry cubeA over cubeB, lower it onto cubeB and open."""

    def __init__(self, env):
        self.env, self.phase, self.t = env, 0, 0
        self.stack = hasattr(env, "cubeB_body_id")
        self.pick_place = hasattr(env, "target_bin_placements") or self.stack

    def _object_pos(self) -> np.ndarray:
        env = self.env
        if self.stack:
            body = env.cubeA_body_id
        elif hasattr(env, "cube_body_id"):
            body = env.cube_body_id
        else:
            body = env.obj_body_id[env.objects[env.object_id].name]
        return np.array(env.sim.data.body_xpos[body])

    def _goal(self) -> tuple[np.ndarray, float]:
        """Where to let go: the goal's (x, y) and the grip site's height there."""
        env = self.env
        if self.stack:  # cubeA's centre (where the grip site holds it) one cube height above cubeB's top
            b = np.array(env.sim.data.body_xpos[env.cubeB_body_id])
            return b[:2], b[2] + env.cubeB.size[2] + env.cubeA.size[2] + 0.008
        return env.target_bin_placements[env.object_id][:2], env.bin2_pos[2] + 0.12

    def act(self) -> np.ndarray | None:
        env = self.env
        eef = np.array(env.sim.data.site_xpos[env.robots[0].eef_site_id["right"]])
        obj = self._object_pos()
        self.t += 1
        if self.phase == 0:  # above the object
            target, grip = obj + [0, 0, 0.10], -1
            if np.linalg.norm(target - eef) < 0.01:
                self.phase, self.t = 1, 0
        elif self.phase == 1:  # down to it
            target, grip = obj + [0, 0, -0.005], -1
            if np.linalg.norm(target - eef) < 0.006 or self.t > 60:
                self.phase, self.t = 2, 0
        elif self.phase == 2:  # close
            target, grip = eef, 1
            if self.t > 12:
                self.phase, self.t, self.lift_from = 3, 0, eef.copy()
        elif self.phase == 3:  # lift
            top = self._goal()[1] + 0.12 if self.pick_place else self.lift_from[2] + 0.12
            target, grip = np.r_[self.lift_from[:2], top], 1
            if abs(target[2] - eef[2]) < 0.01:
                if not self.pick_place:
                    return None
                self.phase, self.t = 4, 0
        elif self.phase == 4:  # over the goal
            goal, _ = self._goal()
            target, grip = np.r_[goal, eef[2]], 1
            if np.linalg.norm(target[:2] - eef[:2]) < (0.004 if self.stack else 0.01):
                self.phase, self.t = 5, 0
        elif self.phase == 5:  # lower
            goal, z = self._goal()
            target, grip = np.r_[goal, z], 1
            if abs(target[2] - eef[2]) < (0.004 if self.stack else 0.01) or self.t > 80:
                self.phase, self.t = 6, 0
        elif self.phase == 6:  # open and rise
            target, grip = eef + [0, 0, 0.01 if self.t > 10 else 0.0], -1
            if self.t > 25:
                return None
        else:
            return None
        action = np.zeros(7)
        action[:3] = np.clip(GAIN * (target - eef), -1, 1)
        action[6] = grip
        return action


def controller() -> dict:
    from robosuite.controllers import load_composite_controller_config

    return load_composite_controller_config(controller="BASIC")


def make_stock_env(env_name: str, seed: int, robot: str = "Panda", gripper: str | None = None):
    import robosuite as suite

    return suite.make(
        env_name,
        robots=robot,
        **({"gripper_types": gripper} if gripper else {}),
        controller_configs=controller(),
        has_renderer=False,
        has_offscreen_renderer=False,
        use_camera_obs=False,
        control_freq=20,
        horizon=400,
        ignore_done=True,
        seed=seed,
    )


def record(
    env_name: str,
    seeds: list[int],
    out_dir,
    max_steps: int = 400,
    robot: str = "Panda",
    gripper: str | None = None,
) -> Path:
    """Record one scripted demonstration per seed of ``env_name`` through robosuite's collection path; returns
    the ``demo.hdf5`` that ``gather_demonstrations_as_hdf5`` wrote in ``out_dir`` (the successful demos).
    ``robot``, ``gripper``: robosuite's robot and gripper type (default: its Panda and the Panda gripper)."""
    from robosuite.scripts.collect_human_demonstrations import gather_demonstrations_as_hdf5
    from robosuite.wrappers import DataCollectionWrapper

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as raw:
        for seed in seeds:
            base = make_stock_env(env_name, seed, robot, gripper)
            env = DataCollectionWrapper(base, raw)
            env.reset()
            expert = ScriptedGrasp(base)
            for _ in range(max_steps):
                action = expert.act()
                if action is None:
                    break
                env.step(action)
            for _ in range(5):  # settle (the collection script keeps stepping until success holds)
                env.step(np.r_[np.zeros(6), -1.0 if expert.pick_place else 1.0])
            env.close()
        # env_info as the collection script writes it
        info = {"env_name": env_name, "robots": [robot], "controller_configs": controller()}
        if gripper:
            info["gripper_types"] = gripper
        gather_demonstrations_as_hdf5(raw, str(out_dir), json.dumps(info))
    return out_dir / "demo.hdf5"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--env", required=True, help="a robosuite environment (Lift, PickPlaceCan)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--robot", default="Panda")
    ap.add_argument("--gripper", default=None, help="a robosuite gripper type (e.g. Robotiq140Gripper)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    print(record(args.env, args.seeds, args.out, robot=args.robot, gripper=args.gripper))
    return 0


if __name__ == "__main__":
    sys.exit(main())
