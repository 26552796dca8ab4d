"""Objects as the MJCF or URDF file they ship with describes them (YCB, Menagerie-style and robot-learning assets).

The object is one body: in an MJCF the first body under the world whose subtree has geoms (its frame is the object
frame, the subtree at the model's rest pose), in a URDF the one link with geometry (its frame). Its geoms split in
two:

* *collision* geoms (MJCF: ``contype`` or ``conaffinity`` non-zero; URDF: ``<collision>``) are the pieces MuJoCo
  collides, each as its convex hull, as MuJoCo does;
* *visual* geoms (the rest) are the surface our signed distance and contacts use; without any, the collision geoms
  are (their union, which may overlap: :mod:`synergrasp.objects.mesh_repair`).

Primitives are tessellated (:func:`~synergrasp.objects.mujoco_geometry.geom_triangles`). URDF mesh files are found
relative to the URDF (a ``package://NAME/`` prefix is dropped) and must be OBJ, STL or PLY.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np

from synergrasp.digest import files_digest, model_digest
from synergrasp.errors import MeshError
from synergrasp.objects.mesh import MESH_FORMATS, Mesh
from synergrasp.objects.mujoco_geometry import GeomRecord, geom_triangles
from synergrasp.spatial import matrix_to_quat

DESCRIPTION_FORMATS = ("xml", "urdf")
"""File suffixes of object descriptions: MJCF (``.xml``) and URDF."""


def _mjcf_geoms(path: Path) -> tuple[list[GeomRecord], list[GeomRecord]]:
    """(collision, visual) geoms of the MJCF's object body, in its frame."""
    import mujoco

    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except Exception as error:  # MuJoCo raises ValueError with its compiler's message
        raise MeshError(f"cannot load object MJCF {path}: {' '.join(str(error).split())}") from None
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    roots = [int(model.body_rootid[model.geom_bodyid[g]]) for g in range(model.ngeom)
             if model.geom_bodyid[g] != 0]
    if not roots:
        raise MeshError(f"object MJCF {path} has no body with geoms (an object is a body below the world)")
    root = min(roots)
    root_rotation, root_position = data.xmat[root].reshape(3, 3), data.xpos[root]
    collision, visual = [], []
    for geom in range(model.ngeom):
        if model.body_rootid[model.geom_bodyid[geom]] != root:
            continue
        kind = mujoco.mjtGeom(model.geom_type[geom]).name.removeprefix("mjGEOM_").lower()
        if kind not in ("sphere", "capsule", "cylinder", "box", "mesh", "ellipsoid"):
            continue  # planes and height fields are scenery
        rotation = root_rotation.T @ data.geom_xmat[geom].reshape(3, 3)
        position = root_rotation.T @ (data.geom_xpos[geom] - root_position)
        vertices = faces = None
        size = tuple(float(v) for v in model.geom_size[geom])
        if kind == "mesh":
            mesh = int(model.geom_dataid[geom])
            start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
            face_start, face_count = model.mesh_faceadr[mesh], model.mesh_facenum[mesh]
            vertices = np.array(model.mesh_vert[start:start + count], dtype=np.float64)
            faces = np.array(model.mesh_face[face_start:face_start + face_count], dtype=np.int64)
            size = (0.0, 0.0, 0.0)
        elif kind == "ellipsoid":
            raise MeshError(f"object MJCF {path}: ellipsoid geoms are not supported; use a mesh")
        record = GeomRecord(kind, size, tuple(position), tuple(matrix_to_quat(rotation)), vertices, faces)
        is_collision = model.geom_contype[geom] != 0 or model.geom_conaffinity[geom] != 0
        (collision if is_collision else visual).append(record)
    return collision, visual


