"""Ferrari-Canny grasp quality: Q1 (epsilon) and Q2 (volume) of the grasp wrench space.

Each contact ``i`` with point ``p_i``, inward unit normal ``n_i`` and Coulomb friction ``mu`` has its friction cone
linearized by ``m`` edges ``f_ij = n_i + mu (cos(2 pi j / m) t1_i + sin(2 pi j / m) t2_i)`` (normal component 1).
Its primitive wrenches are ``w_ij = [f_ij ; (p_i - c) x f_ij / L]``, with ``c`` the object's centre of mass and ``L`` a
characteristic length (torque scale) that makes forces and torques commensurable. A soft finger adds two torsion
primitives per contact, ``[n_i ; ((p_i - c) x n_i +- gamma n_i) / L]``: with the cone edges they bound the contact's
wrenches by the linear soft-finger model ``|f_t| / mu + |tau_n| / gamma <= f_n`` (``gamma`` [m] is the torsional
friction coefficient, the torsional moment the contact resists per newton of normal force).

* ``"L1"`` grasp wrench space: the convex hull of all primitives (the sum of the normal forces is at most 1).
* ``"Linf"`` grasp wrench space: the Minkowski sum over contacts of ``conv({0} U {w_ij}_j)`` (each normal force is at
  most 1). It is much more expensive (its hull is built contact by contact), use it for analysis, not in generation.

Q1 is the radius of the largest origin-centred ball inside the wrench space, the smallest distance from the origin to
a hull facet, when the origin is strictly inside (force closure), else 0. Q2 is the volume of the wrench space for a
force-closure grasp, else 0. Both are dimensionless: forces are per unit (total or per-contact) normal force and
torques are divided by ``L``.

The batched form builds every wrench of every grasp in one vectorized step, rejects most non-force-closure grasps with
cheap vectorized necessary tests (too few wrenches, wrenches in a lower-dimensional subspace, a separating direction
among a few candidates), and runs qhull only on the remaining grasps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from synergrasp._validation import as_batch, check_choice, check_int, check_positive
from synergrasp.errors import InvalidParameterError

if TYPE_CHECKING:
    from scipy.spatial import ConvexHull

DEFAULT_FRICTION = 0.5
"""Coulomb friction coefficient assumed unless a caller or a file says otherwise."""

DEFAULT_CONE_EDGES = 8
"""Number of edges of the linearized friction cone unless a caller or a file says otherwise."""

DEFAULT_WRENCH_SPACE = "L1"
WRENCH_SPACES = ("L1", "Linf")

FORCE_CLOSURE_TOLERANCE = 1e-9
"""A grasp is force closure when its Q1 exceeds this value (dimensionless wrench units)."""

WRENCH_DIM = 6
_MIN_WRENCHES = WRENCH_DIM + 1  # positively spanning R^6 needs at least 7 vectors
_RANK_TOLERANCE = 1e-9  # relative to the largest singular value
_QHULL_OPTIONS = ("Qt Q0", None)  # fast first, SciPy's default ("Qx Qt" in 6-D) as the fallback
SEPARATION_ITERATIONS = 200
"""Frank-Wolfe steps of the search for a plane that proves a grasp not force closure before its hull is made
(:func:`_maybe_force_closure`; most such grasps are proven in fewer than 100)."""
_SEPARATION_COMPACTION = 20
"""Every this many steps the search drops the grasps it has proven."""


@dataclass(frozen=True)
class GraspQuality:
    """Ferrari-Canny quality of one grasp.

    Attributes:
        epsilon: Q1, radius of the largest origin-centred ball in the wrench space (0 without force closure) [-].
        volume: Q2, volume of the wrench space (0 without force closure) [-].
        force_closure: whether the origin is strictly inside the wrench space (``epsilon > FORCE_CLOSURE_TOLERANCE``).
    """

    epsilon: float
    volume: float
    force_closure: bool


@dataclass(frozen=True, eq=False)
class GraspQualityBatch:
    """Ferrari-Canny quality of a batch of grasps; each field has shape (batch,). See :class:`GraspQuality`."""

    epsilon: np.ndarray
    volume: np.ndarray
    force_closure: np.ndarray

    def __len__(self) -> int:
        return len(self.epsilon)

    def __getitem__(self, index: int) -> GraspQuality:
        return GraspQuality(float(self.epsilon[index]), float(self.volume[index]), bool(self.force_closure[index]))


def tangent_basis(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents ``t1, t2`` with ``(t1, t2, n)`` a right-handed orthonormal frame.

    Args:
        normals: (..., 3) unit vectors.

    Returns:
        t1, t2: (..., 3) unit vectors, each orthogonal to ``normals`` and to each other, ``t2 = n x t1``.
    """
    normals = np.asarray(normals, dtype=np.float64)
    least_aligned = np.argmin(np.abs(normals), axis=-1)
    axis = np.eye(3)[least_aligned]
    t1 = np.cross(normals, axis)
    t1 /= np.linalg.norm(t1, axis=-1, keepdims=True)
    t2 = np.cross(normals, t1)
    return t1, t2


