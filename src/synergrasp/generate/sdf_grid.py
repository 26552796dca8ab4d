"""A cached signed distance: the object's exact signed distance sampled once on a dense grid, read back by trilinear
interpolation with the analytic gradient of the interpolant.

Used by the approach, closing and optimization loops of the generator only (an object made of many parts, like the
spray flask, costs microseconds per exact evaluation; the interpolant costs a fraction of that and does not depend on
the object's make-up). The exact checks stay on the exact signed distance.

Outside the grid box the value is continued as ``sqrt(|x - c|^2 + sd(c)^2)`` with ``c`` the point clamped into the
box, a lower bound of the true distance (the box holds the object and ``x - c`` is normal to the box at ``c``), so
sphere tracing from far away never overshoots; only points farther than ``GRID_PADDING`` from the object land there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from synergrasp._validation import check_positive
from synergrasp.grasp.contacts import SignedDistanceObject

GRID_SPACING = 1.5e-3
"""[m] node spacing of the grid."""
GRID_PADDING = 0.03
"""[m] how far the grid reaches beyond the object's bounding box."""
MESH_BAND = 0.01
"""[m] for a mesh (whose exact signed distance costs a bounding-box tree search a point), only nodes that may lie nearer the
surface than this get the exact value; see :meth:`GridSignedDistance.build`."""
_BUILD_CHUNK = 200_000


