"""Read a robosuite, robomimic or MimicGen demonstration file (HDF5; the layout: :mod:`pose6daug.sources.hdf5`)
without a simulator: which demos it has, its env args, one demo's states, actions, model XML and MimicGen's
datagen info, each checked, errors naming the file and the field."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def list_demos(path) -> list[str]:
    """The demos of an HDF5 file (``data/<demo>`` groups), in natural order (demo_2 before demo_10)."""
    import h5py

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: HDF5 file not found")
    with h5py.File(path, "r") as f:
        if "data" not in f:
            raise ValueError(f"{path}: no 'data' group (not a robosuite / robomimic demonstration file)")
        names = [k for k in f["data"] if isinstance(f["data"][k], h5py.Group)]
    return sorted(names, key=lambda n: (len(n), n))


def env_args(attrs, path) -> tuple[str, dict]:
    """``(env_name, env_kwargs)`` from the ``data`` attributes: robomimic's ``env_args`` or robosuite's ``env`` +
    ``env_info``."""
    if "env_args" in attrs:
        try:
            args = json.loads(attrs["env_args"])
            return args["env_name"], dict(args.get("env_kwargs") or {})
        except (json.JSONDecodeError, KeyError, TypeError) as e:
            raise ValueError(f"{path}: data.attrs['env_args'] is not robomimic's env args JSON ({e})") from None
    if "env" in attrs:
        info = {}
        if "env_info" in attrs:
            try:
                info = json.loads(attrs["env_info"])
            except json.JSONDecodeError as e:
                raise ValueError(f"{path}: data.attrs['env_info'] is not JSON ({e})") from None
        info.pop("env_name", None)
        return str(attrs["env"]), info
    raise ValueError(
        f"{path}: data has no env args (attribute 'env_args' as robomimic writes it, or 'env' and 'env_info' as "
        f"robosuite's collection script does)"
    )


def read_demo(path, demo: str) -> dict:
    """Everything the import reads from the file for one demo, checked (errors name the file and the field)."""
    import h5py

    path = Path(path)
    demos = list_demos(path)
    with h5py.File(path, "r") as f:
        name, kwargs = env_args(f["data"].attrs, path)
        if demo not in demos:
            raise ValueError(
                f"{path}: no demo data/{demo}; the file has {demos[:10]}{' ...' if len(demos) > 10 else ''}"
            )
        g = f["data"][demo]
        if "model_file" not in g.attrs:
            raise ValueError(f"{path}: data/{demo} has no attribute 'model_file' (the MJCF its states belong to)")
        for key in ("states", "actions"):
            if key not in g:
                raise ValueError(f"{path}: data/{demo} has no dataset {key!r}")
        states, actions = np.asarray(g["states"], np.float64), np.asarray(g["actions"], np.float64)
        if states.ndim != 2 or actions.ndim != 2 or len(states) != len(actions) or not len(states):
            raise ValueError(
                f"{path}: data/{demo}: 'states' {states.shape} and 'actions' {actions.shape} must be (T, n) and "
                "(T, a) with the same T > 0"
            )
        datagen = None
        if "datagen_info" in g:
            d = g["datagen_info"]
            datagen = {
                "gripper_action": np.asarray(d["gripper_action"]).reshape(len(states), -1)
                if "gripper_action" in d
                else None,
                "objects": list(d["object_poses"]) if "object_poses" in d else [],
                "subtasks": {
                    k: np.asarray(d["subtask_term_signals"][k]).reshape(-1)
                    for k in d.get("subtask_term_signals", {})
                },
            }
        xml = g.attrs["model_file"]
    xml = xml.decode() if isinstance(xml, bytes) else str(xml)
    return {
        "env_name": name,
        "env_kwargs": kwargs,
        "xml": xml,
        "states": states,
        "actions": actions,
        "datagen": datagen,
    }
