"""Mesh preprocessing: validate, repair, centre, scale, decompose and describe one object.

Writes results/meshes/{object}/: mesh.obj (object frame), collision.obj (V-HACD convex pieces),
object.urdf and, last, meta.json (the object's catalog row). A mesh that cannot be used gets a
meta.json with status "rejected" and a reason a person understands; the job still succeeds,
so one bad mesh never stops the others."""

import json
import os
import tempfile
from pathlib import Path

import numpy as np
import pybullet_data
import trimesh

from topgrasp import io
from topgrasp.bottles import bottle_mesh
from topgrasp.sources import SIZE_GROUPS
from topgrasp.stage import Input, Output, Stage
from topgrasp.tracking import Logged

# A mesh where fewer than this share of triangles share an edge with another is a soup.
SOUP_SHARE = 0.5


class RejectedMesh(Exception):
    """The mesh cannot be used; the message is the catalog's reason."""


STAGE = Stage({"path": Input("mesh file (none for generated bottles)", optional=True),
               "out": Output("output folder results/meshes/{object}")})


def add_arguments(parser) -> None:
    parser.add_argument("--object", required=True, help="object name")
    parser.add_argument("--source", required=True, help="random_urdfs, named, bottles, mesh_dir")
    parser.add_argument("--group", default="", help="group; empty = by the mesh's size")
    parser.add_argument("--target-extent", type=float, default=float("nan"))
    parser.add_argument("--seed", type=int, required=True, help="the object's own seed")


def run(args) -> Logged:
    meta = preprocess(
        args.object, args.source, args.path or "", args.group or None, args.target_extent,
        args.seed, Path(args.out), args.config,
    )
    print(json.dumps(meta, indent=2))
    return Logged(params={key: meta[key] for key in ("source", "group", "status", "reason",
                                                     "repairs")}, metrics=meta)


def load_mesh(source: str, path: str, seed: int) -> trimesh.Trimesh:
    if source == "bottles":
        return bottle_mesh(np.random.default_rng(seed))
    if not Path(path).is_file() or os.path.getsize(path) == 0:
        raise RejectedMesh(f"mesh file {path} is missing or empty")
    try:
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as error:  # trimesh raises many kinds on garbage input
        raise RejectedMesh(f"cannot read mesh file {Path(path).name}: {error}") from error
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise RejectedMesh(f"mesh file {Path(path).name} holds no triangles")
    # Geometry only: texture seams would otherwise keep duplicate vertices apart.
    return trimesh.Trimesh(mesh.vertices, mesh.faces, process=False)


def repair(mesh: trimesh.Trimesh, max_faces: int, min_thickness_ratio: float) -> list[str]:
    """Validate and repair in place; returns the repairs made. Raises RejectedMesh."""
    if not np.isfinite(mesh.vertices).all():
        raise RejectedMesh("mesh has non-finite (NaN or infinite) vertex coordinates")
    repairs = []
    vertices, faces = len(mesh.vertices), len(mesh.faces)
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    mesh.remove_unreferenced_vertices()
    if len(mesh.faces) == 0:
        raise RejectedMesh("every triangle of the mesh is degenerate")
    connected = np.unique(mesh.face_adjacency).size  # faces sharing an edge with another
    if connected < SOUP_SHARE * len(mesh.faces):
        raise RejectedMesh(
            f"mesh is a triangle soup: only {connected} of its {len(mesh.faces)} triangles "
            "share an edge with another, so it describes no surface to grasp"
        )
    if len(mesh.vertices) < vertices:
        repairs.append(f"merged {vertices - len(mesh.vertices)} duplicate vertices")
    if len(mesh.faces) < faces:
        repairs.append(f"dropped {faces - len(mesh.faces)} degenerate or duplicate faces")
    if len(mesh.faces) > max_faces:
        before = len(mesh.faces)
        decimated = decimate(mesh, max_faces)
        mesh.vertices, mesh.faces = decimated.vertices, decimated.faces
        repairs.append(f"decimated from {before} to {len(mesh.faces)} faces")
    extents = mesh.extents
    if extents.max() <= 0 or extents.min() < min_thickness_ratio * extents.max():
        raise RejectedMesh(
            f"mesh is flat (extents {np.round(extents, 6).tolist()}): it encloses no volume"
        )
    trimesh.repair.fix_normals(mesh)
    return repairs


def decimate(mesh: trimesh.Trimesh, max_faces: int) -> trimesh.Trimesh:
    import open3d as o3d  # only here: open3d is heavy to import

    o3d_mesh = o3d.geometry.TriangleMesh(
        o3d.utility.Vector3dVector(mesh.vertices), o3d.utility.Vector3iVector(mesh.faces)
    )
    if len(mesh.faces) > 4 * max_faces:
        # Quadric decimation of a million faces is slow: first merge vertices on a grid
        # sized for about 2 * max_faces faces (faces ~ 2 * area / voxel^2), then decimate.
        voxel = float(np.sqrt(mesh.area / max_faces))
        o3d_mesh = o3d_mesh.simplify_vertex_clustering(voxel_size=voxel)
    small = o3d_mesh.simplify_quadric_decimation(target_number_of_triangles=max_faces)
    return trimesh.Trimesh(np.asarray(small.vertices), np.asarray(small.triangles))


# Unit mistakes a user mesh may carry: (name, factor to metres), tried in this order.
UNITS = (("millimetres", 1e-3), ("centimetres", 1e-2))


