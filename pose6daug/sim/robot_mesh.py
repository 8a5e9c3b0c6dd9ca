"""Low-polygon visual meshes of the robot (``scene.geometry.robot_visual: lowpoly``).

On the software rasteriser the robot's visual meshes (about 168k faces: arm, gripper, pedestal) are most of a render
pass (benchmarks/bench_render.py).  :func:`use_lowpoly_visuals` points every mesh asset of a robosuite robot model
that only visual geoms use (``contype = conaffinity = 0``) to a quadric decimation of it (Open3D), with a face budget
shared among them (:func:`face_budget`).  Collision meshes, materials and inertias (robosuite counts
only collision geoms, ``inertiagrouprange 0 0``) stay as they are: the physics is bit-identical.

Decimated meshes are cached as OBJ files in ``$POSE6DAUG_MESH_CACHE``, else ``$XDG_CACHE_HOME/pose6daug/robot_meshes``
(``~/.cache/pose6daug/robot_meshes``), named by a hash of the source file's bytes, the target face count and the
Open3D version.  Decimation is deterministic; files are written to a temporary name and renamed, so parallel jobs
that miss at once write the same bytes and never read a partial file.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import os
import re
import struct
from pathlib import Path

import numpy as np

from pose6daug.core.io_utils import atomic

MIN_FACES = 12  # no mesh is decimated below this
_VERSION = 1  # bump when the decimation recipe changes


def cache_dir() -> Path:
    if os.environ.get("POSE6DAUG_MESH_CACHE"):
        return Path(os.environ["POSE6DAUG_MESH_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "pose6daug" / "robot_meshes"


def visual_meshes(model) -> dict[str, object]:
    """Mesh assets (name: ``<mesh>`` element) of a robosuite XML model used by visual geoms only."""
    visual, other = set(), set()
    for g in model.worldbody.iter("geom"):
        if g.get("mesh") is not None:
            is_visual = g.get("contype") == "0" and g.get("conaffinity") == "0"
            (visual if is_visual else other).add(g.get("mesh"))
    return {
        m.get("name"): m for m in model.asset.iter("mesh") if m.get("name") in visual - other and m.get("file")
    }


def source_faces(path: str | Path) -> int:
    """Triangle count of an OBJ or STL file, without loading it."""
    data = Path(path).read_bytes()
    if str(path).lower().endswith(".stl"):
        if data[:5].lower() == b"solid" and b"facet" in data[:1000]:
            return data.count(b"facet normal")
        return struct.unpack_from("<I", data, 80)[0]
    # a face line "f v1 v2 ... vn" is n - 2 triangles: its tokens less 3, summed in C over the joined lines
    lines = re.findall(rb"(?m)^f[ \t][^\r\n]*", data)
    return len(b" ".join(lines).split()) - 3 * len(lines)


def face_budget(counts: dict[str, int], total: int) -> dict[str, int]:
    """Target faces per mesh, summing to at most ``total`` (if ``total`` allows ``MIN_FACES`` per mesh), in proportion
    to the square root of the source counts (shares in proportion to the counts leave the small, finely tessellated
    parts, the fingers, a handful of faces), never above the source count."""
    out, left = {}, total
    items = sorted(counts.items(), key=lambda kv: (kv[1], kv[0]))  # small first: what they do not use goes on
    rest = sum(np.sqrt(n) for _, n in items)
    for name, n in items:
        out[name] = min(n, max(int(left * np.sqrt(n) / rest), MIN_FACES))
        left, rest = left - out[name], rest - np.sqrt(n)
    return out


def _decimate(src: Path, faces: int) -> tuple[np.ndarray, np.ndarray]:
    import open3d as o3d  # only on a cache miss

    read = o3d.io.read_triangle_mesh(str(src))
    mesh = o3d.geometry.TriangleMesh(read.vertices, read.triangles)  # positions only: normals and uvs would split
    mesh.remove_duplicated_vertices()  # the OBJ exports repeat a vertex per corner: weld them, or nothing collapses
    mesh.remove_degenerate_triangles()
    if len(mesh.triangles) > faces:
        mesh = mesh.simplify_quadric_decimation(target_number_of_triangles=faces)
        mesh.remove_degenerate_triangles()
    mesh.remove_unreferenced_vertices()
    return np.asarray(mesh.vertices), np.asarray(mesh.triangles)


@functools.cache
def _open3d_version() -> str:
    for dist in ("open3d-cpu", "open3d"):  # the project pins open3d-cpu
        try:
            return importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            pass
    raise ModuleNotFoundError("open3d (or open3d-cpu) is needed for robot_visual: lowpoly")


def decimated_mesh(src: str | Path, faces: int, cache: Path | None = None) -> Path:
    """Path of ``src`` decimated to at most ``faces`` triangles (an OBJ file in the cache, made on a miss)."""
    src = Path(src)
    h = hashlib.sha256(src.read_bytes())
    h.update(f"|{faces}|{_VERSION}|open3d {_open3d_version()}".encode())
    cache = Path(cache) if cache is not None else cache_dir()
    out = cache / f"{src.stem}-{faces}-{h.hexdigest()[:16]}.obj"
    if out.exists():
        return out
    v, f = _decimate(src, faces)
    text = "".join(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in v)
    text += "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f)
    with atomic(out) as tmp:  # concurrent jobs may fill the shared cache at once
        tmp.write_text(text)
    return out


def use_lowpoly_visuals(model, faces: int, cache: Path | None = None) -> dict[str, int]:
    """Point the visual-only meshes of ``model`` (a robosuite robot model) at decimations sharing ``faces`` faces;
    returns the target faces per mesh."""
    return _point_to_decimations(visual_meshes(model), faces, cache)


def use_lowpoly_visuals_xml(
    root, faces: int, prefixes: tuple[str, ...], cache: Path | None = None
) -> dict[str, int]:
    """:func:`use_lowpoly_visuals` for a whole model's XML (``root``: its ``<mujoco>`` element, edited in place), as
    an imported episode's model comes: only the meshes that the robot's bodies (names starting with ``prefixes``)
    use, and only as visual geoms, are decimated; the objects' and fixtures' meshes stay as they are."""
    robot, other = set(), set()
    for body in root.iter("body"):
        is_robot = (body.get("name") or "").startswith(prefixes)
        for g in body.findall("geom"):
            if g.get("mesh") is None:
                continue
            visual = g.get("contype") == "0" and g.get("conaffinity") == "0"
            (robot if is_robot and visual else other).add(g.get("mesh"))
    meshes = {m.get("name"): m for m in root.iter("mesh") if m.get("name") in robot - other and m.get("file")}
    return _point_to_decimations(meshes, faces, cache)


def _point_to_decimations(meshes: dict, faces: int, cache: Path | None) -> dict[str, int]:
    """Point each ``<mesh>`` element of ``meshes`` (name: element) at its decimation, the ``faces`` budget shared
    among them (:func:`face_budget`); returns the target faces per mesh."""
    counts = {name: source_faces(m.get("file")) for name, m in meshes.items()}
    budget = face_budget(counts, faces)
    for name, m in meshes.items():
        if budget[name] < counts[name]:
            m.set("file", str(decimated_mesh(m.get("file"), budget[name], cache)))
    return budget
