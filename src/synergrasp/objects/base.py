"""The :class:`GraspObject` interface every object kind implements, and its small result types.

Every object lives in its own *object frame* (metres). Signed distances are negative inside the solid, zero on its
surface and positive outside; the gradient of an exact signed distance is the unit outward normal direction.
"""

from __future__ import annotations

import abc
import os
import tempfile
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from synergrasp._validation import as_batch, check_choice, check_int

if TYPE_CHECKING:  # trimesh is imported where it is used: it takes seconds to load and most runs never need it
    import trimesh

if TYPE_CHECKING:  # trimesh is imported where it is used: it takes seconds to load and most runs never need it
    from synergrasp.objects.mujoco_geometry import GeomRecord

EXPORT_FORMATS = ("obj", "stl", "ply")
"""File formats :meth:`GraspObject.export` writes (chosen by the file's suffix)."""

_PROJECTION_STEPS = 4  # Newton steps that move mesh samples onto the exact zero set


@dataclass(frozen=True, eq=False)
class AABB:
    """An axis-aligned bounding box in the object frame: ``lower`` (3,) [m] and ``upper`` (3,) [m]."""

    lower: np.ndarray
    upper: np.ndarray

    @property
    def center(self) -> np.ndarray:
        """(3,) [m] centre of the box."""
        return 0.5 * (self.lower + self.upper)

    @property
    def extents(self) -> np.ndarray:
        """(3,) [m] full side lengths of the box."""
        return self.upper - self.lower


class SurfaceSamples(NamedTuple):
    """Points on an object's surface, ``points`` (n, 3) [m], and unit outward ``normals`` (n, 3), object frame."""

    points: np.ndarray
    normals: np.ndarray


def as_points(points: object) -> tuple[np.ndarray, tuple[int, ...]]:
    """Flatten query points of shape (..., 3) [m] to (n, 3) float64; also return the batch shape ``...``."""
    try:
        shape = np.shape(points)
    except ValueError:  # ragged nesting: let as_batch report it
        shape = ()
    if len(shape) >= 1 and shape[-1] == 3:
        flat, _ = as_batch("points", np.reshape(points, (-1, 3)), (3,))
        return flat, shape[:-1]
    flat, _ = as_batch("points", points, (3,))  # raises the standard message for a wrong shape
    return flat, (flat.shape[0],)


class GraspObject(abc.ABC):
    """A rigid solid in its object frame: signed distance, surface samples, mass properties, meshes, MuJoCo geoms.

    Subclasses implement the ``_flat`` evaluators on (n, 3) points and the geometric properties; the public methods
    here accept any batch shape (..., 3).
    """

    # ----------------------------------------------------------------------------------------- signed distance
    @abc.abstractmethod
    def _sdf_flat(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (n,) [m] of points (n, 3) [m]."""

    @abc.abstractmethod
    def _sdf_and_gradient_flat(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance (n,) [m] and its gradient (n, 3) of points (n, 3) [m]."""

    def signed_distance(self, points: object) -> np.ndarray:
        """Signed distance [m] of ``points`` (..., 3) [m, object frame] to the surface; shape (...); < 0 inside."""
        flat, batch_shape = as_points(points)
        return self._sdf_flat(flat).reshape(batch_shape)

    def signed_distance_and_gradient(self, points: object) -> tuple[np.ndarray, np.ndarray]:
        """Signed distance (...,) [m] and its gradient (..., 3) [m/m] at ``points`` (..., 3) [m, object frame].

        For exact signed distances the gradient is the unit outward normal of the closest surface point.
        """
        flat, batch_shape = as_points(points)
        distance, gradient = self._sdf_and_gradient_flat(flat)
        return distance.reshape(batch_shape), gradient.reshape(*batch_shape, 3)

    def contains(self, points: object) -> np.ndarray:
        """Whether each of ``points`` (..., 3) [m] lies strictly inside the solid; bool (...)."""
        return self.signed_distance(points) < 0

    # ------------------------------------------------------------------------------------ geometric properties
    @property
    @abc.abstractmethod
    def volume(self) -> float:
        """Volume of the solid [m^3]."""

    @property
    @abc.abstractmethod
    def center_of_mass(self) -> np.ndarray:
        """(3,) [m] centre of mass for uniform density, object frame."""

    @property
    @abc.abstractmethod
    def bounding_radius(self) -> float:
        """Largest distance [m] of a surface point from the object-frame origin."""

    @property
    @abc.abstractmethod
    def aabb(self) -> AABB:
        """Axis-aligned bounding box in the object frame."""

    @abc.abstractmethod
    def transformed(self, position: object = (0.0, 0.0, 0.0), quat: object = (1.0, 0.0, 0.0, 0.0)) -> GraspObject:
        """A copy moved by the rigid transform (``position`` (3,) [m], ``quat`` (4,) w-first), applied after any
        pose the object already has: ``p_new = R p + position``."""

    # ---------------------------------------------------------------------------------------------- meshes
    @abc.abstractmethod
    def _build_trimesh(self) -> trimesh.Trimesh:
        """A new watertight triangle mesh of the surface in the object frame."""

    @cached_property
    def _trimesh(self) -> trimesh.Trimesh:
        return self._build_trimesh()

    def to_trimesh(self) -> trimesh.Trimesh:
        """A watertight triangle mesh of the surface in the object frame [m] (a fresh copy, free to modify)."""
        return self._trimesh.copy()

    def export(self, path: str | os.PathLike) -> Path:
        """Write the surface mesh to ``path`` (.obj, .stl or .ply, by suffix), atomically; return the path."""
        path = Path(path)
        file_type = check_choice("path suffix", path.suffix.lower().lstrip("."), EXPORT_FORMATS)
        data = self._trimesh.export(file_type=file_type)
        if isinstance(data, str):
            data = data.encode()
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
        try:
            with os.fdopen(handle, "wb") as file:
                file.write(data)
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
        return path

    # -------------------------------------------------------------------------------------- surface samples
    def sample_surface(self, n: int, seed: int | None = 0) -> SurfaceSamples:
        """``n`` area-weighted random points on the surface and their unit outward normals, object frame.

        Points are drawn on the surface mesh (area-weighted) and then moved onto the exact zero set of the signed
        distance by a few Newton steps; normals are the signed distance's gradient there.
        Returns :class:`SurfaceSamples` ``(points (n, 3) [m], normals (n, 3))``.
        """
        import trimesh
        n = check_int("n", n, minimum=0)
        points, _ = trimesh.sample.sample_surface(self._trimesh, n, seed=seed)
        return self._project_to_surface(np.asarray(points, dtype=np.float64))

    def _project_to_surface(self, points: np.ndarray) -> SurfaceSamples:
        for _ in range(_PROJECTION_STEPS):
            distance, gradient = self._sdf_and_gradient_flat(points)
            points = points - distance[:, None] * gradient
        _, gradient = self._sdf_and_gradient_flat(points)
        return SurfaceSamples(points, gradient / np.linalg.norm(gradient, axis=1, keepdims=True))

    # ---------------------------------------------------------------------------------------------- MuJoCo
    @abc.abstractmethod
    def mujoco_geoms(self) -> tuple[GeomRecord, ...]:
        """The MuJoCo geoms that model this object, poses in the object frame (see :mod:`.mujoco_geometry`)."""