def contact_wrenches(
    points: np.ndarray,
    normals: np.ndarray,
    center: np.ndarray,
    torque_scale: np.ndarray | float,
    *,
    friction: float = DEFAULT_FRICTION,
    cone_edges: int = DEFAULT_CONE_EDGES,
    torsion: float = 0.0,
) -> np.ndarray:
    """Primitive contact wrenches of a batch of grasps (no input checks; see :func:`ferrari_canny_batch`).

    Args:
        points: (batch, n, 3) contact points, object frame [m].
        normals: (batch, n, 3) inward unit surface normals, object frame.
        center: (batch, 3) torque reference point (centre of mass), object frame [m].
        torque_scale: (batch,) or scalar characteristic length L dividing torques [m].
        friction: Coulomb coefficient mu [-]; with 0 each contact has one primitive, its normal.
        cone_edges: number m of friction cone edges.
        torsion: torsional friction coefficient gamma of a soft finger [m]; 0 for hard fingers.

    Returns:
        (batch, n, g, 6) wrenches ``[force ; torque / L]`` per unit normal force, with ``g = m`` (1 if friction is 0)
        plus 2 when ``torsion > 0``.
    """
    points = np.asarray(points, dtype=np.float64)
    normals = np.asarray(normals, dtype=np.float64)
    scale = np.broadcast_to(np.asarray(torque_scale, dtype=np.float64), points.shape[:1])
    arms = points - np.asarray(center, dtype=np.float64)[:, None, :]  # (B, n, 3)
    if friction > 0:
        t1, t2 = tangent_basis(normals)
        angles = 2.0 * np.pi * np.arange(cone_edges) / cone_edges
        cos, sin = np.cos(angles)[:, None], np.sin(angles)[:, None]
        forces = normals[:, :, None, :] + friction * (cos * t1[:, :, None, :] + sin * t2[:, :, None, :])
    else:
        forces = normals[:, :, None, :]
    torques = np.cross(arms[:, :, None, :], forces)
    if torsion > 0:
        normal_torque = np.cross(arms, normals)[:, :, None, :]
        spin = np.array([1.0, -1.0])[:, None] * torsion * normals[:, :, None, :]
        forces = np.concatenate([forces, np.repeat(normals[:, :, None, :], 2, axis=2)], axis=2)
        torques = np.concatenate([torques, normal_torque + spin], axis=2)
    return np.concatenate([forces, torques / scale[:, None, None, None]], axis=-1)


