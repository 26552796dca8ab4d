"""Mesh collision geoms of a hand: surface samples at a spacing with a proven covering radius, and the projection
onto the geom that the exact checks' ascent needs.

All points are in the geom frame [m] (MuJoCo's mesh frame: vertices centred on the mesh's inertial frame).

Samples (:meth:`MeshGeometry.surface_samples`) come in two steps, each with its own share of the covering radius
``c`` the caller asks for:

1. *dense points*: every triangle is bisected on its longest edge (at the edge's midpoint) until no edge is longer
   than ``h = sqrt(3) * c / 4``; the dense points are the mesh vertices and every midpoint made. Each point of a
   triangle lies within ``L / sqrt(3)`` of one of its vertices (``L`` its longest edge: the circumradius of an acute
   triangle, at most ``L / 2`` for an obtuse one), so every surface point is within ``c / 4`` of a dense point.
   Longest-edge bisection makes about ``max(area / h^2, length / h)`` points per triangle (a sliver is not
   refined across its width), never all-pairs arrays.
2. *thinning*: a greedy Poisson-disc pass (:func:`thin`) keeps a dense point unless a point kept before it lies
   within ``3 c / 4``, so every dense point is within ``3 c / 4`` of a sample.

Hence every surface point lies within ``c`` of a sample, the samples are pairwise more than ``3 c / 4`` apart (their
number scales with area / c^2, like the primitives' samples), and the result is deterministic: the order of the greedy
pass is fixed (the vertices first, farthest from the vertex mean first, so that a geom's corners tend to be kept;
then the midpoints in the order they are made).

The projection (:meth:`MeshGeometry.project`) is the closest point of the solid for a watertight mesh (points inside,
by the sign of :class:`~synergrasp.objects.mesh_distance.MeshDistanceField`, are unchanged) and the closest surface
point for a mesh with holes (which bounds no solid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from synergrasp.errors import ModelError
from synergrasp.objects.mesh_distance import MeshDistanceField

MAX_MESH_FACES = 1_000_000
"""Largest face count of a mesh collision geom (Menagerie hand meshes have up to a few 10^5)."""
MAX_MESH_VERTICES = 1_000_000
"""Largest vertex count of a mesh collision geom."""
DENSE_SHARE = 0.25
"""Share of the covering radius spent on the dense points (the rest on the thinning)."""
_BISECT_CHUNK = 4096
"""Triangles bisected at once (bounds the memory of a large triangle's refinement)."""


def check_mesh_size(geom: str, vertices: int, faces: int) -> None:
    """Refuse a mesh geom too large to sample, with one line naming the geom, its counts and the limits.

    Raises:
        ModelError: more than :data:`MAX_MESH_VERTICES` vertices or :data:`MAX_MESH_FACES` faces.
    """
    if vertices > MAX_MESH_VERTICES or faces > MAX_MESH_FACES:
        raise ModelError(
            f"mesh geom {geom!r} has {vertices} vertices and {faces} faces; the collision checks take at most "
            f"{MAX_MESH_VERTICES} vertices and {MAX_MESH_FACES} faces (simplify the collision mesh)"
        )


def _midpoints(triangles: np.ndarray, max_edge: float) -> np.ndarray:
    """(n, 3) [m] the midpoints longest-edge bisection of ``triangles`` (F, 3, 3) [m] makes until no edge is longer
    than ``max_edge`` [m] (with repeats where neighbours split a shared edge)."""
    made = []
    pending = triangles
    while len(pending):
        edges = np.linalg.norm(pending[:, [1, 2, 0]] - pending, axis=2)  # (F, 3): ab, bc, ca
        split = edges.max(axis=1) > max_edge
        pending, longest = pending[split], np.argmax(edges[split], axis=1)
        if not len(pending):
            break
        order = (longest[:, None] + np.arange(3)) % 3  # the longest edge first: a -> b
        a, b, c = np.moveaxis(np.take_along_axis(pending, order[:, :, None], axis=1), 1, 0)
        middle = 0.5 * (a + b)
        made.append(middle)
        pending = np.concatenate([np.stack([a, middle, c], axis=1), np.stack([middle, b, c], axis=1)])
    return np.concatenate(made) if made else np.empty((0, 3))


def dense_points(vertices: np.ndarray, faces: np.ndarray, max_edge: float) -> np.ndarray:
    """(n, 3) [m] the mesh's vertices (farthest from their mean first) then the distinct midpoints of longest-edge
    bisection to ``max_edge`` [m]: every surface point lies within ``max_edge / sqrt(3)`` of one of them."""
    used = np.unique(faces.ravel())
    corners = vertices[used]
    spread = np.linalg.norm(corners - corners.mean(axis=0), axis=1)
    corners = corners[np.argsort(-spread, kind="stable")]
    middles = [_midpoints(vertices[faces[start : start + _BISECT_CHUNK]], max_edge)
               for start in range(0, len(faces), _BISECT_CHUNK)]
    return np.concatenate([corners, _distinct_rows(np.concatenate(middles))])


def thin(points: np.ndarray, radius: float) -> np.ndarray:
    """(k,) int indices of a greedy Poisson-disc subset of ``points`` (n, 3) [m], in order: a point is kept unless
    one kept before it lies within ``radius`` [m] (a KD-tree ball query per kept point, no all-pairs array); the
    kept points are pairwise more than ``radius`` apart and every point lies within ``radius`` of a kept one."""
    from scipy.spatial import cKDTree  # loaded here: only mesh geoms need it, scipy.spatial is slow to import

    tree = cKDTree(points)
    covered = np.zeros(len(points), dtype=bool)
    kept = []
    for i in range(len(points)):
        if covered[i]:
            continue
        kept.append(i)
        covered[tree.query_ball_point(points[i], radius, return_sorted=False)] = True
    return np.array(kept, dtype=np.int64)


def _distinct_rows(points: np.ndarray) -> np.ndarray:
    """``points`` (n, 3) without repeated rows, each kept at its first place (a sort, not ``np.unique(axis=0)``)."""
    if not len(points):
        return points
    order = np.lexsort(points.T[::-1])
    ranked = points[order]
    new = np.r_[True, np.any(ranked[1:] != ranked[:-1], axis=1)]
    return points[np.sort(order[new])]


def _watertight(faces: np.ndarray) -> bool:
    """Every undirected edge of ``faces`` (F, 3) is shared by exactly two faces."""
    edges = np.sort(np.stack([faces, faces[:, [1, 2, 0]]], axis=2).reshape(-1, 2), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    return bool(len(counts)) and bool(np.all(counts == 2))


@dataclass(frozen=True, eq=False)
class MeshGeometry:
    """The triangle mesh of a mesh collision geom.

    Attributes:
        vertices: (V, 3) [m] in the geom frame.
        faces: (F, 3) int vertex indices.
    """

    vertices: np.ndarray
    faces: np.ndarray
    _samples: dict[float, np.ndarray] = field(default_factory=dict, repr=False)

    @cached_property
    def watertight(self) -> bool:
        """Whether the mesh bounds a solid (every edge shared by two faces)."""
        return _watertight(self.faces)

    @cached_property
    def _field(self) -> MeshDistanceField:
        return MeshDistanceField(self.vertices, self.faces)

    def surface_samples(self, covering: float) -> np.ndarray:
        """(n, 3) [m] surface points, every point of the surface within ``covering`` [m] of one of them and the
        points pairwise more than ``(1 - DENSE_SHARE) * covering`` apart (cached per ``covering``; read-only)."""
        samples = self._samples.get(covering)
        if samples is None:
            dense = dense_points(self.vertices, self.faces, math.sqrt(3.0) * DENSE_SHARE * covering)
            samples = dense[thin(dense, (1.0 - DENSE_SHARE) * covering)]
            samples.flags.writeable = False
            self._samples[covering] = samples
        return samples

    def project(self, points: np.ndarray) -> np.ndarray:
        """The closest points (..., 3) [m] of the solid mesh (of its surface, if it has holes) to ``points``
        (..., 3) [m], geom frame."""
        flat = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if not len(flat):
            return flat.reshape(np.shape(points))
        signed, closest, _ = self._field.query(flat)
        if self.watertight:
            closest = np.where((signed < 0)[:, None], flat, closest)
        return closest.reshape(np.shape(points))
