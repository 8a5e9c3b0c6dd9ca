"""Build, write and load object-library entries (``results/objects/{obj}/``, DESIGN.md section 3).

An entry holds the mesh in the canonical frame (origin at the bottom centre of the bounding box, z up) as
``mesh.obj`` + ``texture.png`` (what MuJoCo loads) and ``mesh.glb`` (one file for other readers), ``object.xml``
(a robosuite ``MujocoXMLObject`` whose body frame *is* the canonical frame, so ``T_body_canon`` is the identity),
``info.json`` and a ``thumb.png`` rendered by MuJoCo after a drop test on a plane.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pose6daug.core.io_utils import atomic, read_json, write_json
from pose6daug.objects import procedural
from pose6daug.objects.meshes import TexturedMesh

ID_PATTERN = re.compile(r"^[A-Za-z0-9_-]+$")

# robosuite's graspable assets: mesh file, texture file, the scale robosuite's XML applies, category and split.
ROBOSUITE_ASSETS = {
    "bottle": dict(mesh="bottle.obj", texture="glass.png", scale=(1.0, 1.0, 1.0), category="bottle", split="id"),
    "can": dict(mesh="can.obj", texture="soda.png", scale=(1.0, 1.0, 1.0), category="can", split="id"),
    "cereal": dict(mesh="cereal.obj", texture="cereal.png", scale=(1.0, 1.0, 1.0), category="box", split="id"),
    "lemon": dict(mesh="lemon.obj", texture="lemon.png", scale=(1.5, 1.0, 1.0), category="fruit", split="id"),
    "milk": dict(mesh="milk.obj", texture="ceramic.png", scale=(0.9, 0.9, 0.9), category="box", split="ood"),
    "bread": dict(mesh="bread.obj", texture="bread.png", scale=(0.8, 0.8, 0.8), category="bread", split="ood"),
}


def library_specs(objects_cfg: dict) -> dict[str, dict]:
    """All object specs of a library config (the ``objects`` section), keyed by object id, in a stable order."""
    phys = {k: objects_cfg[k] for k in ("density_kg_m3", "mass_range_kg", "friction")}
    specs: dict[str, dict] = {}
    for name in objects_cfg["robosuite_assets"]:
        if name not in ROBOSUITE_ASSETS:
            raise ValueError(
                f"objects.robosuite_assets: unknown asset {name!r}; known: {sorted(ROBOSUITE_ASSETS)}"
            )
        a = ROBOSUITE_ASSETS[name]
        specs[f"rs_{name}"] = dict(
            id=f"rs_{name}", source="robosuite", asset=name, category=a["category"], split=a["split"], **phys
        )
    for obj_id, m in objects_cfg.get("meshes", {}).items():
        if obj_id in specs:
            raise ValueError(f"objects.meshes.{obj_id}: id already taken by a robosuite asset")
        specs[obj_id] = dict(
            id=obj_id, source="file", file=m["file"], category=m["category"], split=m.get("split", "ood"),
            scale=float(m.get("scale", 1.0)), color=list(m.get("color", [180, 180, 180])),
            max_faces=int(objects_cfg.get("max_faces", 200000)), **phys,
        )  # fmt: skip
    proc = objects_cfg["procedural"]
    n, n_ood = proc["per_category"], proc["ood_per_category"]
    if n_ood > n:
        raise ValueError(f"objects.procedural.ood_per_category ({n_ood}) exceeds per_category ({n})")
    for category in proc["categories"]:
        for k in range(n):
            obj_id = f"{category}_{k}"
            if obj_id in specs:
                raise ValueError(f"objects.meshes.{obj_id}: id already taken by a procedural instance")
            specs[obj_id] = dict(
                id=obj_id,
                source="procedural",
                category=category,
                split="ood" if k >= n - n_ood else "id",
                seed=int(proc["seed"]) * 1000 + k,
                **phys,
            )
    return specs


def _robosuite_mesh(asset: str) -> tuple[TexturedMesh, np.ndarray, dict]:
    import robosuite
    import trimesh
    from PIL import Image

    a = ROBOSUITE_ASSETS[asset]
    root = Path(robosuite.__file__).parent / "models" / "assets"
    mesh_path, tex_path = root / "objects" / "meshes" / a["mesh"], root / "textures" / a["texture"]
    tm = trimesh.load(mesh_path, force="mesh", process=False)
    uv = getattr(tm.visual, "uv", None)
    if uv is None or len(uv) != len(tm.vertices):
        raise ValueError(f"{mesh_path}: mesh has no per-vertex texture coordinates")
    vertices = np.asarray(tm.vertices, float) * np.asarray(a["scale"])
    mesh = TexturedMesh(vertices, np.asarray(tm.faces, np.int64), np.mod(np.asarray(uv, float), 1.0))
    texture = np.asarray(Image.open(tex_path).convert("RGB").resize((procedural.TEXTURE_SIZE,) * 2))
    return mesh, texture, {"mesh_file": str(mesh_path.relative_to(root.parent.parent)), "scale": list(a["scale"])}


GRASPABLE_M = (0.01, 0.5)  # extent bounds of a library object, metres


def _file_mesh(spec: dict) -> tuple[TexturedMesh, np.ndarray, dict]:
    """A user's mesh file (``objects.meshes``), validated: readable, triangles, finite, at most ``max_faces``,
    a graspable size after ``scale``; its texture if it has one, else a uniform ``color``.  It need not be closed (a
    cup without a lid, a scan with holes): MuJoCo collides with its convex hull (``object.xml``), and so do the
    mass and the swap's penetration check (``pose6daug.swap.grasp.penetration_depths``)."""
    import hashlib

    path = Path(spec["file"])
    if path.exists() and path.stat().st_size == 0:
        raise ValueError(f"{path}: empty file (objects.meshes.{spec['id']}.file)")
    tm = load_mesh_file(path)
    if len(tm.faces) > spec["max_faces"]:
        raise ValueError(
            f"{path}: {len(tm.faces)} faces, more than objects.max_faces ({spec['max_faces']}); decimate the mesh "
            "first (e.g. open3d's simplify_quadric_decimation)"
        )
    vertices = np.asarray(tm.vertices, float) * spec["scale"]
    dims = vertices.max(0) - vertices.min(0)
    lo, hi = GRASPABLE_M
    if not (np.all(dims >= lo) and dims.max() <= hi):
        raise ValueError(
            f"{path}: extent {np.round(dims, 4).tolist()} m after scale {spec['scale']} is not a graspable object "
            f"(every side {lo}-{hi} m); set objects.meshes.{spec['id']}.scale"
        )
    visual = tm.visual
    uv = getattr(visual, "uv", None)
    material = getattr(visual, "material", None)
    image = getattr(material, "baseColorTexture", None) or getattr(material, "image", None)
    if uv is not None and len(uv) == len(vertices) and image is not None:
        texture = np.asarray(image.convert("RGB").resize((procedural.TEXTURE_SIZE,) * 2))
        uv = np.mod(np.asarray(uv, float), 1.0)
    else:
        texture = np.broadcast_to(np.asarray(spec["color"], np.uint8), (8, 8, 3)).copy()
        uv = np.full((len(vertices), 2), 0.5)
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    mesh = TexturedMesh(vertices, np.asarray(tm.faces, np.int64), uv)
    return mesh, texture, {"kind": "file", "file": str(path), "sha256_16": digest, "scale": spec["scale"]}


