"""Triangle meshes as scanners and CAD exporters write them, made into surfaces we can take signed distances to.

:func:`repair_surface` tries, in order, and reports what it did:

1. drop degenerate and repeated faces, merge vertices at the same position (trimesh's processing), then those at
   nearly the same position (its merge to 8 decimals);
2. drop *membranes*: faces that come twice, once in each orientation (they enclose nothing; a scan's zero-volume
   sliver is made of them);
3. drop *stray flaps*: open connected pieces under :data:`STRAY_AREA` of the total area, when the rest is closed;
4. fill holes (trimesh's, for small holes) and make the winding consistent, each closed shell facing outward.

A surface that is one closed shell after this is a watertight solid, and its signed distance takes its sign from
pseudo-normals (:mod:`synergrasp.objects.mesh_distance`). One that is still open (large holes, non-manifold edges),
or made of several shells (which may overlap: a CAD part exported as the bodies it was modelled from), is kept as it
is, oriented as well as it can be: its inside is where its generalized winding number exceeds 1/2
(:mod:`synergrasp.objects.winding`; the union of the shells). Only a surface that encloses no volume is refused.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from synergrasp.errors import MeshError

if TYPE_CHECKING:
    import trimesh

STRAY_AREA = 0.01
"""Open connected pieces with less than this fraction of the total area are dropped when the rest is closed."""


@dataclass(frozen=True)
class RepairedSurface:
    """A surface ready for signed distances.

    Attributes:
        mesh: the surface, outward-oriented where it is orientable (vertices [m], object frame).
        closed: watertight (every edge shared by exactly two faces).
        shells: its connected pieces.
        repairs: what was done, in words (for messages and ``robots``-style reports); empty when nothing was.
    """

    mesh: trimesh.Trimesh
    closed: bool
    shells: int
    repairs: tuple[str, ...]

    @property
    def signed_by_normals(self) -> bool:
        """Whether pseudo-normals give the right inside everywhere (one closed shell); else the winding number."""
        return self.closed and self.shells == 1


def _membrane_faces(faces: np.ndarray) -> np.ndarray:
    """(F,) bool: faces whose vertex set is another face's (the same triangle twice, in either orientation)."""
    keys = np.sort(faces, axis=1)
    _, inverse, counts = np.unique(keys, axis=0, return_inverse=True, return_counts=True)
    return counts[inverse.ravel()] > 1


def repair_surface(mesh: trimesh.Trimesh, source: str) -> RepairedSurface:
    """The surface of ``mesh`` repaired as the module docstring says; MeshError naming ``source`` when it has no
    triangles, non-finite vertices or no enclosed volume."""
    import trimesh

    if len(mesh.faces) == 0:
        raise MeshError(f"mesh {source} holds no triangles")
    if not np.all(np.isfinite(mesh.vertices)):
        raise MeshError(f"mesh {source} has non-finite vertex coordinates")
    repairs: list[str] = []
    surface = trimesh.Trimesh(np.asarray(mesh.vertices), np.asarray(mesh.faces), process=True, validate=True)
    if len(surface.faces) == 0:
        raise MeshError(f"mesh {source} holds no non-degenerate triangles")
    if len(surface.faces) < len(mesh.faces):
        repairs.append(f"dropped {len(mesh.faces) - len(surface.faces)} degenerate or repeated faces")
    if not surface.is_watertight:
        vertices = len(surface.vertices)
        surface.merge_vertices(merge_tex=True, merge_norm=True)
        if len(surface.vertices) < vertices:
            repairs.append(f"merged {vertices - len(surface.vertices)} vertices at nearly the same position")
    if not surface.is_watertight:
        membrane = _membrane_faces(np.asarray(surface.faces))
        if membrane.any() and not membrane.all():
            surface.update_faces(~membrane)
            surface.remove_unreferenced_vertices()
            repairs.append(f"dropped {int(membrane.sum())} faces enclosing nothing (each there in both orientations)")
    if not surface.is_watertight:
        pieces = surface.split(only_watertight=False)
        total = float(surface.area)
        stray = [piece for piece in pieces if not piece.is_watertight and piece.area < STRAY_AREA * total]
        if stray and all(piece.is_watertight for piece in pieces if piece.area >= STRAY_AREA * total):
            kept = [piece for piece in pieces if piece.is_watertight or piece.area >= STRAY_AREA * total]
            surface = trimesh.util.concatenate(kept)
            repairs.append(f"dropped {len(stray)} open pieces of under {STRAY_AREA:.0%} of the area")
    if not surface.is_watertight:
        faces = len(surface.faces)
        trimesh.repair.fill_holes(surface)
        if len(surface.faces) > faces:
            repairs.append(f"filled holes with {len(surface.faces) - faces} faces")
    trimesh.repair.fix_winding(surface)
    closed = bool(surface.is_watertight)
    if closed:
        trimesh.repair.fix_normals(surface, multibody=True)  # every shell outward
        if not surface.volume > 0:
            raise MeshError(f"mesh {source} encloses no volume")
    else:
        with np.errstate(invalid="ignore", divide="ignore"):  # trimesh divides by a volume that may be 0
            facing_in = surface.volume < 0  # an open surface's divergence sum still says which way most of it faces
        if facing_in:
            surface.invert()
        open_edges = int(np.sum(np.unique(np.sort(surface.edges, axis=1), axis=0, return_counts=True)[1] != 2))
        repairs.append(f"left open ({open_edges} edges not shared by two faces): inside by winding number")
    shells = int(surface.body_count)
    if closed and shells > 1:
        repairs.append(f"{shells} closed shells: inside by winding number (their union)")
    return RepairedSurface(surface, closed, shells, tuple(repairs))
