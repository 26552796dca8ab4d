"""Composite objects: the union of several solids (how the spray flask and other built-ins are made)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from synergrasp.errors import InvalidParameterError
from synergrasp.objects._frames import IDENTITY_QUAT, ORIGIN
from synergrasp.objects.base import AABB, GraspObject, as_points
from synergrasp.objects.mujoco_geometry import GeomRecord
from synergrasp.objects.primitives import Primitive

_BOUND_MARGIN = 1e-12
"""[m] slack of the part bound (the frame change rounds the distance from the part's centre)."""

if TYPE_CHECKING:  # trimesh is imported where it is used: it takes seconds to load and most runs never need it
    import trimesh


@dataclass(frozen=True, init=False)
class Union(GraspObject):
    """The union of ``parts`` (a tuple of :class:`GraspObject`, overlapping or touching), in the common object frame.

    Signed distance: the minimum over the parts, with the gradient of the part that attains it. This is exact
    outside the union and on its surface; inside, where parts overlap, it is the depth below the nearest part
    surface (a lower bound of the exact depth, so points never appear deeper than they are; the sign is exact).

    Volume and centre of mass come from the boolean union of the parts' meshes (manifold3d), so they carry the
    parts' tessellation error (below 1e-3 relative for the built-in resolutions).
    """

    parts: tuple[GraspObject, ...]

    def __init__(self, parts: Iterable[GraspObject]):
        parts = tuple(parts)
        if not parts:
            raise InvalidParameterError("The 'parts' parameter must hold at least one object. Got none instead.")
        for index, part in enumerate(parts):
            if not isinstance(part, GraspObject):
                raise InvalidParameterError(
                    f"The 'parts' parameter must hold GraspObject instances. Got {type(part).__name__} at {index}."
                )
        object.__setattr__(self, "parts", parts)

    # The union's distance at a point is its parts' minimum. A primitive part with an exact distance is evaluated
    # only at the points its bound (distance from its centre less its reach) cannot rule out against the smallest
    # distance so far; the parts go in order and a later part replaces an earlier one only where it is strictly
    # nearer, so the result is the minimum (the first nearest part's gradient) to the bit, as if every part were
    # evaluated everywhere. A part's values at a subset of points are those at all points: its frame change
    # (a matrix product) runs on all points, everything after it is per point. (Query points are finite.)
    def _candidates(self, part: GraspObject, points: np.ndarray, best: np.ndarray
                    ) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(rows of ``points`` the part may be nearest at, or None for all; the points in its frame, or None)."""
        if not (isinstance(part, Primitive) and part.exact_distance):
            return None, None
        local = part._to_local(points)
        rows = np.flatnonzero(np.linalg.norm(local, axis=1) - part.reach < best + _BOUND_MARGIN)
        return (None if rows.size == len(points) else rows), local

    def _sdf_flat(self, points: np.ndarray) -> np.ndarray:
        best = np.full(points.shape[0], np.inf)
        for part in self.parts:
            rows, local = self._candidates(part, points, best)
            if local is None:
                best = np.minimum(best, part._sdf_flat(points))
            elif rows is None:
                best = np.minimum(best, part._local_sdf(local))
            elif rows.size:
                best[rows] = np.minimum(best[rows], part._local_sdf(local[rows]))
        return best

    def _sdf_and_gradient_flat(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        best = np.full(points.shape[0], np.inf)
        gradient = np.zeros((points.shape[0], 3))
        for part in self.parts:
            rows, local = self._candidates(part, points, best)
            if local is None:
                distance, part_gradient = part._sdf_and_gradient_flat(points)
            else:
                if rows is None:
                    distance, local_gradient = part._local_sdf_and_gradient(local)
                else:
                    distance, local_gradient = np.full(len(points), np.inf), np.zeros((len(points), 3))
                    distance[rows], local_gradient[rows] = part._local_sdf_and_gradient(local[rows])
                part_gradient = local_gradient @ part._rotation.T  # on all points, as the part's own does
            nearer = distance < best
            best = np.where(nearer, distance, best)
            gradient[nearer] = part_gradient[nearer]
        return best, gradient

    def nearest_part(self, points: object) -> np.ndarray:
        """Index (...,) int of the part whose signed distance is smallest at each of ``points`` (..., 3) [m]."""
        flat, batch_shape = as_points(points)
        distances = np.stack([part._sdf_flat(flat) for part in self.parts])
        return np.argmin(distances, axis=0).reshape(batch_shape)

    @cached_property
    def _mass_properties(self) -> tuple[float, np.ndarray]:
        mesh = self._trimesh
        return float(mesh.volume), np.asarray(mesh.center_mass, dtype=np.float64)

    @property
    def volume(self) -> float:
        return self._mass_properties[0]

    @property
    def center_of_mass(self) -> np.ndarray:
        return self._mass_properties[1].copy()

    @property
    def bounding_radius(self) -> float:
        return max(part.bounding_radius for part in self.parts)

    @property
    def aabb(self) -> AABB:
        boxes = [part.aabb for part in self.parts]
        return AABB(np.min([b.lower for b in boxes], axis=0), np.max([b.upper for b in boxes], axis=0))

    def transformed(self, position: object = ORIGIN, quat: object = IDENTITY_QUAT) -> Union:
        return Union(part.transformed(position, quat) for part in self.parts)

    def _build_trimesh(self) -> trimesh.Trimesh:
        import trimesh
        meshes = [part.to_trimesh() for part in self.parts]
        if len(meshes) == 1:
            return meshes[0]
        return trimesh.boolean.union(meshes, engine="manifold")

    def mujoco_geoms(self) -> tuple[GeomRecord, ...]:
        return tuple(geom for part in self.parts for geom in part.mujoco_geoms())