def canonicalise(mesh: TexturedMesh) -> tuple[TexturedMesh, np.ndarray]:
    """Move a mesh into the canonical frame; returns it and ``T_canon_mesh``."""
    lo, hi = mesh.bounds
    T_canon_mesh = np.eye(4)
    T_canon_mesh[:3, 3] = [-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]]
    return mesh.transformed(T_canon_mesh), T_canon_mesh


def _physics(mesh: TexturedMesh, spec: dict) -> dict:
    import trimesh

    hull = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True).convex_hull
    lo, hi = spec["mass_range_kg"]
    mass = float(np.clip(hull.volume * spec["density_kg_m3"], lo, hi))
    return {"mass_kg": mass, "friction": list(spec["friction"]), "hull_volume_m3": float(hull.volume)}


def object_xml(obj_id: str, dims: np.ndarray, physics: dict) -> str:
    """robosuite ``MujocoXMLObject`` source: body frame = canonical frame; a visual and a collision geom."""
    fr = " ".join(f"{f:g}" for f in physics["friction"])
    r = 0.5 * float(max(dims[0], dims[1]))
    return f"""<mujoco model="{obj_id}">
  <asset>
    <mesh name="mesh" file="mesh.obj"/>
    <texture name="tex" type="2d" file="texture.png"/>
    <material name="mat" texture="tex" specular="0.2" shininess="0.2"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
        <geom name="visual" type="mesh" mesh="mesh" material="mat" contype="0" conaffinity="0" group="1"/>
        <geom name="collision" type="mesh" mesh="mesh" mass="{physics["mass_kg"]:.6g}" friction="{fr}" condim="6"
              solref="0.01 1" solimp="0.95 0.99 0.001" group="0" rgba="0.5 0.5 0.5 1"/>
      </body>
      <site name="bottom_site" pos="0 0 0" size="0.002" rgba="0 0 0 0"/>
      <site name="top_site" pos="0 0 {dims[2]:.6g}" size="0.002" rgba="0 0 0 0"/>
      <site name="horizontal_radius_site" pos="{r:.6g} {r:.6g} 0" size="0.002" rgba="0 0 0 0"/>
    </body>
  </worldbody>
</mujoco>
"""


