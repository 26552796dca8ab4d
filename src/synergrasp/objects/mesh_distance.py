"""Exact, batched signed distance to a triangle mesh: watertight, or open with its inside given by a winding number.

Method: the triangles are split (for the query structure only; the surface is unchanged) until no edge is longer
than ``max_edge``; a KD-tree over the triangle centroids proposes, for each query point, the triangles of its ``k``
nearest centroids; the exact closest point on each candidate is computed (Ericson's region test, vectorized) and
the nearest kept. The sign comes from the angle-weighted pseudo-normal of the closest feature (face, edge or
vertex), exact for a watertight, consistently oriented mesh (Baerentzen and Aanaes 2005); for an open surface the
sign is its generalized winding number's instead (:mod:`synergrasp.objects.winding`), the distance the same.

Certificate: every triangle lies within ``R`` (the largest centroid-to-vertex distance) of its centroid, so if the
k-th nearest centroid lies farther than ``d + R`` (d the best candidate distance) no other triangle can be closer
and the result is exact. Points within :data:`EXACT_BAND` ``* R`` of the surface that are not certified are retried
with 4k candidates, up to :data:`MAX_CANDIDATES`. Any point left uncertified (in practice only points far from
the surface) keeps a magnitude at most ``R`` too large, ``0 <= |d_returned| - |d_exact| <= R``, and the sign of the
nearest candidate feature.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from synergrasp.objects.winding import WindingNumber


INITIAL_CANDIDATES = 16
MAX_CANDIDATES = 128
EXACT_BAND = 2.0
"""Points closer than this many ``R`` to the surface are retried until certified exact (or MAX_CANDIDATES)."""
_CHUNK_ROWS = 1 << 17  # candidate pairs evaluated at once (bounds the memory to a few tens of MB)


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


class MeshDistanceField:
    """Signed distance to a mesh given by ``vertices`` (V, 3) [m] and ``faces`` (F, 3) (outward counter-clockwise),
    watertight unless ``winding`` (its winding number) is given to tell inside from outside. ``max_edge`` [m]: the
    longest triangle edge in the query structure; :attr:`error_bound` (``R`` above, about 0.6 ``max_edge``) bounds
    the error of uncertified (far) points."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, max_edge: float,
                 winding: WindingNumber | None = None):
        self.winding = winding
        import trimesh
        vertices, faces = trimesh.remesh.subdivide_to_size(vertices, faces, max_edge=max_edge, max_iter=20)
        self.triangles = vertices[faces]  # (F, 3, 3)
        edges = self.triangles[:, [1, 2, 0]] - self.triangles  # ab, bc, ca
        face_normals = np.cross(edges[:, 0], -edges[:, 2])
        face_normals /= np.linalg.norm(face_normals, axis=1, keepdims=True)

        # angle-weighted vertex pseudo-normals
        e_out = edges / np.linalg.norm(edges, axis=2, keepdims=True)
        e_in = -e_out[:, [2, 0, 1]]  # from each corner to the previous corner
        angles = np.arccos(np.clip(np.einsum("fij,fij->fi", e_out, e_in), -1.0, 1.0))  # (F, 3)
        vertex_normals = np.zeros_like(vertices)
        np.add.at(vertex_normals, faces.ravel(), (angles[:, :, None] * face_normals[:, None, :]).reshape(-1, 3))
        # edge pseudo-normals: the sum of the two adjacent face normals
        edge_keys = np.sort(np.stack([faces, faces[:, [1, 2, 0]]], axis=2).reshape(-1, 2), axis=1)
        _, edge_index = np.unique(edge_keys, axis=0, return_inverse=True)
        edge_index = edge_index.ravel()
        edge_normals = np.zeros((edge_index.max() + 1, 3))
        np.add.at(edge_normals, edge_index, np.repeat(face_normals, 3, axis=0))
        # per-face table of the 7 feature normals, in the feature order of closest_points_on_triangles
        self.feature_normals = np.concatenate(
            [face_normals[:, None], vertex_normals[faces], edge_normals[edge_index.reshape(-1, 3)]], axis=1
        )
        centroids = self.triangles.mean(axis=1)
        self.error_bound = float(np.max(np.linalg.norm(self.triangles - centroids[:, None], axis=2)))
        from scipy.spatial import (
            cKDTree,  # loaded here: meshes are rare, scipy.spatial slow to import
        )

        self.tree = cKDTree(centroids)

    def query(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance (n,) [m] (negative inside), closest surface points (n, 3) [m] and the unit outward
        pseudo-normal (n, 3) of the closest feature, for points (n, 3) [m]."""
        n = len(points)
        distance = np.empty(n)
        closest = np.empty((n, 3))
        normal = np.empty((n, 3))
        pending = np.arange(n)
        k = INITIAL_CANDIDATES
        while len(pending):
            k = min(k, self.tree.n)
            last = k >= MAX_CANDIDATES or k == self.tree.n
            d, c, nrm, certified = self._query_chunked(points[pending], k)
            done = certified | last | (d > EXACT_BAND * self.error_bound)
            distance[pending[done]] = d[done]
            closest[pending[done]] = c[done]
            normal[pending[done]] = nrm[done]
            pending = pending[~done]
            k *= 4
        if self.winding is None:
            inside = np.einsum("ij,ij->i", points - closest, normal) < 0
        else:
            inside = self.winding.inside(points)
        return np.where(inside, -distance, distance), closest, normal

    def _query_chunked(self, points: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        step = max(1, _CHUNK_ROWS // k)
        parts = [self._query_candidates(points[i : i + step], k) for i in range(0, len(points), step)]
        if not parts:
            return np.empty(0), np.empty((0, 3)), np.empty((0, 3)), np.empty(0, dtype=bool)
        return tuple(np.concatenate(arrays) for arrays in zip(*parts))  # type: ignore[return-value]

    def _query_candidates(
        self, points: np.ndarray, k: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        centroid_distance, faces = self.tree.query(points, k=k)
        centroid_distance = centroid_distance.reshape(len(points), k)
        faces = faces.reshape(len(points), k)  # candidate triangles (n, k)
        repeated = np.repeat(points, k, axis=0)
        candidate_points, features = closest_points_on_triangles(repeated, self.triangles[faces.ravel()])
        candidate_distance = np.linalg.norm(repeated - candidate_points, axis=1).reshape(len(points), k)
        best = np.argmin(candidate_distance, axis=1)
        rows = np.arange(len(points))
        flat_best = rows * k + best
        distance = candidate_distance[rows, best]
        best_faces = faces[rows, best]
        normal = self.feature_normals[best_faces, features[flat_best]]
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        certified = centroid_distance[:, -1] > distance + self.error_bound
        return distance, candidate_points[flat_best], normal, certified
