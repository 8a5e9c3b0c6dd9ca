"""The Panda gripper's geometry in a simulator state: finger-pad points and the finger-closing axis.

The poses stage records both with the episode, so the swap and the quality checks need no simulator.
"""

from __future__ import annotations

import numpy as np

PAD_GEOMS = ("gripper0_right_finger1_pad_collision", "gripper0_right_finger2_pad_collision")


def pad_points(env, states: np.ndarray, n: int = 4) -> np.ndarray:
    """Points (world) on the two finger pads of the Panda gripper, ``(T, 2 * n**3, 3)``, in recorded simulator
    states ``(T, n_state)``."""
    model, data = env.sim.model._model, env.sim.data._data
    g = np.linspace(-1, 1, n)
    grid = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    gids = [model.geom(name).id for name in PAD_GEOMS]
    out = np.empty((len(states), 2 * len(grid), 3))
    for t, state in enumerate(states):
        env.sim.set_state_from_flattened(state)
        env.sim.forward()
        out[t] = np.concatenate(
            [data.geom_xpos[i] + (grid * model.geom_size[i]) @ data.geom_xmat[i].reshape(3, 3).T for i in gids]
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
