"""Exact, batched signed distance to a triangle mesh: watertight, or open with its inside given by a winding number.

Method: libigl's axis-aligned bounding-box tree (``igl.AABB``, C++) finds each query point's closest triangle and
closest point, exactly; the closest point's feature on that triangle (face, edge or vertex) is then classified
(Ericson's region test, vectorized) and the sign comes from the feature's angle-weighted pseudo-normal, exact for a
watertight, consistently oriented mesh (Baerentzen and Aanaes 2005); for an open surface the sign is its generalized
winding number's instead (:mod:`synergrasp.objects.winding`), the distance the same. Every point's distance is
exact, near the surface or far from it.
"""

from __future__ import annotations

import atexit
import weakref
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from synergrasp.objects.winding import WindingNumber


def closest_points_on_triangles(points: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closest points (n, 3) [m] on triangles (n, 3, 3) to points (n, 3) [m], and the feature they lie on (n,) int:
    0 face interior, 1/2/3 vertex a/b/c, 4 edge ab, 5 edge bc, 6 edge ca (Ericson, Real-Time Collision Detection)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    ab, ac, ap = b - a, c - a, points - a
    bp, cp = points - b, points - c

    def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return np.einsum("ij,ij->i", u, v)

    d1, d2 = dot(ab, ap), dot(ac, ap)
    d3, d4 = dot(ab, bp), dot(ac, bp)
    d5, d6 = dot(ab, cp), dot(ac, cp)
    vc = d1 * d4 - d3 * d2
    vb = d5 * d2 - d1 * d6
    va = d3 * d6 - d5 * d4
    in_a = (d1 <= 0) & (d2 <= 0)
    in_b = (d3 >= 0) & (d4 <= d3)
    in_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    in_c = (d6 >= 0) & (d5 <= d6)
    in_ca = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    in_bc = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
    feature = np.select([in_a, in_b, in_ab, in_c, in_ca, in_bc], [1, 2, 4, 3, 6, 5], 0)

    def ratio(numerator: np.ndarray, denominator: np.ndarray) -> np.ndarray:
        safe = np.where(denominator != 0, denominator, 1.0)
        return np.clip(numerator / safe, 0.0, 1.0)

    t_ab = ratio(d1, d1 - d3)
    t_ca = ratio(d2, d2 - d6)
    t_bc = ratio(d4 - d3, (d4 - d3) + (d5 - d6))
    total = va + vb + vc
    safe_total = np.where(total != 0, total, 1.0)
    v, w = vb / safe_total, vc / safe_total
    candidates = np.stack(
        [
            a + ab * v[:, None] + ac * w[:, None],
            a,
            b,
            c,
            a + ab * t_ab[:, None],
            b + (c - b) * t_bc[:, None],
            a + ac * t_ca[:, None],
        ]
    )
    return candidates[feature, np.arange(len(points))], feature


_FIELDS: weakref.WeakSet[MeshDistanceField] = weakref.WeakSet()
"""Every live field, so that :func:`_release_trees` can free their libigl trees."""


@atexit.register
def _release_trees() -> None:
    """Free the libigl trees of the fields still alive at exit (held by caches, or by a worker process's shared
    state): freed later, in the interpreter's teardown, nanobind reports each one on stderr as a leak."""
    for field in list(_FIELDS):
        field.tree = None


class MeshDistanceField:
    """Signed distance to a mesh given by ``vertices`` (V, 3) [m] and ``faces`` (F, 3) (outward counter-clockwise),
    watertight unless ``winding`` (its winding number) is given to tell inside from outside."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, winding: WindingNumber | None = None):
        import igl  # loaded here: meshes are rare, and libigl imports scipy.sparse

        self.winding = winding
        self.vertices = np.ascontiguousarray(vertices, dtype=np.float64)
        self.faces = np.ascontiguousarray(faces, dtype=np.int64)
        self.triangles = self.vertices[self.faces]  # (F, 3, 3)
        edges = self.triangles[:, [1, 2, 0]] - self.triangles  # ab, bc, ca
        face_normals = np.cross(edges[:, 0], -edges[:, 2])
        norms = np.linalg.norm(face_normals, axis=1, keepdims=True)
        face_normals = np.divide(face_normals, norms, out=np.zeros_like(face_normals), where=norms > 0)

        # angle-weighted vertex pseudo-normals (a zero-area face adds nothing)
        lengths = np.linalg.norm(edges, axis=2, keepdims=True)
        e_out = np.divide(edges, lengths, out=np.zeros_like(edges), where=lengths > 0)
        e_in = -e_out[:, [2, 0, 1]]  # from each corner to the previous corner
        angles = np.arccos(np.clip(np.einsum("fij,fij->fi", e_out, e_in), -1.0, 1.0))  # (F, 3)
        vertex_normals = np.zeros_like(self.vertices)
        np.add.at(vertex_normals, self.faces.ravel(), (angles[:, :, None] * face_normals[:, None, :]).reshape(-1, 3))
        # edge pseudo-normals: the sum of the two adjacent face normals
        edge_keys = np.sort(np.stack([self.faces, self.faces[:, [1, 2, 0]]], axis=2).reshape(-1, 2), axis=1)
        _, edge_index = np.unique(edge_keys, axis=0, return_inverse=True)
        edge_index = edge_index.ravel()
        edge_normals = np.zeros((edge_index.max() + 1, 3))
        np.add.at(edge_normals, edge_index, np.repeat(face_normals, 3, axis=0))
        # per-face table of the 7 feature normals, in the feature order of closest_points_on_triangles
        self.feature_normals = np.concatenate(
            [face_normals[:, None], vertex_normals[self.faces], edge_normals[edge_index.reshape(-1, 3)]], axis=1
        )
        self.tree = igl.AABB()
        self.tree.init(self.vertices, self.faces)
        _FIELDS.add(self)

    def __reduce__(self) -> tuple:
        """Pickled as its mesh (libigl's tree cannot be): a worker process builds the tree anew."""
        return MeshDistanceField, (self.vertices, self.faces, self.winding)

    def query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance (n,) [m] (negative inside), closest surface points (n, 3) [m] and the unit outward
        pseudo-normal (n, 3) of the closest feature, for points (n, 3) [m]."""
        points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 3)
        if not len(points):
            return np.empty(0), np.empty((0, 3)), np.empty((0, 3))
        _, faces, _ = self.tree.squared_distance(self.vertices, self.faces, points)
        closest, features = closest_points_on_triangles(points, self.triangles[faces])
        distance = np.linalg.norm(points - closest, axis=1)
        normal = self.feature_normals[faces, features]
        norms = np.linalg.norm(normal, axis=1, keepdims=True)
        normal = np.divide(normal, norms, out=np.zeros_like(normal), where=norms > 0)
        if self.winding is None:
            inside = np.einsum("ij,ij->i", points - closest, normal) < 0
        else:
            inside = self.winding.inside(points)
        return np.where(inside, -distance, distance), closest, normal