def write_obj(path: Path, mesh: TexturedMesh) -> None:
    lines = [f"v {x:.7f} {y:.7f} {z:.7f}" for x, y, z in mesh.vertices]
    lines += [f"vt {u:.7f} {v:.7f}" for u, v in mesh.uv]
    lines += [f"f {a}/{a} {b}/{b} {c}/{c}" for a, b, c in mesh.faces + 1]
    path.write_text("\n".join(lines) + "\n")


def write_glb(path: Path, mesh: TexturedMesh, texture: np.ndarray) -> None:
    import trimesh
    from PIL import Image

    visual = trimesh.visual.TextureVisuals(uv=mesh.uv, image=Image.fromarray(texture))
    trimesh.Trimesh(mesh.vertices, mesh.faces, visual=visual, process=False).export(path)


def build_object(spec: dict, out_dir: str | os.PathLike) -> dict:
    """Generate one library entry into ``out_dir`` (atomically); returns its ``info.json`` content."""
    from PIL import Image

    # lazy: mujoco, which the Snakefile (library_specs) must not import
    from pose6daug.objects.physics_check import drop_test_and_thumbnail

    if not ID_PATTERN.match(spec["id"]):
        raise ValueError(f"object id {spec['id']!r} must match {ID_PATTERN.pattern}")
    if spec["source"] == "robosuite":
        mesh, texture, source = _robosuite_mesh(spec["asset"])
        source = {"kind": "robosuite_asset", "asset": spec["asset"], **source}
    elif spec["source"] == "procedural":
        mesh, texture = procedural.generate(spec["category"], spec["split"], spec["seed"])
        source = {
            "kind": "procedural",
            "generator": f"pose6daug.objects.procedural:{spec['category']}",
            "seed": spec["seed"],
        }
    elif spec["source"] == "file":
        mesh, texture, source = _file_mesh(spec)
    else:
        raise ValueError(f"object {spec['id']}: unknown source {spec['source']!r}")
    mesh, T_canon_mesh = canonicalise(mesh)
    dims = mesh.bounds[1] - mesh.bounds[0]
    physics = _physics(mesh, spec)
    with atomic(out_dir, folder=True) as tmp:
        write_obj(tmp / "mesh.obj", mesh)
        Image.fromarray(texture).save(tmp / "texture.png")
        write_glb(tmp / "mesh.glb", mesh, texture)
        (tmp / "object.xml").write_text(object_xml(spec["id"], dims, physics))
        drop = drop_test_and_thumbnail(tmp / "object.xml", tmp / "thumb.png", float(dims[2]))
        info = {
            "id": spec["id"],
            "category": spec["category"],
            "split": spec["split"],
            "dims_m": [float(d) for d in dims],
            "source": source,
            "T_body_canon": np.eye(4).tolist(),
            "T_canon_mesh": T_canon_mesh.tolist(),
            "physics": physics,
            "drop_test": drop,
            "files": {"mesh": "mesh.obj", "texture": "texture.png", "glb": "mesh.glb", "mjcf": "object.xml"},
        }
        if not drop["settled"]:
            raise RuntimeError(f"object {spec['id']}: failed the drop test: {drop}")
        write_json(tmp / "info.json", info)
    return info


