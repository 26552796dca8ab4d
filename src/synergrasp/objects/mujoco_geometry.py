"""MuJoCo geometry of objects: geom records and the MJCF text that puts them in a scene.

An object's :meth:`~synergrasp.objects.base.GraspObject.mujoco_geoms` returns a tuple of :class:`GeomRecord` (one per
primitive or convex piece) with poses in the object frame. :func:`mjcf_fragment` turns them into two MJCF snippets:
``<mesh>`` elements for ``<asset>`` and ``<geom>`` elements for the object's ``<body>``. :func:`object_scene_xml`
wraps them in a complete, compilable model (the object as a static body at the world origin).

MuJoCo collides every mesh geom as its convex hull, so non-convex shapes arrive here already split into convex
pieces (:mod:`synergrasp.objects.decomposition`), never as one hull.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from synergrasp._validation import check_choice
from synergrasp.objects._frames import homogeneous

if TYPE_CHECKING:
    import trimesh

GEOM_TYPES = ("sphere", "capsule", "cylinder", "box", "mesh")
"""Geom types a :class:`GeomRecord` may have (MuJoCo's names)."""


@dataclass(frozen=True, eq=False)
class GeomRecord:
    """One MuJoCo geom of an object, in the object frame.

    Attributes:
        type: one of :data:`GEOM_TYPES`.
        size: (3,) MuJoCo's ``size`` for that type [m]: sphere (radius, 0, 0); capsule and cylinder (radius,
            half-length, 0); box (half-extents); mesh (0, 0, 0), the mesh defines the shape.
        pos: (3,) [m] geom origin in the object frame.
        quat: (4,) geom orientation in the object frame, (w, x, y, z).
        vertices: (V, 3) [m] mesh vertices in the geom frame (mesh geoms only, a convex piece).
        faces: (F, 3) int vertex indices, counter-clockwise seen from outside (mesh geoms only).
    """

    type: str
    size: tuple[float, float, float]
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None

    def __post_init__(self) -> None:
        check_choice("type", self.type, GEOM_TYPES)


@dataclass(frozen=True)
class MjcfFragment:
    """MJCF text for one object: ``assets`` (``<mesh>`` elements for ``<asset>``) and ``geoms`` (``<geom>``
    elements for the object's ``<body>``). Names are ``{prefix}_mesh{i}`` and ``{prefix}_geom{i}``."""

    assets: str
    geoms: str
    geom_names: tuple[str, ...]


def _numbers(values: object) -> str:
    return " ".join(f"{v:.9g}" for v in np.asarray(values).ravel())


def mjcf_fragment(
    geoms: Sequence[GeomRecord], *, prefix: str = "object", geom_attributes: Mapping[str, str] | None = None
) -> MjcfFragment:
    """MJCF snippets for ``geoms`` (poses relative to the body that will hold them).

    ``geom_attributes`` adds the same extra attributes to every ``<geom>`` (e.g. ``{"friction": "0.5"}``,
    ``{"rgba": "0.8 0.3 0.2 1"}``, ``{"contype": "1"}``).
    """
    extra = "".join(f' {key}="{value}"' for key, value in (geom_attributes or {}).items())
    asset_lines: list[str] = []
    geom_lines: list[str] = []
    names: list[str] = []
    for index, geom in enumerate(geoms):
        name = f"{prefix}_geom{index}"
        names.append(name)
        pose = f'pos="{_numbers(geom.pos)}" quat="{_numbers(geom.quat)}"'
        if geom.type == "mesh":
            mesh_name = f"{prefix}_mesh{index}"
            asset_lines.append(
                f'<mesh name="{mesh_name}" vertex="{_numbers(geom.vertices)}" face="{_numbers(geom.faces)}"/>'
            )
            geom_lines.append(f'<geom name="{name}" type="mesh" mesh="{mesh_name}" {pose}{extra}/>')
        else:
            geom_lines.append(f'<geom name="{name}" type="{geom.type}" size="{_numbers(geom.size)}" {pose}{extra}/>')
    return MjcfFragment("\n".join(asset_lines), "\n".join(geom_lines), tuple(names))


def object_scene_xml(
    geoms: Sequence[GeomRecord],
    *,
    prefix: str = "object",
    geom_attributes: Mapping[str, str] | None = None,
    extra_worldbody: str = "",
    extra_assets: str = "",
) -> str:
    """A complete MJCF model: the object as a static body named ``prefix`` at the world origin (object frame =
    world frame), plus ``extra_worldbody`` / ``extra_assets`` text (e.g. a probe or a hand)."""
    fragment = mjcf_fragment(geoms, prefix=prefix, geom_attributes=geom_attributes)
    return (
        f'<mujoco model="{prefix}">\n<compiler angle="radian"/>\n'
        f"<asset>\n{fragment.assets}\n{extra_assets}\n</asset>\n"
        f'<worldbody>\n<body name="{prefix}">\n{fragment.geoms}\n</body>\n{extra_worldbody}\n</worldbody>\n'
        "</mujoco>\n"
    )


def geom_triangles(record: GeomRecord) -> trimesh.Trimesh:
    """A triangle mesh of one geom, in the object frame [m] (primitives tessellated finely; a mesh geom as given)."""
    import trimesh

    radius, half = record.size[0], record.size[1]
    if record.type == "mesh":
        mesh = trimesh.Trimesh(np.asarray(record.vertices), np.asarray(record.faces), process=False)
    elif record.type == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=4, radius=radius)
    elif record.type == "cylinder":
        mesh = trimesh.creation.cylinder(radius=radius, height=2 * half, sections=96)
    elif record.type == "capsule":
        mesh = trimesh.creation.capsule(height=2 * half, radius=radius, count=[48, 48])
    else:
        mesh = trimesh.creation.box(extents=2 * np.asarray(record.size))
    mesh.apply_transform(homogeneous(record.pos, record.quat))
    return mesh