def _urdf_pose(element: ElementTree.Element | None) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(position, quat w-x-y-z) of a URDF ``<origin xyz rpy>`` (roll, pitch, yaw about the fixed x, y, z axes)."""
    from scipy.spatial.transform import Rotation

    if element is None:
        return (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
    xyz = [float(v) for v in element.get("xyz", "0 0 0").split()]
    rpy = [float(v) for v in element.get("rpy", "0 0 0").split()]
    return tuple(xyz), tuple(Rotation.from_euler("xyz", rpy).as_quat(scalar_first=True))


def _urdf_mesh_file(path: Path, filename: str) -> Path:
    if filename.startswith("package://"):
        filename = filename.removeprefix("package://").partition("/")[2]
    filename = filename.removeprefix("file://")
    candidate = Path(filename) if Path(filename).is_absolute() else path.parent / filename
    if not candidate.is_file():
        raise MeshError(f"object URDF {path}: mesh file {filename!r} not found (looked for {candidate})")
    if candidate.suffix.lower().lstrip(".") not in MESH_FORMATS:
        raise MeshError(f"object URDF {path}: mesh {candidate.name} must be .obj, .stl or .ply")
    return candidate


def description_digest(path: Path) -> str:
    """The digest of what an object description loads: an MJCF's compiled model (its includes and meshes with it),
    a URDF's text and its mesh files; the file's bytes alone where it does not load (its loader reports that)."""
    if path.suffix.lower() == ".xml":
        import mujoco

        mujoco.mj_clearCache(mujoco.mj_getCache())  # else a mesh file read before in this process is not read again
        try:
            return model_digest(mujoco.MjModel.from_xml_path(str(path)))
        except Exception:  # noqa: BLE001 (MuJoCo raises ValueError; the loader gives the one-line error)
            return files_digest([path])
    meshes = []
    try:
        for shape in ElementTree.parse(path).getroot().iter("mesh"):
            try:
                meshes.append(_urdf_mesh_file(path, shape.get("filename", "")))
            except MeshError:
                continue
    except (ElementTree.ParseError, OSError):
        pass
    return files_digest([path, *meshes])


def _urdf_geoms(path: Path) -> tuple[list[GeomRecord], list[GeomRecord]]:
    """(collision, visual) geoms of the URDF's one link with geometry, in its frame."""
    import trimesh

    try:
        root = ElementTree.parse(path).getroot()
    except (ElementTree.ParseError, OSError) as error:
        raise MeshError(f"cannot read object URDF {path}: {error}") from None
    links = [link for link in root.iter("link")
             if link.find("visual") is not None or link.find("collision") is not None]
    if len(links) != 1:
        raise MeshError(f"object URDF {path} must have exactly one link with geometry; it has {len(links)}")
    collision, visual = [], []
    for tag, records in (("collision", collision), ("visual", visual)):
        for element in links[0].findall(tag):
            position, quat = _urdf_pose(element.find("origin"))
            geometry = element.find("geometry")
            shape = None if geometry is None or not len(geometry) else geometry[0]
            if shape is None:
                raise MeshError(f"object URDF {path}: a <{tag}> without <geometry>")
            if shape.tag == "mesh":
                loaded = trimesh.load(_urdf_mesh_file(path, shape.get("filename", "")), force="mesh", process=False,
                                      skip_materials=True)
                scale = np.array([float(v) for v in shape.get("scale", "1 1 1").split()])
                records.append(GeomRecord("mesh", (0.0, 0.0, 0.0), position, quat,
                                          np.asarray(loaded.vertices) * scale, np.asarray(loaded.faces)))
            elif shape.tag == "box":
                half = tuple(0.5 * float(v) for v in shape.get("size", "").split())
                records.append(GeomRecord("box", half, position, quat))
            elif shape.tag in ("cylinder", "sphere"):
                radius, length = float(shape.get("radius", "0")), float(shape.get("length", "0"))
                records.append(GeomRecord(shape.tag, (radius, 0.5 * length, 0.0), position, quat))
            else:
                raise MeshError(f"object URDF {path}: geometry <{shape.tag}> is not supported")
    return collision, visual


def described_object(path: str | os.PathLike, *, scale: float = 1.0, source: str | None = None) -> Mesh:
    """The object an MJCF (``.xml``) or URDF file describes (see the module docstring), its coordinates multiplied
    by ``scale``; ``source`` names it in messages (default: the path). MeshError for a file that is not one."""
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise MeshError(f"object description {path} does not exist")
    collision, visual = (_urdf_geoms if path.suffix.lower() == ".urdf" else _mjcf_geoms)(path)
    surface_geoms = visual or collision
    if not surface_geoms:
        raise MeshError(f"object description {path} has no geometry")
    surface = trimesh.util.concatenate([geom_triangles(record) for record in surface_geoms])
    pieces = None
    if collision:
        hulls = [geom_triangles(record).convex_hull for record in collision]
        pieces = tuple((np.asarray(hull.vertices) * scale, np.asarray(hull.faces)) for hull in hulls)
    return Mesh(np.asarray(surface.vertices) * scale, np.asarray(surface.faces), source=source or str(path),
                pieces=pieces)
