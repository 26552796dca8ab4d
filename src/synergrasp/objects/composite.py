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

    def _stacked(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        results = [part._sdf_and_gradient_flat(points) for part in self.parts]
        return np.stack([r[0] for r in results]), np.stack([r[1] for r in results])

    def _sdf_flat(self, points: np.ndarray) -> np.ndarray:
        return np.min(np.stack([part._sdf_flat(points) for part in self.parts]), axis=0)

    def _sdf_and_gradient_flat(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        distances, gradients = self._stacked(points)
        nearest = np.argmin(distances, axis=0)
        columns = np.arange(points.shape[0])
        return distances[nearest, columns], gradients[nearest, columns]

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