@dataclass(frozen=True, eq=False)
class GridSignedDistance:
    """Trilinear interpolant of ``obj``'s signed distance on a regular grid over its padded bounding box.

    Attributes:
        obj: the exact object (its centre of mass and bounding radius are passed through).
        origin: (3,) [m] the grid's lowest corner, object frame.
        spacing: [m] node spacing.
        values: (nx, ny, nz) [m] signed distance at the nodes.
    """

    obj: SignedDistanceObject
    origin: np.ndarray
    spacing: float
    values: np.ndarray = field(repr=False)

    @classmethod
    def build(
        cls, obj: SignedDistanceObject, spacing: float = GRID_SPACING, padding: float = GRID_PADDING,
        band: float | None = None,
    ) -> GridSignedDistance:
        """Sample ``obj``'s signed distance on the grid (a few seconds for a composite object).

        ``band`` [m] (default: :data:`MESH_BAND` for a :class:`~synergrasp.objects.mesh.Mesh`, else None, every node
        exact): the exact signed distance is taken on every second node along each axis, and a node whose nearest
        such node ``c`` has ``|d(c)| - |x - c| >= band`` (so it lies at least ``band`` from the surface, on ``c``'s
        side: the distance is 1-Lipschitz) keeps that lower bound with ``c``'s sign; the rest get exact values. The
        loops read nodes that far only to step toward the object (sphere tracing), which a lower bound never
        overshoots."""
        from synergrasp.objects.mesh import Mesh

        spacing = check_positive("spacing", spacing)
        padding = check_positive("padding", padding, allow_zero=True)
        band = MESH_BAND if band is None and isinstance(obj, Mesh) else band
        band = None if band is None else check_positive("band", band)
        lower, upper = _bounds(obj)
        lower, upper = lower - padding, upper + padding
        shape = tuple(int(math.ceil(e / spacing)) + 1 for e in upper - lower)
        axes = [lower[k] + spacing * np.arange(shape[k]) for k in range(3)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
        if band is None:
            return cls(obj=obj, origin=lower, spacing=spacing, values=_exact(obj, grid.reshape(-1, 3)).reshape(shape))
        coarse = grid[::2, ::2, ::2]
        coarse_values = _exact(obj, coarse.reshape(-1, 3)).reshape(coarse.shape[:3])
        nearest = np.ix_(*(np.minimum((np.arange(n) + 1) // 2, m - 1) for n, m in zip(shape, coarse.shape[:3])))
        centre_values = coarse_values[nearest]
        offset = np.linalg.norm(grid - coarse[nearest], axis=-1)
        bound = np.abs(centre_values) - offset
        near = bound < band
        values = np.where(near, 0.0, np.sign(centre_values) * bound)
        values[near] = _exact(obj, grid[near])
        return cls(obj=obj, origin=lower, spacing=spacing, values=values)

    @property
    def center_of_mass(self) -> np.ndarray:
        return np.asarray(self.obj.center_of_mass)

    @property
    def bounding_radius(self) -> float:
        return float(self.obj.bounding_radius)

    def sample_surface(self, n: int, seed: int | None = 0):
        """Surface samples of the exact object (see :meth:`synergrasp.objects.base.GraspObject.sample_surface`)."""
        return self.obj.sample_surface(n, seed=seed)

    def signed_distance(self, points: object) -> np.ndarray:
        """(...,) [m] interpolated signed distance at ``points`` (..., 3) [m], object frame."""
        return self.signed_distance_and_gradient(points, gradient=False)[0]

    def signed_distance_and_gradient(self, points: object, gradient: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """(...,) [m] interpolated signed distance and (..., 3) its gradient at ``points`` (..., 3) [m]."""
        x = np.asarray(points, dtype=np.float64)
        shape = x.shape[:-1]
        x = x.reshape(-1, 3)
        nodes = np.array(self.values.shape)
        u = (x - self.origin) / self.spacing
        top = nodes - 1
        clamped = np.clip(u, 0.0, top)
        cell = np.minimum(clamped.astype(np.int64), top - 1)
        t = clamped - cell
        v = self.values.reshape(-1)
        sy, sz = self.values.shape[2], 1
        sx = self.values.shape[1] * sy
        base = cell @ np.array([sx, sy, sz])
        c000, c001 = v[base], v[base + sz]
        c010, c011 = v[base + sy], v[base + sy + sz]
        c100, c101 = v[base + sx], v[base + sx + sz]
        c110, c111 = v[base + sx + sy], v[base + sx + sy + sz]
        tx, ty, tz = t[:, 0], t[:, 1], t[:, 2]
        c00 = c000 + tz * (c001 - c000)
        c01 = c010 + tz * (c011 - c010)
        c10 = c100 + tz * (c101 - c100)
        c11 = c110 + tz * (c111 - c110)
        c0 = c00 + ty * (c01 - c00)
        c1 = c10 + ty * (c11 - c10)
        sd = c0 + tx * (c1 - c0)
        outside = (x - self.origin - self.spacing * clamped) if np.any(u != clamped) else None
        if outside is not None:  # only the points outside the box: a point's value never depends on the others'
            excess = np.linalg.norm(outside, axis=1)
            inner = sd
            sd = np.where(excess > 0, np.sqrt(excess**2 + inner**2), inner)
        if not gradient:
            return sd.reshape(shape), np.zeros((*shape, 3))
        gx = c1 - c0
        gy = (1 - tx) * (c01 - c00) + tx * (c11 - c10)
        d00, d01 = c001 - c000, c011 - c010
        d10, d11 = c101 - c100, c111 - c110
        gz = (1 - tx) * ((1 - ty) * d00 + ty * d01) + tx * ((1 - ty) * d10 + ty * d11)
        grad = np.stack([gx, gy, gz], axis=1) / self.spacing
        if outside is not None:
            far = excess > 0
            grad[far] = (outside[far] + inner[far, None] * grad[far]) / sd[far, None]
        return sd.reshape(shape), grad.reshape(*shape, 3)


def _exact(obj: SignedDistanceObject, points: np.ndarray) -> np.ndarray:
    """(n,) [m] ``obj``'s signed distance at points (n, 3) [m], in chunks."""
    return np.concatenate([np.asarray(obj.signed_distance(points[s:s + _BUILD_CHUNK]))
                           for s in range(0, len(points), _BUILD_CHUNK)] or [np.zeros(0)])


def _bounds(obj: SignedDistanceObject) -> tuple[np.ndarray, np.ndarray]:
    box = getattr(obj, "aabb", None)
    if box is not None:
        return np.asarray(box.lower, dtype=np.float64), np.asarray(box.upper, dtype=np.float64)
    centre = np.asarray(obj.center_of_mass, dtype=np.float64)
    radius = float(obj.bounding_radius)
    return centre - radius, centre + radius
