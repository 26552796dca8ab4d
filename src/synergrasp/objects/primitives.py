"""Primitive solids with analytic signed distances: sphere, box, cylinder (optionally with rounded edges), capsule,
superquadric. Each has an optional pose (``position`` (3,) [m], ``quat`` (4,) w-first) that places its own frame in
the object frame; its own frame has its centre at the origin and, for the axial shapes, the axis along z.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from synergrasp._validation import check_int, check_positive
from synergrasp.errors import InvalidParameterError
from synergrasp.objects._frames import IDENTITY_QUAT, ORIGIN, check_pose, homogeneous
from synergrasp.objects.base import AABB, GraspObject
from synergrasp.objects.mujoco_geometry import GeomRecord
from synergrasp.spatial import quat_multiply, quat_to_matrix

if TYPE_CHECKING:  # trimesh is imported where it is used: it takes seconds to load and most runs never need it
    import trimesh

CIRCLE_SECTIONS = 128
"""Segments around a full circle in exported meshes (radial error below radius * 3e-4)."""
SPHERE_SUBDIVISIONS = 5
"""Icosphere subdivisions for spheres and superquadrics (20480 triangles)."""
ROUNDING_SECTIONS = 16
"""Segments along a quarter circle of a rounded edge."""
SUPERQUADRIC_EXPONENT_RANGE = (0.1, 2.0)
"""Allowed shape exponents e1, e2 of a superquadric: the convex ones (2 = octahedron-like, 1 = ellipsoid)."""

_TINY = 1e-300


def _unit_or(vectors: np.ndarray, norms: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Rows of ``vectors`` divided by ``norms``, or ``fallback`` (3,) where the norm is zero."""
    safe = norms > 0
    out = np.where(safe[:, None], vectors / np.where(safe, norms, 1.0)[:, None], fallback)
    return out


_Z = np.array([0.0, 0.0, 1.0])
_X = np.array([1.0, 0.0, 0.0])