def _maybe_force_closure(wrenches: np.ndarray, active: np.ndarray) -> np.ndarray:
    """Necessary test for force closure, vectorized over the batch.

    Args:
        wrenches: (batch, k, 6) primitive wrenches; rows where ``active`` is False are ignored.
        active: (batch, k) bool.

    Returns:
        (batch,) bool, False where the grasp is certainly not force closure (Q1 <= FORCE_CLOSURE_TOLERANCE):
        fewer than 7 wrenches, wrenches in a lower-dimensional subspace, or all wrenches on one side of a plane
        through the origin whose normal is one of a few candidates (the mean wrench, the mean force, the mean
        torque, the coordinate axes) or is found by :func:`_separated_by_descent`.
    """
    masked = np.where(active[..., None], wrenches, 0.0)
    enough = active.sum(axis=1) >= _MIN_WRENCHES
    singular = np.linalg.svd(masked, compute_uv=False)  # (B, 6)
    full_rank = singular[:, -1] > _RANK_TOLERANCE * np.maximum(singular[:, 0], np.finfo(float).tiny)

    mean = masked.sum(axis=1)
    force_mean = np.concatenate([mean[:, :3], np.zeros_like(mean[:, 3:])], axis=1)
    torque_mean = np.concatenate([np.zeros_like(mean[:, :3]), mean[:, 3:]], axis=1)
    axes = np.concatenate([np.eye(WRENCH_DIM), -np.eye(WRENCH_DIM)])
    candidates = np.concatenate(
        [np.stack([mean, force_mean, torque_mean], axis=1), np.broadcast_to(axes, (len(mean), *axes.shape))], axis=1
    )
    norms = np.linalg.norm(candidates, axis=-1, keepdims=True)
    candidates = np.where(norms > 0, candidates / np.where(norms > 0, norms, 1.0), 0.0)
    # A hull inside {x : u.x >= -tol} cannot hold a ball of radius > tol about the origin.
    projections = np.einsum("bdc,bkc->bdk", candidates, masked)
    projections = np.where(active[:, None, :], projections, np.inf)
    separated = np.any((norms[..., 0] > 0) & (projections.min(axis=2) >= -FORCE_CLOSURE_TOLERANCE), axis=1)
    rest = np.flatnonzero(enough & full_rank & ~separated)
    separated[rest] = _separated_by_descent(masked[rest], active[rest], mean[rest] / active[rest].sum(axis=1)[:, None])
    return enough & full_rank & ~separated


def _separated_by_descent(wrenches: np.ndarray, active: np.ndarray, start: np.ndarray,
                          iterations: int = SEPARATION_ITERATIONS) -> np.ndarray:
    """(B,) bool: a plane through the origin found with every active wrench of ``wrenches`` (B, k, 6) on one side
    (within ``FORCE_CLOSURE_TOLERANCE``), which proves Q1 <= the tolerance without a hull.

    Frank-Wolfe steps toward the point of the wrenches' hull nearest the origin, from ``start`` (B, 6), a point of
    the hull: at a point ``x``, if no wrench lies farther than the tolerance behind the plane through the origin
    normal to ``x`` (``min w . x >= -tol |x|``), the hull lies on one side of it; else ``x`` moves to the point
    nearest the origin on the segment to the wrench most behind. Where the origin lies outside the hull, ``x`` tends
    to the nearest point and the test succeeds; where a ball about it fits inside, it never does.
    """
    found = np.zeros(len(start), dtype=bool)
    pending = np.arange(len(start))  # the rows not proven yet, whose arrays the loop holds
    x = start.copy()
    for iteration in range(iterations):
        if iteration % _SEPARATION_COMPACTION == 0:  # drop the rows proven since
            keep = ~found[pending]
            pending, x = pending[keep], x[keep]
            w, on = wrenches[pending], active[pending]
            rows = np.arange(len(pending))
        if not len(pending):
            break
        projections = np.where(on, np.einsum("bkc,bc->bk", w, x), np.inf)
        most_behind = np.argmin(projections, axis=1)
        norm = np.linalg.norm(x, axis=1)
        found[pending] |= (norm > 0) & (projections[rows, most_behind] >= -FORCE_CLOSURE_TOLERANCE * norm)
        step = x - w[rows, most_behind]
        squared = np.einsum("bc,bc->b", step, step)
        fraction = np.clip(np.einsum("bc,bc->b", x, step) / np.where(squared > 0, squared, 1.0), 0.0, 1.0)
        x -= fraction[:, None] * step
    return found


