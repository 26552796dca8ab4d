"""Generalized winding numbers of triangle surfaces that need not be closed (Jacobson, Kavan and Sorkine-Hornung,
"Robust inside-outside segmentation using generalized winding numbers", SIGGRAPH 2013).

The winding number of a point p is the signed solid angle the surface subtends at p, over 4 pi: 1 inside a closed,
outward-oriented surface, 0 outside, and in between near a hole, where it still says on which side most of the
surface lies. A point is inside when its winding number exceeds 1/2, which makes open scans, surfaces with holes and
several overlapping shells (the union) usable as solids.

Evaluation (Barill et al., "Fast winding numbers for soups and clouds", SIGGRAPH 2018, to first order): the
triangles are grouped into clusters of at most :data:`LEAF_SIZE` by splitting along the longest axis of their
centroids; a cluster farther from p than :data:`FAR_FACTOR` times its radius contributes through its dipole (the sum
of its area-weighted normals, at its area-weighted centre), a nearer one triangle by triangle (the exact solid angle,
Van Oosterom and Strackee 1983). The dipole's relative error is below ``(1 / FAR_FACTOR)^2``; near the surface,
where the winding number crosses 1/2, the nearby triangles are exact.
"""

from __future__ import annotations

import numpy as np

LEAF_SIZE = 16
"""Largest number of triangles in one leaf cluster."""
FAR_FACTOR = 3.0
"""A cluster is approximated by its dipole beyond this many of its radii."""
_CHUNK_POINTS = 1 << 13  # points traversed at once (bounds the memory to tens of MB)


def solid_angles(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Signed solid angles (...) [sr] of triangles seen from points (..., 3) [m]: ``corners`` (3, 3, ...) [m] holds
    corner k's coordinate i at ``[k, i]`` (broadcast against the points' leading shape). Positive when a point is
    behind the triangle (opposite its counter-clockwise normal); 0 for a degenerate one."""
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = (
        tuple(corners[corner, axis] - points[..., axis] for axis in range(3)) for corner in range(3))
    la = np.sqrt(ax * ax + ay * ay + az * az)
    lb = np.sqrt(bx * bx + by * by + bz * bz)
    lc = np.sqrt(cx * cx + cy * cy + cz * cz)
    numerator = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    denominator = (la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (bx * cx + by * cy + bz * cz) * la
                   + (cx * ax + cy * ay + cz * az) * lb)
    return 2.0 * np.arctan2(numerator, denominator)


class WindingNumber:
    """Generalized winding numbers of the surface ``vertices`` (V, 3) [m], ``faces`` (F, 3) (counter-clockwise seen
    from outside where it is oriented); open, non-manifold and multi-shell surfaces alike."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        triangles = np.asarray(vertices, dtype=np.float64)[np.asarray(faces, dtype=np.int64)]
        area_normals = 0.5 * np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
        areas = np.linalg.norm(area_normals, axis=1)
        centroids = triangles.mean(axis=1)
        centres, dipoles, radii, children, leaves = [], [], [], [], []

        def add(index: np.ndarray) -> int:  # a node over triangles ``index``; returns its number
            node = len(centres)
            weight = areas[index]
            centre = (weight @ centroids[index] / weight.sum() if weight.sum() > 0 else centroids[index].mean(axis=0))
            centres.append(centre)
            dipoles.append(area_normals[index].sum(axis=0))
            radii.append(float(np.max(np.linalg.norm(triangles[index] - centre, axis=2))))
            children.append([-1, -1])
            leaves.append(-1)
            if len(index) <= LEAF_SIZE:
                leaves[node] = len(self_leaves)
                self_leaves.append(index)
                return node
            axis = int(np.argmax(np.ptp(centroids[index], axis=0)))
            order = index[np.argsort(centroids[index, axis], kind="stable")]
            half = len(order) // 2
            children[node] = [add(order[:half]), add(order[half:])]
            return node

        self_leaves: list[np.ndarray] = []
        add(np.arange(len(triangles)))
        self._centres = np.array(centres)
        self._dipoles = np.array(dipoles)
        self._radii = np.array(radii)
        self._children = np.array(children, dtype=np.int64)
        self._leaf = np.array(leaves, dtype=np.int64)
        padded = np.zeros((len(self_leaves), LEAF_SIZE, 3, 3))  # degenerate padding subtends no angle
        for number, index in enumerate(self_leaves):
            padded[number, :len(index)] = triangles[index]
        self._leaf_corners = np.ascontiguousarray(padded.transpose(2, 3, 0, 1))  # (corner, axis, leaf, triangle)

    def __call__(self, points: np.ndarray) -> np.ndarray:
        """Winding numbers (n,) of points (n, 3) [m] (1 inside, 0 outside, between near holes)."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        return np.concatenate([self._chunk(points[i:i + _CHUNK_POINTS])
                               for i in range(0, len(points), _CHUNK_POINTS)] or [np.zeros(0)])

    def _chunk(self, points: np.ndarray) -> np.ndarray:
        """The tree traversed for all points at once, as (point, node) pairs, level by level."""
        total = np.zeros(len(points))
        point, node = np.arange(len(points)), np.zeros(len(points), dtype=np.int64)
        while len(point):
            offsets = self._centres[node] - points[point]
            distance = np.linalg.norm(offsets, axis=1)
            far = distance > FAR_FACTOR * self._radii[node]
            total += np.bincount(point[far], np.einsum("ni,ni->n", offsets[far], self._dipoles[node[far]])
                                 / distance[far] ** 3, minlength=len(points))
            near_leaf = ~far & (self._leaf[node] >= 0)
            if near_leaf.any():
                angles = solid_angles(points[point[near_leaf], None],
                                      self._leaf_corners[:, :, self._leaf[node[near_leaf]]]).sum(axis=1)
                total += np.bincount(point[near_leaf], angles, minlength=len(points))
            descend = ~far & (self._leaf[node] < 0)
            point = np.repeat(point[descend], 2)
            node = self._children[node[descend]].ravel()
        return total / (4.0 * np.pi)

    def inside(self, points: np.ndarray) -> np.ndarray:
        """(n,) bool, winding number above 1/2."""
        return self(points) > 0.5
