"""The files of an augmented episode (any method that edits frames): the source layout plus previews."""

from __future__ import annotations

from pathlib import Path

from pose6daug.core.contract import Episode, write_episode_files
from pose6daug.swap.composite import contact_sheet


def augmented_meta(ep, target, vertices, seed: int, method: str) -> dict:
    meta = dict(ep.meta)
    meta.update(
        {
            "episode": f"{ep.meta['episode']}/{target.id}/{seed}",
            "object_id": target.id,
            "object_category": target.category,
            "object_split": target.split,
            "object_dims_m": (vertices.max(0) - vertices.min(0)).tolist(),
            "augmented": True,
            "method": method,
            "source_episode": ep.meta["episode"],
            "source_object_id": ep.meta["object_id"],
            "sim_state_describes": "the source episode (with the source object)",
        }
    )
    return meta


def write_augmented_files(
    tmp: Path, ep, meta: dict, frames: dict, traj, target_mesh, preview: bool = True
) -> None:
    """The episode files of an augmented episode (source layout, the target mesh as ``object_mesh.glb``), a
    preview of original and augmented views side by side (unless ``preview`` is false), and the contact sheet,
    into the folder ``tmp``."""

    glb = tmp / ".target.glb"
    target_mesh.export(glb)
    original = {c: ep.frames[c].rgb for c in ep.cameras}
    augmented = {c: frames[c].rgb for c in ep.cameras}
    views = list(original.values()) + list(augmented.values()) if preview else None
    episode = Episode(None, meta, ep.K, ep.T_cam_world, frames, traj, ep.gripper)  # the source's robot states
    write_episode_files(tmp, episode, glb, preview_views=views, preview=preview)
    glb.unlink()
    # zlib level 1: a quarter of the default's CPU for 10% more bytes
    contact_sheet(original, augmented, ep.cameras).save(tmp / "contact_sheet.png", compress_level=1)