def scaled_physics(base: ObjectInfo, vertices, faces) -> dict:
    """The physics of the library object ``base`` for a mesh derived from it (``vertices``, ``faces``: its
    perturbation and scale baked in): its mass scaled with the convex hull's volume, its friction kept."""
    import trimesh

    physics = dict(read_json(base.dir / "info.json")["physics"])
    hull = trimesh.Trimesh(np.asarray(vertices, float), np.asarray(faces), process=True).convex_hull
    physics["mass_kg"] = float(base.mass_kg * hull.volume / max(physics.get("hull_volume_m3", hull.volume), 1e-12))
    physics["hull_volume_m3"] = float(hull.volume)
    return physics


def entry_from_mesh(mesh, base: ObjectInfo, obj_id: str, out_dir: str | os.PathLike) -> dict:
    """A simulator entry (``object.xml``, ``mesh.obj``, texture, ``info.json``) for a mesh derived from the library
    object ``base`` (e.g. a swap target with its perturbation and scale baked in): body frame = the mesh's frame,
    mass scaled with the convex hull's volume, friction kept.  No drop test: the mesh may be posed arbitrarily."""
    visual = mesh.visual
    image = getattr(getattr(visual, "material", None), "baseColorTexture", None) or getattr(
        getattr(visual, "material", None), "image", None
    )
    if getattr(visual, "uv", None) is None or image is None:
        raise ValueError(f"mesh for {obj_id!r}: a textured mesh (per-vertex UVs and an image) is needed")
    tm = TexturedMesh(np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64), np.asarray(visual.uv))
    physics = scaled_physics(base, tm.vertices, tm.faces)
    lo, hi = tm.bounds
    dims = hi - lo
    with atomic(out_dir, folder=True) as tmp:
        write_obj(tmp / "mesh.obj", tm)
        image.convert("RGB").save(tmp / "texture.png")
        write_glb(tmp / "mesh.glb", tm, np.asarray(image.convert("RGB")))
        (tmp / "object.xml").write_text(object_xml(obj_id, dims, physics))
        info = {
            "id": obj_id,
            "category": base.category,
            "split": base.split,
            "dims_m": [float(d) for d in dims],
            "source": {"kind": "derived", "from": base.id},
            "T_body_canon": np.eye(4).tolist(),
            "physics": physics,
            "files": {"mesh": "mesh.obj", "texture": "texture.png", "glb": "mesh.glb", "mjcf": "object.xml"},
        }
        write_json(tmp / "info.json", info)
    return info


@dataclass(frozen=True)
class ObjectInfo:
    """A loaded library entry."""

    dir: Path
    id: str
    category: str
    split: str
    dims_m: np.ndarray  # (3,) extent in the canonical frame
    T_body_canon: np.ndarray  # (4, 4)
    mass_kg: float

    @property
    def mjcf(self) -> Path:
        return self.dir / "object.xml"

    @property
    def mesh_path(self) -> Path:
        return self.dir / "mesh.glb"

    def load_mesh(self):
        """The canonical mesh as a ``trimesh.Trimesh`` (with its texture); a clear error for unreadable files."""
        return load_mesh_file(self.mesh_path)


def load_mesh_file(path: str | os.PathLike):
    """A triangle mesh from any format trimesh reads, or a ValueError naming the file and the problem."""
    import trimesh

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: mesh file not found")
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as e:  # trimesh raises many kinds on corrupt files
        raise ValueError(f"{path}: cannot be read as a mesh ({type(e).__name__}: {e})") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise ValueError(f"{path}: no triangles in the mesh")
    if not np.all(np.isfinite(mesh.vertices)):
        raise ValueError(f"{path}: vertex coordinates are not all finite")
    return mesh


def load_object(obj_dir: str | os.PathLike) -> ObjectInfo:
    obj_dir = Path(obj_dir)
    info = read_json(obj_dir / "info.json")
    for key in ("id", "category", "split", "dims_m", "T_body_canon", "physics"):
        if key not in info:
            raise ValueError(f"{obj_dir / 'info.json'}: missing field {key!r}")
    T = np.asarray(info["T_body_canon"], float)
    if T.shape != (4, 4):
        raise ValueError(f"{obj_dir / 'info.json'}: field 'T_body_canon' must be 4x4, got shape {T.shape}")
    return ObjectInfo(
        obj_dir,
        info["id"],
        info["category"],
        info["split"],
        np.asarray(info["dims_m"], float),
        T,
        float(info["physics"]["mass_kg"]),
    )