def _convex_hull(points: np.ndarray) -> ConvexHull | None:
    """qhull of ``points`` (k, 6), or None when it fails (flat or degenerate input).

    Without pre-merging ("Q0") qhull is 2-3 times faster on grasp wrench sets and gives the same facets (checked to
    1e-14 against the default options); on the rare precision error it is retried with SciPy's default options
    (exact pre-merges). Options that rescale the input ("Qbb") are avoided: SciPy applies them to the caller's array.
    SciPy's spatial package is imported here, not with the module: the command line's parser reads this module's
    defaults and would pay a second for it.
    """
    from scipy.spatial import ConvexHull, QhullError

    for options in _QHULL_OPTIONS:
        try:
            return ConvexHull(points, qhull_options=options)
        except (QhullError, ValueError):
            continue
    return None


def _hull_quality(points: np.ndarray) -> tuple[float, float]:
    """(Q1, Q2) of the convex hull of ``points`` (k, 6); (0, 0) when degenerate or without force closure."""
    hull = _convex_hull(points)
    if hull is None:
        return 0.0, 0.0
    epsilon = float(np.min(-hull.equations[:, -1]))
    if epsilon <= FORCE_CLOSURE_TOLERANCE:
        return 0.0, 0.0
    return epsilon, float(hull.volume)


def _minkowski_vertices(contact_sets: list[np.ndarray]) -> np.ndarray:
    """Candidate vertices of the Minkowski sum of ``conv({0} U W_i)`` over contacts, pruned contact by contact.

    Args:
        contact_sets: per contact, (g, 6) primitive wrenches.

    Returns:
        (k, 6) points whose convex hull is the L-infinity wrench space.
    """
    total = np.zeros((1, WRENCH_DIM))
    for wrenches in contact_sets:
        with_zero = np.concatenate([np.zeros((1, WRENCH_DIM)), wrenches])
        total = (total[:, None, :] + with_zero[None, :, :]).reshape(-1, WRENCH_DIM)
        if len(total) > _MIN_WRENCHES:
            hull = _convex_hull(total)
            if hull is not None:  # else still lower-dimensional: keep every point
                total = total[hull.vertices]
    return total


