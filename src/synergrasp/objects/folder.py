"""Objects as folders in the layout of DexGraspBench and DexGraspNet: the surface ``mesh/simplified.obj``, the convex
decomposition MuJoCo collides ``urdf/meshes/convex_piece_*.obj`` and ``info/simplified.json`` (mass, density,
scale), all in the object frame [m] (times a scale)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from synergrasp.atomic import atomic_open, atomic_path
from synergrasp.errors import MeshError
from synergrasp.objects.base import GraspObject
from synergrasp.objects.mesh import Mesh
from synergrasp.objects.mujoco_geometry import geom_triangles

SCALE_SUFFIX = "?scale="
"""A mesh path or object folder followed by ``?scale=S`` is scaled by S (the benchmarks' per-grasp object scales)."""

FOLDER_DENSITY = 1000.0
"""[kg/m^3] the density written in ``info/simplified.json`` (the benchmark rescales it to its own mass)."""


def object_folder(folder: str | os.PathLike, *, scale: float = 1.0) -> Mesh:
    """An object in the folder layout of DexGraspBench and DexGraspNet: its surface ``mesh/simplified.obj`` and its
    convex decomposition ``urdf/meshes/*.obj`` (the pieces the benchmark collides in MuJoCo, used as they are),
    both multiplied by ``scale``; the folder's frame is the object frame.

    Raises MeshError naming the folder when a file is missing or a piece is not a mesh."""
    import trimesh

    root = Path(folder)
    surface = root / "mesh" / "simplified.obj"
    piece_files = sorted((root / "urdf" / "meshes").glob("*.obj"))
    if not surface.is_file() or not piece_files:
        raise MeshError(f"object folder {root} needs mesh/simplified.obj and urdf/meshes/*.obj (the DexGraspBench "
                        "layout)")
    pieces = []
    for path in piece_files:
        try:
            piece = trimesh.load(path, file_type="obj", force="mesh", process=False)
        except Exception as error:  # trimesh raises many kinds on malformed input
            raise MeshError(f"cannot read convex piece {path}: {' '.join(str(error).split())}") from error
        if not isinstance(piece, trimesh.Trimesh) or not len(piece.faces):
            raise MeshError(f"convex piece {path} holds no triangles")
        hull = piece.convex_hull
        pieces.append((np.asarray(hull.vertices, dtype=np.float64) * scale, np.asarray(hull.faces, dtype=np.int64)))
    mesh = Mesh.from_file(surface, scale=scale)
    return Mesh(mesh.vertices, mesh.faces, source=f"{root}{SCALE_SUFFIX}{scale!r}", pieces=tuple(pieces))



def write_object_folder(obj: GraspObject, folder: str | os.PathLike) -> Path:
    """Write ``obj`` as an object folder: its surface, one convex piece per MuJoCo geom of it (primitives
    tessellated) and ``info/simplified.json`` (scale 1, :data:`FOLDER_DENSITY`, the mass at that density). Every
    file is written atomically; convex pieces of an earlier object in the folder are removed."""
    root = Path(folder)
    pieces = root / "urdf" / "meshes"
    for part in (root / "mesh", pieces, root / "info"):
        part.mkdir(parents=True, exist_ok=True)
    surface = obj.to_trimesh()
    with atomic_path(root / "mesh" / "simplified.obj") as temporary:
        surface.export(temporary)
    written = set()
    for index, record in enumerate(obj.mujoco_geoms()):
        written.add(name := f"convex_piece_{index:03d}.obj")
        with atomic_path(pieces / name) as temporary:
            geom_triangles(record).export(temporary)
    for stale in pieces.glob("convex_piece_*.obj"):
        if stale.name not in written:
            stale.unlink()
    info = {"scale": 1.0, "density": FOLDER_DENSITY, "mass": FOLDER_DENSITY * float(obj.volume)}
    with atomic_open(root / "info" / "simplified.json") as handle:
        handle.write(json.dumps(info))
    return root