@dataclass(frozen=True, kw_only=True)
class Primitive(GraspObject):
    """A primitive solid placed in the object frame by ``position`` (3,) [m] and ``quat`` (4,) (w, x, y, z)."""

    position: tuple[float, float, float] = ORIGIN
    quat: tuple[float, float, float, float] = IDENTITY_QUAT
    _rotation: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        position, quat = check_pose(self.position, self.quat)
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "quat", quat)
        object.__setattr__(self, "_rotation", quat_to_matrix(quat))
        self._check()

    @abc.abstractmethod
    def _check(self) -> None:
        """Validate and normalize the shape parameters."""

    # -- in the primitive's own frame ----------------------------------------------------------------------
    @abc.abstractmethod
    def _local_sdf(self, y: np.ndarray) -> np.ndarray: ...

    @abc.abstractmethod
    def _local_sdf_and_gradient(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    @abc.abstractmethod
    def _local_support(self, directions: np.ndarray) -> np.ndarray:
        """Support function (m,) [m]: max over the solid of ``d . y`` for directions (m, 3)."""

    @abc.abstractmethod
    def _local_farthest(self, point: np.ndarray) -> float:
        """Largest distance [m] from ``point`` (3,) to the solid."""

    @abc.abstractmethod
    def _local_trimesh(self) -> trimesh.Trimesh: ...

    @abc.abstractmethod
    def _local_geom(self) -> GeomRecord: ...

    # -- in the object frame --------------------------------------------------------------------------------
    def _to_local(self, points: np.ndarray) -> np.ndarray:
        return (points - np.asarray(self.position)) @ self._rotation

    def _sdf_flat(self, points: np.ndarray) -> np.ndarray:
        return self._local_sdf(self._to_local(points))

    exact_distance: ClassVar[bool] = True
    """The signed distance is the exact Euclidean one (then :attr:`reach` bounds it from below far away)."""

    @cached_property
    def reach(self) -> float:
        """Largest distance [m] from the primitive's centre (``position``) to a point of its solid: the distance of
        a point ``r`` from the centre to the solid is at least ``r - reach``."""
        return self._local_farthest(np.zeros(3))

    def _sdf_and_gradient_flat(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        distance, gradient = self._local_sdf_and_gradient(self._to_local(points))
        return distance, gradient @ self._rotation.T

    @property
    def center_of_mass(self) -> np.ndarray:
        """(3,) [m]: the primitive's centre (all primitives here are centrally symmetric)."""
        return np.array(self.position)

    @property
    def bounding_radius(self) -> float:
        return self._local_farthest(self._to_local(np.zeros((1, 3)))[0])

    @property
    def aabb(self) -> AABB:
        axes_local = self._rotation  # row i: world axis i in the local frame
        upper = np.asarray(self.position) + self._local_support(axes_local)
        lower = np.asarray(self.position) - self._local_support(-axes_local)
        return AABB(lower, upper)

    def transformed(self, position: object = ORIGIN, quat: object = IDENTITY_QUAT) -> Primitive:
        offset, rotation = check_pose(position, quat)
        new_position = quat_to_matrix(rotation) @ np.asarray(self.position) + np.asarray(offset)
        return replace(self, position=tuple(new_position), quat=tuple(quat_multiply(rotation, self.quat)))

    def _build_trimesh(self) -> trimesh.Trimesh:
        mesh = self._local_trimesh()
        mesh.apply_transform(homogeneous(self.position, self.quat))
        return mesh

    def mujoco_geoms(self) -> tuple[GeomRecord, ...]:
        local = self._local_geom()
        position = quat_to_matrix(self.quat) @ np.asarray(local.pos) + np.asarray(self.position)
        quat = quat_multiply(self.quat, local.quat)
        return (replace(local, pos=tuple(position), quat=tuple(quat)),)


def _box_sdf_and_gradient(y: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact SDF of an axis-aligned box of half-extents ``half`` (k,) in k dimensions; y (n, k)."""
    sign = np.where(y >= 0, 1.0, -1.0)
    q = np.abs(y) - half
    outside = np.maximum(q, 0.0)
    outside_norm = np.linalg.norm(outside, axis=1)
    inside = np.max(q, axis=1)
    is_outside = inside > 0
    distance = np.where(is_outside, outside_norm, inside)
    k = np.argmax(q, axis=1)
    inside_gradient = np.zeros_like(y)
    inside_gradient[np.arange(len(y)), k] = 1.0
    gradient = np.where(is_outside[:, None], outside / np.where(is_outside, outside_norm, 1.0)[:, None],
                        inside_gradient)
    return distance, gradient * sign


def _box_sdf(y: np.ndarray, half: np.ndarray) -> np.ndarray:
    q = np.abs(y) - half
    return np.linalg.norm(np.maximum(q, 0.0), axis=1) + np.minimum(np.max(q, axis=1), 0.0)


@dataclass(frozen=True)
class Sphere(Primitive):
    """A ball of ``radius`` [m] centred at ``position``."""

    radius: float

    def _check(self) -> None:
        object.__setattr__(self, "radius", check_positive("radius", self.radius))

    def _local_sdf(self, y: np.ndarray) -> np.ndarray:
        return np.linalg.norm(y, axis=1) - self.radius

    def _local_sdf_and_gradient(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        norm = np.linalg.norm(y, axis=1)
        return norm - self.radius, _unit_or(y, norm, _Z)

    def _local_support(self, directions: np.ndarray) -> np.ndarray:
        return self.radius * np.linalg.norm(directions, axis=1)

    def _local_farthest(self, point: np.ndarray) -> float:
        return float(np.linalg.norm(point) + self.radius)

    @property
    def volume(self) -> float:
        return 4.0 / 3.0 * math.pi * self.radius**3

    def _local_trimesh(self) -> trimesh.Trimesh:
        import trimesh
        return trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=self.radius)

    def _local_geom(self) -> GeomRecord:
        return GeomRecord("sphere", (self.radius, 0.0, 0.0))


@dataclass(frozen=True)
class Box(Primitive):
    """A box of ``half_extents`` (3,) [m] along its own x, y, z axes. ``Box.from_size(size)`` takes full sides."""

    half_extents: tuple[float, float, float]

    @classmethod
    def from_size(cls, size: object, **pose: object) -> Box:
        """A box of full side lengths ``size`` (3,) [m]; ``pose``: ``position``, ``quat``."""
        values = np.asarray(size, dtype=np.float64)
        if values.shape != (3,):
            raise InvalidParameterError(f"The 'size' parameter must be 3 side lengths. Got shape {values.shape} instead.")
        return cls(tuple(values / 2.0), **pose)

    def _check(self) -> None:
        values = np.asarray(self.half_extents, dtype=np.float64)
        if values.shape != (3,):
            raise InvalidParameterError(
                f"The 'half_extents' parameter must be 3 numbers. Got shape {values.shape} instead."
            )
        object.__setattr__(
            self, "half_extents", tuple(check_positive(f"half_extents[{i}]", v) for i, v in enumerate(values))
        )

    def _local_sdf(self, y: np.ndarray) -> np.ndarray:
        return _box_sdf(y, np.asarray(self.half_extents))

    def _local_sdf_and_gradient(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return _box_sdf_and_gradient(y, np.asarray(self.half_extents))

    def _local_support(self, directions: np.ndarray) -> np.ndarray:
        return np.abs(directions) @ np.asarray(self.half_extents)

    def _local_farthest(self, point: np.ndarray) -> float:
        half = np.asarray(self.half_extents)
        corners = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T * half
        return float(np.max(np.linalg.norm(corners - point, axis=1)))

    @property
    def volume(self) -> float:
        return float(8.0 * np.prod(self.half_extents))

    def _local_trimesh(self) -> trimesh.Trimesh:
        import trimesh
        return trimesh.creation.box(extents=2.0 * np.asarray(self.half_extents))

    def _local_geom(self) -> GeomRecord:
        return GeomRecord("box", self.half_extents)


@dataclass(frozen=True)
class Cylinder(Primitive):
    """A solid cylinder of ``radius`` [m] and total ``height`` [m] along its z axis, centred at its middle.

    ``edge_radius`` [m] (default 0) rounds both circular edges with a torus of that radius (the solid is then the
    Minkowski sum of a smaller cylinder and a ball); it must not exceed ``radius`` or ``height / 2``.
    A rounded cylinder has no MuJoCo primitive: it becomes one convex mesh geom.
    """

    radius: float
    height: float
    edge_radius: float = 0.0

    def _check(self) -> None:
        object.__setattr__(self, "radius", check_positive("radius", self.radius))
        object.__setattr__(self, "height", check_positive("height", self.height))
        object.__setattr__(self, "edge_radius", check_positive("edge_radius", self.edge_radius, allow_zero=True))
        if self.edge_radius > min(self.radius, self.height / 2):
            raise InvalidParameterError(
                f"The 'edge_radius' parameter must be at most min(radius, height / 2) = "
                f"{min(self.radius, self.height / 2):g}. Got {self.edge_radius:g} instead."
            )

    @property
    def _core(self) -> tuple[float, float]:
        """Radius and half-height [m] of the inner cylinder the rounding is added to."""
        return self.radius - self.edge_radius, self.height / 2 - self.edge_radius

    def _planar(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rho = np.hypot(y[:, 0], y[:, 1])
        return rho, np.stack([rho, y[:, 2]], axis=1)

    def _local_sdf(self, y: np.ndarray) -> np.ndarray:
        _, planar = self._planar(y)
        return _box_sdf(planar, np.asarray(self._core)) - self.edge_radius

    def _local_sdf_and_gradient(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        rho, planar = self._planar(y)
        distance, g = _box_sdf_and_gradient(planar, np.asarray(self._core))
        radial = _unit_or(np.stack([y[:, 0], y[:, 1], np.zeros(len(y))], axis=1), rho, _X)
        gradient = g[:, :1] * radial
        gradient[:, 2] += g[:, 1]
        return distance - self.edge_radius, gradient

    def _local_support(self, directions: np.ndarray) -> np.ndarray:
        radius, half = self._core
        return (
            radius * np.hypot(directions[:, 0], directions[:, 1])
            + half * np.abs(directions[:, 2])
            + self.edge_radius * np.linalg.norm(directions, axis=1)
        )

    def _local_farthest(self, point: np.ndarray) -> float:
        radius, half = self._core
        rho = math.hypot(point[0], point[1])
        return max(math.hypot(radius + rho, z - point[2]) for z in (-half, half)) + self.edge_radius

    @property
    def volume(self) -> float:
        k = self.edge_radius
        square = 2.0 * math.pi * k * k * (self.radius - k / 2.0)  # the k x k corner square, revolved
        quarter_disc = math.pi**2 * k * k * (self.radius - k) / 2.0 + 2.0 * math.pi * k**3 / 3.0
        return math.pi * self.radius**2 * self.height - 2.0 * (square - quarter_disc)

    def _local_trimesh(self) -> trimesh.Trimesh:
        import trimesh
        if self.edge_radius == 0:
            return trimesh.creation.cylinder(radius=self.radius, height=self.height, sections=CIRCLE_SECTIONS)
        radius, half = self._core
        k = self.edge_radius
        angles = np.linspace(0.0, math.pi / 2, ROUNDING_SECTIONS + 1)
        upper = np.stack([radius + k * np.cos(angles), half + k * np.sin(angles)], axis=1)
        lower = upper[::-1] * [1.0, -1.0]
        profile = np.vstack([[0.0, -self.height / 2], lower, upper, [0.0, self.height / 2]])
        mesh = trimesh.creation.revolve(profile, sections=CIRCLE_SECTIONS)
        mesh.merge_vertices()
        return mesh

    def _local_geom(self) -> GeomRecord:
        if self.edge_radius == 0:
            return GeomRecord("cylinder", (self.radius, self.height / 2, 0.0))
        mesh = self._local_trimesh()
        return GeomRecord("mesh", (0.0, 0.0, 0.0), vertices=np.asarray(mesh.vertices), faces=np.asarray(mesh.faces))


@dataclass(frozen=True)
class Capsule(Primitive):
    """A capsule: the points within ``radius`` [m] of a segment of ``length`` [m] along its z axis (the distance
    between the two hemisphere centres; total height ``length + 2 radius``), centred at the segment's middle."""

    radius: float
    length: float

    def _check(self) -> None:
        object.__setattr__(self, "radius", check_positive("radius", self.radius))
        object.__setattr__(self, "length", check_positive("length", self.length, allow_zero=True))

    def _offsets(self, y: np.ndarray) -> np.ndarray:
        axis_point = np.zeros_like(y)
        axis_point[:, 2] = np.clip(y[:, 2], -self.length / 2, self.length / 2)
        return y - axis_point

    def _local_sdf(self, y: np.ndarray) -> np.ndarray:
        return np.linalg.norm(self._offsets(y), axis=1) - self.radius

    def _local_sdf_and_gradient(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        offsets = self._offsets(y)
        norm = np.linalg.norm(offsets, axis=1)
        return norm - self.radius, _unit_or(offsets, norm, _X)

    def _local_support(self, directions: np.ndarray) -> np.ndarray:
        return self.radius * np.linalg.norm(directions, axis=1) + self.length / 2 * np.abs(directions[:, 2])

    def _local_farthest(self, point: np.ndarray) -> float:
        ends = np.array([[0.0, 0.0, -self.length / 2], [0.0, 0.0, self.length / 2]])
        return float(np.max(np.linalg.norm(ends - point, axis=1)) + self.radius)

    @property
    def volume(self) -> float:
        return math.pi * self.radius**2 * self.length + 4.0 / 3.0 * math.pi * self.radius**3

    def _local_trimesh(self) -> trimesh.Trimesh:
        import trimesh
        return trimesh.creation.capsule(
            height=self.length, radius=self.radius, count=[CIRCLE_SECTIONS, CIRCLE_SECTIONS // 2]
        )

    def _local_geom(self) -> GeomRecord:
        return GeomRecord("capsule", (self.radius, self.length / 2, 0.0))


def _pnorm2(u: np.ndarray, v: np.ndarray, p: float) -> np.ndarray:
    """(|u|^p + |v|^p)^(1/p) for arrays of non-negative values, without overflow; p = inf gives max."""
    if math.isinf(p):
        return np.maximum(u, v)
    scale = np.maximum(u, v)
    safe = np.where(scale > 0, scale, 1.0)
    return scale * ((u / safe) ** p + (v / safe) ** p) ** (1.0 / p)


@dataclass(frozen=True)
class Superquadric(Primitive):
    """A superellipsoid with semi-axes ``a``, ``b``, ``c`` [m] (own x, y, z) and shape exponents ``e1``
    (north-south, along z) and ``e2`` (east-west, in the xy plane), both in :data:`SUPERQUADRIC_EXPONENT_RANGE`::

        F(x, y, z) = (|x/a|^(2/e2) + |y/b|^(2/e2))^(e2/e1) + |z/c|^(2/e1) = 1 on the surface.

    e1 = e2 = 1 is an ellipsoid, small exponents approach a box, e2 = 1 with small e1 a cylinder.

    Signed distance (no closed form exists): with the gauge ``g = F^(e1/2)`` (homogeneous of degree 1, so that
    the solid is ``g <= 1``) it is the first-order distance ``(g - 1) / |grad g|``. Its zero set and sign are exact;
    its gradient equals the unit normal ``grad g / |grad g|`` on the surface, and that unit normal is what
    :meth:`signed_distance_and_gradient` returns everywhere (the normal of the level set of ``g`` through the point).
    Accuracy: the error is second order in the distance (it grows with the curvature): measured against a fine
    mesh on shapes with semi-axis ratios up to 2.5 and exponents 0.3-1.3 it is below 0.03 mm for |d| <= 1 mm and
    below 10 % of |d| + 0.3 mm for |d| <= 5 mm (tests/test_objects_primitives.py).
    Farther outside it underestimates (it tends to the distance to the tangent plane at the radial surface point):
    by up to about 15 % at 1-5 cm from a 3 x 4 x 5 cm shape (MuJoCo's mesh geom of it is exact, see the tests);
    deep inside its magnitude can exceed the exact one (up to the ratio of the largest to smallest semi-axis).
    """

    exact_distance: ClassVar[bool] = False  # a first-order distance, not bounded by the solid's reach

    a: float
    b: float
    c: float
    e1: float = 1.0
    e2: float = 1.0

    def _check(self) -> None:
        for name in ("a", "b", "c"):
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        low, high = SUPERQUADRIC_EXPONENT_RANGE
        for name in ("e1", "e2"):
            value = check_positive(name, getattr(self, name))
            if not low <= value <= high:
                raise InvalidParameterError(
                    f"The {name!r} parameter must be in [{low:g}, {high:g}] (a convex superquadric). "
                    f"Got {value:g} instead."
                )
            object.__setattr__(self, name, value)

    @property
    def _semi_axes(self) -> np.ndarray:
        return np.array([self.a, self.b, self.c])

    def _gauge(self, y: np.ndarray) -> np.ndarray:
        s = np.abs(y) / self._semi_axes
        w = _pnorm2(s[:, 0], s[:, 1], 2.0 / self.e2)
        return _pnorm2(w, s[:, 2], 2.0 / self.e1)

    def _gauge_and_gradient(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        p2, p1 = 2.0 / self.e2, 2.0 / self.e1
        s = np.abs(y) / self._semi_axes
        w = _pnorm2(s[:, 0], s[:, 1], p2)
        g = _pnorm2(w, s[:, 2], p1)
        with np.errstate(divide="ignore", invalid="ignore"):
            d_w = np.where(g > 0, (w / np.where(g > 0, g, 1.0)) ** (p1 - 1), 0.0)
            d_z = np.where(g > 0, (s[:, 2] / np.where(g > 0, g, 1.0)) ** (p1 - 1), 0.0)
            w_safe = np.where(w > 0, w, 1.0)
            d_x = np.where(w > 0, d_w * (s[:, 0] / w_safe) ** (p2 - 1), 0.0)
            d_y = np.where(w > 0, d_w * (s[:, 1] / w_safe) ** (p2 - 1), 0.0)
        gradient = np.stack([d_x, d_y, d_z], axis=1) * np.where(y >= 0, 1.0, -1.0) / self._semi_axes
        return g, gradient

    def _local_sdf_and_gradient(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        g, gradient = self._gauge_and_gradient(y)
        norm = np.linalg.norm(gradient, axis=1)
        at_centre = norm < _TINY
        distance = np.where(at_centre, -min(self.a, self.b, self.c), (g - 1.0) / np.where(at_centre, 1.0, norm))
        return distance, _unit_or(gradient, norm, _Z)

    def _local_sdf(self, y: np.ndarray) -> np.ndarray:
        return self._local_sdf_and_gradient(y)[0]

    def _local_support(self, directions: np.ndarray) -> np.ndarray:
        # The dual of the nested norm ||(||(x/a, y/b)||_p2, z/c)||_p1 is the nested dual norm (q = p / (p - 1)).
        q2 = math.inf if self.e2 == 2.0 else 2.0 / (2.0 - self.e2)
        q1 = math.inf if self.e1 == 2.0 else 2.0 / (2.0 - self.e1)
        scaled = np.abs(directions) * self._semi_axes
        return _pnorm2(_pnorm2(scaled[:, 0], scaled[:, 1], q2), scaled[:, 2], q1)

    def _surface_from_directions(self, directions: np.ndarray) -> np.ndarray:
        """The surface points (m, 3) on the rays from the centre along ``directions`` (m, 3)."""
        return directions / self._gauge(directions)[:, None]

    def _local_farthest(self, point: np.ndarray) -> float:
        # Numerical: the maximum over the vertices of the fine surface mesh (a lower bound within ~1e-4 relative).
        vertices = np.asarray(self._local_trimesh().vertices)
        return float(np.max(np.linalg.norm(vertices - point, axis=1)))

    @property
    def volume(self) -> float:
        """Volume [m^3]: 2 a b c e1 e2 B(e1/2 + 1, e1) B(e2/2, e2/2) (Jaklic, Leonardis, Solina 2000)."""
        e1, e2 = self.e1, self.e2
        from scipy.special import beta  # loaded here: scipy.special takes a second to import

        return float(2.0 * self.a * self.b * self.c * e1 * e2 * beta(e1 / 2 + 1, e1) * beta(e2 / 2, e2 / 2))

    def tessellate(self, subdivisions: int = SPHERE_SUBDIVISIONS) -> trimesh.Trimesh:
        """A watertight mesh in the object frame: an icosphere of ``subdivisions`` projected radially onto the
        surface (20 * 4^subdivisions triangles)."""
        import trimesh
        sphere = trimesh.creation.icosphere(subdivisions=check_int("subdivisions", subdivisions, minimum=0, maximum=8))
        mesh = trimesh.Trimesh(self._surface_from_directions(np.asarray(sphere.vertices)), sphere.faces)
        mesh.apply_transform(homogeneous(self.position, self.quat))
        return mesh

    def _local_trimesh(self) -> trimesh.Trimesh:
        import trimesh
        sphere = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS)
        return trimesh.Trimesh(self._surface_from_directions(np.asarray(sphere.vertices)), sphere.faces)

    def _local_geom(self) -> GeomRecord:
        mesh = self._local_trimesh()
        return GeomRecord("mesh", (0.0, 0.0, 0.0), vertices=np.asarray(mesh.vertices), faces=np.asarray(mesh.faces))