def ferrari_canny_batch(
    points: np.ndarray,
    normals: np.ndarray,
    center: np.ndarray,
    torque_scale: np.ndarray | float,
    mask: np.ndarray | None = None,
    *,
    friction: float = DEFAULT_FRICTION,
    cone_edges: int = DEFAULT_CONE_EDGES,
    wrench_space: str = DEFAULT_WRENCH_SPACE,
    torsion: float = 0.0,
) -> GraspQualityBatch:
    """Ferrari-Canny Q1 and Q2 of many grasps at once.

    Args:
        points: (batch, n, 3) contact points, object frame [m]; a single (n, 3) grasp is a batch of one.
        normals: (batch, n, 3) inward surface normals at the contacts, object frame (normalized here).
        center: (3,) or (batch, 3) torque reference point, the object's centre of mass, object frame [m].
        torque_scale: scalar or (batch,) characteristic length L, e.g. the object's bounding radius [m].
        mask: (batch, n) bool, which contacts are active (default: all). Inactive rows may hold any finite values.
        friction: Coulomb friction coefficient mu >= 0 [-].
        cone_edges: number of edges of the linearized friction cone (>= 3).
        wrench_space: ``"L1"`` (sum of normal forces <= 1) or ``"Linf"`` (each normal force <= 1; expensive).
        torsion: soft-finger torsional friction coefficient gamma >= 0 [m]; 0 for hard fingers.

    Returns:
        :class:`GraspQualityBatch` with epsilon (batch,), volume (batch,), force_closure (batch,) bool. Degenerate
        grasps (fewer than 7 wrenches, wrenches in a subspace, qhull failures) get 0, 0, False; never an exception.
    """
    shape = np.shape(points)
    n_contacts = shape[-2] if len(shape) >= 2 else 0
    points, single = as_batch("points", points, (n_contacts, 3))
    normals, _ = as_batch("normals", normals, (n_contacts, 3))
    batch = len(points)
    if len(normals) != batch:
        raise InvalidParameterError(
            f"The 'normals' parameter must have the shape of 'points' {points.shape}. Got {normals.shape} instead."
        )
    lengths = np.linalg.norm(normals, axis=-1, keepdims=True)
    if np.any(lengths < 1e-12):
        raise InvalidParameterError("The 'normals' parameter must hold non-zero vectors. Got a zero vector instead.")
    normals = normals / lengths
    center, _ = as_batch("center", center, (3,))
    if len(center) not in (1, batch):
        raise InvalidParameterError(
            f"The 'center' parameter must have shape (3,) or ({batch}, 3). Got {center.shape} instead."
        )
    center = np.broadcast_to(center, (batch, 3))
    scale = np.asarray(torque_scale, dtype=np.float64)
    bad_shape = scale.ndim > 1 or (scale.ndim == 1 and len(scale) not in (1, batch))
    if bad_shape or not np.all(np.isfinite(scale) & (scale > 0)):
        raise InvalidParameterError(
            f"The 'torque_scale' parameter must be a positive number or ({batch},) positive numbers. "
            f"Got {scale!r} instead."
        )
    scale = np.broadcast_to(scale.reshape(-1) if scale.ndim else scale, (batch,))
    if mask is None:
        active_contacts = np.ones((batch, n_contacts), dtype=bool)
    else:
        active_contacts = np.asarray(mask)
        if single and active_contacts.shape == (n_contacts,):
            active_contacts = active_contacts[None]
        if active_contacts.shape != (batch, n_contacts) or active_contacts.dtype != bool:
            raise InvalidParameterError(
                f"The 'mask' parameter must be a bool array of shape ({batch}, {n_contacts}). "
                f"Got {active_contacts.dtype} of shape {active_contacts.shape} instead."
            )
    friction = check_positive("friction", friction, allow_zero=True)
    cone_edges = check_int("cone_edges", cone_edges, minimum=3)
    wrench_space = check_choice("wrench_space", wrench_space, WRENCH_SPACES)
    torsion = check_positive("torsion", torsion, allow_zero=True)

    wrenches = contact_wrenches(
        points, normals, center, scale, friction=friction, cone_edges=cone_edges, torsion=torsion
    )  # (B, n, g, 6)
    per_contact = wrenches.shape[2]
    active = np.repeat(active_contacts[:, :, None], per_contact, axis=2)
    flat = wrenches.reshape(batch, n_contacts * per_contact, WRENCH_DIM)
    flat_active = active.reshape(batch, n_contacts * per_contact)

    epsilon = np.zeros(batch)
    volume = np.zeros(batch)
    if n_contacts > 0 and batch > 0:
        for b in np.flatnonzero(_maybe_force_closure(flat, flat_active)):
            if wrench_space == "L1":
                epsilon[b], volume[b] = _hull_quality(flat[b, flat_active[b]])
            else:
                sets = [wrenches[b, i] for i in np.flatnonzero(active_contacts[b])]
                epsilon[b], volume[b] = _hull_quality(_minkowski_vertices(sets))
    return GraspQualityBatch(epsilon=epsilon, volume=volume, force_closure=epsilon > FORCE_CLOSURE_TOLERANCE)


def ferrari_canny(
    points: np.ndarray,
    normals: np.ndarray,
    center: np.ndarray,
    torque_scale: float,
    *,
    friction: float = DEFAULT_FRICTION,
    cone_edges: int = DEFAULT_CONE_EDGES,
    wrench_space: str = DEFAULT_WRENCH_SPACE,
    torsion: float = 0.0,
) -> GraspQuality:
    """Ferrari-Canny Q1 and Q2 of one grasp; arguments as in :func:`ferrari_canny_batch`.

    Args:
        points: (n, 3) contact points, object frame [m].
        normals: (n, 3) inward surface normals, object frame.
        center: (3,) torque reference point, the object's centre of mass [m].
        torque_scale: characteristic length L dividing torques [m].

    Returns:
        :class:`GraspQuality`.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2:
        raise InvalidParameterError(f"The 'points' parameter must have shape (n, 3). Got shape {points.shape} instead.")
    check_positive("torque_scale", torque_scale)
    result = ferrari_canny_batch(
        points[None],
        np.asarray(normals, dtype=np.float64)[None],
        center,
        torque_scale,
        friction=friction,
        cone_edges=cone_edges,
        wrench_space=wrench_space,
        torsion=torsion,
    )
    return result[0]
