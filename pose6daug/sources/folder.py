"""Import an episode folder in the contract (DESIGN.md section 3) made elsewhere: any simulator, or a calibrated
real RGB-D rig with masks (rule ``import_episode``).  It is validated on the way in, every error naming the file and
the field, and copied as it is into ``results/episodes/{ep}``.  Its ``meta.json`` needs only what the contract asks
for: the episode's id is the workflow's (the config's key), and the import's ``source`` record keeps whatever the
folder says of its source (``source.original``).  What it lacks has documented defaults downstream: no ``gripper.npz``, the Panda gripper about
``T_world_eef``; no ``supports``, the surface under the object estimated from depth; no ``sim_state``, no replay.

    python -m pose6daug.sources.folder --spec '{"episode": "lab0", "path": "/data/rig/episode_0"}' --out results/episodes/lab0
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

from pose6daug.core import cli
from pose6daug.core.contract import GRIPPER_FILE, load_episode
from pose6daug.core.io_utils import atomic, read_json, write_json

KNOWN_FILES = {"meta.json", "cameras.npz", "trajectory.parquet", "object_mesh.glb", GRIPPER_FILE, "preview.mp4",
               "source_model.xml", "frames"}  # fmt: skip


def imported_meta(path, episode: str, category: str | None = None) -> dict:
    """The folder's ``meta.json`` as the import writes it: the workflow's episode id, the object category given in
    the config (else the folder's), and a ``source`` record of where it came from (with what the folder said of
    its source, any JSON value, as ``source.original``)."""
    path = Path(path)
    meta = read_json(path / "meta.json")
    if not isinstance(meta, dict):
        raise ValueError(f"{path / 'meta.json'}: must hold a JSON object, got {type(meta).__name__}")
    source = {"kind": "folder", "path": str(path.resolve()), "episode": meta.get("episode")}
    if "source" in meta:  # whatever the folder says of its source, kept as it is
        source["original"] = meta.get("source")
    meta = dict(meta, episode=episode, source=source)
    if category:
        meta["object_category"] = category
    return meta


def check_folder(path, meta: dict | None = None) -> None:
    """Everything :func:`~pose6daug.core.contract.load_episode` checks (of ``meta``, the completed ``meta.json``,
    where given), plus: every file under ``frames/`` is a camera that ``meta.json`` lists, and the object mesh
    loads."""
    import trimesh

    path = Path(path)
    ep = load_episode(path, meta=meta)  # validates meta, cameras, trajectory and every listed camera's frames
    extra = sorted(p.name for p in (path / "frames").iterdir() if p.stem not in ep.cameras)
    if extra:
        raise ValueError(f"{path}/frames: {extra} are not cameras that meta.json lists ({ep.cameras})")
    mesh_path = path / "object_mesh.glb"
    if not mesh_path.exists():
        raise ValueError(f"{mesh_path}: file not found (the object's mesh in the frame T_world_obj refers to)")
    try:
        mesh = trimesh.load(mesh_path, force="mesh")
    except Exception as e:  # noqa: BLE001 - trimesh raises many kinds on a bad file
        raise ValueError(f"{mesh_path}: cannot be read as a mesh ({e})") from None
    if not len(getattr(mesh, "faces", [])):
        raise ValueError(f"{mesh_path}: the mesh has no faces")


def import_folder(episode: str, path, out_dir, category: str | None = None) -> dict:
    """Validate ``path`` and copy it to ``out_dir`` (atomically: nothing is written when it is invalid)."""
    path = Path(path)
    meta = imported_meta(path, episode, category)
    check_folder(path, meta)
    with atomic(out_dir, folder=True) as tmp:
        for p in path.iterdir():
            if p.name not in KNOWN_FILES:
                continue
            (shutil.copytree if p.is_dir() else shutil.copyfile)(p, tmp / p.name)
        write_json(tmp / "meta.json", meta)
    return meta


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--spec", required=True, help="JSON: {episode, path, object_category} (what the workflow passes)"
    )
    ap.add_argument("--out", required=True)
    args = ap.parse_args(argv)
    spec = json.loads(args.spec)
    for key in ("episode", "path"):
        if not isinstance(spec.get(key), str):
            raise ValueError(f"--spec: field {key!r} missing or not a string")
    import_folder(spec["episode"], spec["path"], args.out, spec.get("object_category") or "")
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