def choose_group(extent: float, size_range: dict) -> tuple[str, float, str]:
    """Group of a user mesh by its largest extent, the extent to scale it to, and the repair
    made ("" when it already fits a group). An extent that fits no group but does once read
    as millimetres (or centimetres) is read so; else it goes to the nearest group's bound."""

    def fitting(size):
        return next((g for g in SIZE_GROUPS
                     if size_range[g][0] <= size <= size_range[g][1]), None)

    if fitting(extent):
        return fitting(extent), extent, ""
    for unit, factor in UNITS:
        if fitting(extent * factor):
            return (fitting(extent * factor), extent * factor,
                    f"rescaled: largest extent {extent:.4g} fits no group in metres, read as "
                    f"{unit} ({extent * factor:.4g} m)")
    nearest = min(SIZE_GROUPS, key=lambda g: min(abs(extent - b) for b in size_range[g]))
    target = float(np.clip(extent, *size_range[nearest]))
    return nearest, target, (f"rescaled: largest extent {extent:.4g} m is outside every "
                             f"group's range, scaled to {target:.4g} m")


def convex_decomposition(mesh_path: Path, out_path: Path, resolution: int) -> int:
    """V-HACD (pybullet.vhacd) into convex pieces; returns the number of pieces."""
    import pybullet

    with io.atomic_path(out_path) as tmp, tempfile.TemporaryDirectory() as scratch:
        # vhacd prints its progress from C; keep it in the job's log, not the terminal.
        pybullet.vhacd(str(mesh_path), str(tmp), str(Path(scratch) / "vhacd.log"),
                       resolution=resolution)
        pieces = sum(line.startswith("o ") for line in Path(tmp).read_text().splitlines())
        if pieces == 0:
            raise RejectedMesh("convex decomposition produced no pieces")
    return pieces


URDF = """<?xml version="1.0"?>
<robot name="{name}">
  <link name="object">
    <contact>
      <lateral_friction value="{friction}"/>
      <rolling_friction value="0.0"/>
      <spinning_friction value="0.0"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="{mass:.6g}"/>
      <inertia ixx="{ixx:.6g}" ixy="{ixy:.6g}" ixz="{ixz:.6g}"
               iyy="{iyy:.6g}" iyz="{iyz:.6g}" izz="{izz:.6g}"/>
    </inertial>
    <visual><geometry><mesh filename="mesh.obj"/></geometry></visual>
    <collision><geometry><mesh filename="collision.obj"/></geometry></collision>
  </link>
</robot>
"""


def display_path(path: str) -> str:
    """The source path as the catalog shows it: relative to pybullet_data for built-in
    objects, so the catalog does not depend on where the packages are installed."""
    data = Path(pybullet_data.getDataPath()).resolve()
    try:
        return str(Path("pybullet_data") / Path(path).resolve().relative_to(data))
    except ValueError:
        return path


def preprocess(name, source, path, group, target_extent, seed, out: Path, config) -> dict:
    """Preprocess one object into `out`; returns its catalog row (also written to meta.json)."""
    meta = {"object": name, "source": source, "source_path": display_path(path),
            "group": group or "",
            "status": "rejected", "reason": "", "repairs": ""}
    try:
        meta.update(_prepare(name, source, path, group, target_extent, seed, out, config))
        meta["status"] = "ok"
    except RejectedMesh as error:
        meta["reason"] = str(error)
    io.write_json(out / "meta.json", meta)
    return meta


def _prepare(name, source, path, group, target_extent, seed, out: Path, config) -> dict:
    settings = config["mesh"]
    mesh = load_mesh(source, path, seed)
    faces_in = len(mesh.faces)
    repairs = repair(mesh, settings["max_faces"], settings["min_thickness_ratio"])
    native_extent = float(mesh.extents.max())
    if group is None:
        group, target_extent, rescaled = choose_group(native_extent, config["size_range"])
        repairs += [rescaled] if rescaled else []
    elif np.isnan(target_extent):
        target_extent = float(np.clip(native_extent, *config["size_range"][group]))
    scale = target_extent / native_extent
    mesh.apply_scale(scale)
    watertight = bool(mesh.is_watertight and mesh.volume > 0)
    mesh.apply_translation(-(mesh.center_mass if watertight else mesh.centroid))
    hull = mesh.convex_hull
    volume = float(mesh.volume if watertight else hull.volume)
    # Floor: tiny objects stay simulable; ceiling: large hollow things are not solid blocks.
    mass = float(np.clip(settings["density"] * volume, settings["min_mass"], settings["max_mass"]))
    # Inertia of the convex hull at the object's mass: defined even for open meshes.
    inertia = hull.moment_inertia * (mass / hull.mass)

    out.mkdir(parents=True, exist_ok=True)
    io.write_text(out / "mesh.obj", trimesh.exchange.obj.export_obj(mesh, include_texture=False))
    pieces = convex_decomposition(out / "mesh.obj", out / "collision.obj",
                                  settings["vhacd_resolution"])
    io.write_text(out / "object.urdf", URDF.format(
        name=name, friction=settings["friction"], mass=mass,
        ixx=inertia[0, 0], ixy=inertia[0, 1], ixz=inertia[0, 2],
        iyy=inertia[1, 1], iyz=inertia[1, 2], izz=inertia[2, 2],
    ))
    extents = mesh.extents
    return {
        "group": group, "repairs": "; ".join(repairs), "scale": float(scale),
        "extent_x": float(extents[0]), "extent_y": float(extents[1]),
        "extent_z": float(extents[2]), "max_extent": float(extents.max()),
        "watertight": watertight, "faces_in": faces_in, "faces": len(mesh.faces),
        "volume": volume, "mass": float(mass), "friction": settings["friction"],
        "collision_pieces": pieces,
    }


