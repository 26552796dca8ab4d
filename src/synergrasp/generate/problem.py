"""The feasibility problem of paper 2, eq. (1), as weighted residuals with analytic Jacobians, batched over trials.

Variables of one trial: the hand root position ``h`` (3,) [m] and orientation ``R`` (3, 3) in the object frame, and
the actuated coordinates ``a`` (na,) [rad] (every joint follows through the coupling, ``q = C a + o``). A step is
``x = (dh, dw, da)`` (3 + 3 + na): ``h <- h + dh``, ``R <- R exp([dw]x)`` (a rotation vector in the root frame, so
``R`` stays a proper rotation), ``a <- clip(a + da)`` into the bounds that keep every coupled joint within its limits.

Constraints ``g_i <= alpha_i`` of eq. (1) become residuals ``r_i = w_i max(g_i, 0)`` (or equalities), and
``min ||alpha||`` becomes ``min sum_i r_i^2`` (see docs/generation.md). Every row is measured at the collision geoms'
*witness points*: each geom's deepest point inside, or closest point to, the object, tracked per trial in the geom
frame and improved at every evaluation (the best of a few fixed probe points of the geom, then projected steps
``x <- proj_G(x - |sd(x)| grad sd(x))``). By the envelope theorem the gradient of ``min_{x in G} sd(x)`` is that of sd
at the witness point held fixed to the geom, so its Jacobian is a point Jacobian.

* contact, per contacting geom (:meth:`GraspProblem.contact_set`: the geoms already near the object and each
  finger's closest one): ``w_c (sd - d_target)``, the link on the surface (``d_target`` a fraction of the contact
  tolerance, so it touches without pressing);
* non-penetration, per geom: ``w_p max(0, m - sd)``;
* net wrench (6 rows): ``w_f sum n_g`` and ``w_f sum (x_g - c) x n_g / L`` over the contacting geoms' inward unit
  normals ``n_g``: zero when unit normal forces are in equilibrium, the squeeze of a force-closure grasp;
* self-collision, per pair of links that may collide (:mod:`synergrasp.grasp.self_collision`; none for the
  built-in hands): ``w_p max(0, m - d)`` of their closest contact's signed distance ``d`` (MuJoCo's collision).

Joint limits are the box constraint of the projection. The Jacobians are analytic (kinematic point and axis
Jacobians of :mod:`synergrasp.robots.kinematics`, chained with the signed distance gradient); the normals' variation
uses the Hessian of sd by central differences of its gradient.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np

from synergrasp.grasp.contacts import (
    CollisionGeom,
    SignedDistanceObject,
    Tolerances,
    hand_collision_geoms,
    hand_surface_points,
    points_in_object_frame,
)
from synergrasp.grasp.self_collision import SelfCollisionPairs, self_collision_pairs, self_contacts
from synergrasp.robots.hand_closing import actuated_bounds
from synergrasp.robots.kinematics import body_poses, point_jacobians
from synergrasp.robots.model import RobotModel
from synergrasp.spatial import matrix_exp, skew

POSE_DOF = 6
WRENCH_DIM = 6
PROBE_DIVISIONS = 2
"""Probe points of a geom are its surface samples at (largest extent / this) spacing."""


@dataclass(frozen=True)
class Weights:
    """Residual weights and targets of the problem.

    Attributes:
        contact: weight of the contact rows [-] (signed distance [m] of a contacting geom to its target).
        force_closure: weight of the net-wrench rows [m] (a unit normal force of imbalance costs this distance).
        penetration: weight of the non-penetration rows [-].
        contact_target: signed distance the contacting geoms are pulled to, as a fraction of the contact tolerance.
        penetration_margin: clearance the geoms are pushed to [m] (0: touching allowed).
        contact_set_distance: geoms this close to the object at the start are contacting [m] (plus each finger's
            closest geom).
    """

    contact: float = 1.0
    force_closure: float = 0.01
    penetration: float = 3.0
    contact_target: float = 0.25
    penetration_margin: float = 2.5e-4
    contact_set_distance: float = 5e-3


@dataclass(frozen=True, eq=False)
class GraspProblem:
    """The immutable description of one generation problem: hand, object, which sites are pulled, the weights."""

    hand: RobotModel
    obj: SignedDistanceObject
    weights: Weights = Weights()
    tolerances: Tolerances = Tolerances()
    finger_sites: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        if not self.finger_sites:
            sites = self.hand.fingertip_sites or self.hand.contact_sites[:1]
            object.__setattr__(self, "finger_sites", tuple(sites))

    @property
    def n_variables(self) -> int:
        return POSE_DOF + self.hand.na

    @cached_property
    def geoms(self) -> tuple[CollisionGeom, ...]:
        return hand_collision_geoms(self.hand)

    @cached_property
    def geom_bodies(self) -> np.ndarray:
        """(G,) int body of each collision geom."""
        return np.array([g.body for g in self.geoms], dtype=np.int64)

    @cached_property
    def geom_local_position(self) -> np.ndarray:
        """(G, 3) [m] each geom's origin in its body frame."""
        return np.stack([g.position for g in self.geoms])

    @cached_property
    def geom_local_rotation(self) -> np.ndarray:
        """(G, 3, 3) each geom's orientation in its body frame."""
        return np.stack([g.rotation for g in self.geoms])

    @cached_property
    def _probe_sets(self) -> list[np.ndarray]:
        """Each geom's probes (n_g, 3) [m] in its geom frame, distinct."""
        sets = []
        for geom in self.geoms:
            spacing = max(2.0 * float(np.max(geom.size)), 1e-3) / PROBE_DIVISIONS
            local = (geom.surface_samples(spacing) - geom.position) @ geom.rotation  # body -> geom frame
            sets.append(np.unique(np.round(local, 12), axis=0))
        return sets

    @cached_property
    def geom_probes(self) -> np.ndarray:
        """(G, P, 3) [m] a few surface points of each geom in its geom frame (corners, edge midpoints, ...), padded
        to the most any geom has by repeating its first (:attr:`probe_mask` tells its own).

        Every evaluation of the witness points also looks at these: the signed distance of a non-convex object is
        not convex, and a witness point can stall in a local minimum while a corner of its geom is deeper.
        """
        width = max(len(p) for p in self._probe_sets)
        return np.stack([np.concatenate([p, np.repeat(p[:1], width - len(p), axis=0)]) for p in self._probe_sets])

    @cached_property
    def probe_mask(self) -> np.ndarray:
        """(G, P) bool: which of :attr:`geom_probes` are the geom's own, not padding."""
        counts = np.array([len(p) for p in self._probe_sets])
        return np.arange(self.geom_probes.shape[1])[None] < counts[:, None]

    @cached_property
    def motion_scale(self) -> np.ndarray:
        """(6 + na,) bound on how far [m] any hand point moves per unit of each step variable: 1 for the translation,
        the hand's reach from the root for the rotation, :func:`actuated_speeds` for the actuated coordinates."""
        samples = hand_surface_points(self.hand, _SPEED_SPACING)
        poses = body_poses(self.hand, self.hand.joints_from_actuated(np.zeros(self.hand.na)))
        points = poses.position[samples.body] + np.einsum("nij,nj->ni", poses.rotation[samples.body], samples.local)
        reach = float(np.linalg.norm(points, axis=1).max())
        return np.concatenate([np.ones(3), np.full(3, reach), actuated_speeds(self.hand)])

    @property
    def n_residuals(self) -> int:
        return 2 * len(self.geoms) + WRENCH_DIM + len(self.self_pairs)

    @cached_property
    def self_pairs(self) -> SelfCollisionPairs:
        """The hand's self-collision pairs (none for hands whose links never collide with each other)."""
        return self_collision_pairs(self.hand)

    @cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return actuated_bounds(self.hand)

    @cached_property
    def finger_geoms(self) -> np.ndarray:
        """(nfinger, G) bool: the geoms moved by each fingertip's chain only (from its body up to the root body)."""
        tree = self.hand.tree
        chains = []
        for name in self.finger_sites:
            chain, body = set(), int(tree.site_body[self.hand.site_index(name)])
            while body > 0:
                chain.add(body)
                body = int(tree.body_parent[body])
            chains.append(chain)
        return np.array([[g.body in chain for g in self.geoms] for chain in chains], dtype=bool).reshape(-1, len(self.geoms))

    def contact_set(self, distance: np.ndarray) -> np.ndarray:
        """(B, G) bool contacting geoms for geom signed distances (B, G) [m]: those within ``contact_set_distance``
        and each finger's closest geom."""
        chosen = distance <= self.weights.contact_set_distance
        for mask in self.finger_geoms:
            if mask.any():
                columns = np.flatnonzero(mask)
                closest = columns[np.argmin(distance[:, columns], axis=1)]
                chosen[np.arange(len(distance)), closest] = True
        return chosen

    @property
    def contact_target(self) -> float:
        """[m] the signed distance the contacting geoms are pulled to."""
        return self.weights.contact_target * self.tolerances.contact_distance


_SPEED_SPACING = 0.01  # [m] surface samples used to bound point speeds


@lru_cache(maxsize=16)
def actuated_speeds(hand: RobotModel) -> np.ndarray:
    """(na,) [m/rad] per actuated coordinate, a bound on the speed of any point of the hand's collision geoms.

    For a coordinate driving joints ``j`` by ``q_j = C_jk a_k + o_j``: ``sum_j |C_jk| r_j`` with ``r_j`` the largest
    distance from joint j's anchor to a surface sample of a geom it moves (1 for slide joints), at the zero
    configuration (the distances from an anchor to the points it carries do not change with the joint angles).
    """
    geoms = hand_collision_geoms(hand)
    tree = hand.tree
    poses = body_poses(hand, hand.joints_from_actuated(np.zeros(hand.na)))
    samples = hand_surface_points(hand, _SPEED_SPACING)
    points = poses.position[samples.body] + np.einsum("nij,nj->ni", poses.rotation[samples.body], samples.local)
    speed = np.zeros(hand.na)
    for k in range(hand.na):
        for j in np.flatnonzero(np.abs(hand.coupling[:, k]) > 1e-12):
            body = int(tree.joint_body[j])
            downstream = np.array([body in tree.body_ancestors[g.body] for g in geoms])
            on = np.isin(samples.geom, np.flatnonzero(downstream))
            anchor = poses.position[body] + poses.rotation[body] @ tree.joint_pos[j]
            reach = np.linalg.norm(points[on] - anchor, axis=1).max() if tree.joint_is_hinge[j] and on.any() else 1.0
            speed[k] += abs(hand.coupling[j, k]) * reach
    return speed


@dataclass(frozen=True, eq=False)
class Linearization:
    """Residuals and Jacobians of a batch of trials at one configuration.

    Attributes:
        residual: (batch, m) weighted residuals.
        jacobian: (batch, m, 6 + na) their derivatives with respect to the step ``(dh [m], dw [rad], da [rad])``.
        witness: (batch, ngeom, 3) [m] each geom's witness point in the geom frame.
        penetration_sd: (batch, ngeom) [m] signed distance at the witness points.
    """

    residual: np.ndarray
    jacobian: np.ndarray
    witness: np.ndarray
    penetration_sd: np.ndarray

    @property
    def cost(self) -> np.ndarray:
        """(batch,) half the squared residual norm."""
        return 0.5 * np.einsum("bm,bm->b", self.residual, self.residual)


@dataclass(frozen=True, eq=False)
class _Frames:
    """Every body's pose and Jacobians in the root frame, for a batch of actuated configurations."""

    body_position: np.ndarray  # (B, nbody, 3) [m] body origins
    body_rotation: np.ndarray  # (B, nbody, 3, 3)
    origin_jacobian: np.ndarray  # (B, nbody, 3, na) [m/rad] of the body origins
    angular_jacobian: np.ndarray  # (B, nbody, 3, na) [1] of the body orientations


def _frames(hand: RobotModel, actuated: np.ndarray) -> _Frames:
    """Body poses and Jacobians from :func:`~synergrasp.robots.kinematics.point_jacobians` of four points per body.

    The body origin ``o`` and the tips of its unit axes ``o + u_k`` give the rotation (``u_k``) and, from
    ``D_k = J(o + u_k) - J(o) = omega x u_k``, the angular Jacobian ``omega = 1/2 sum_k u_k x D_k``.
    """
    q = hand.joints_from_actuated(actuated)
    nbody = len(hand.tree.body_names)
    bodies = np.repeat(np.arange(nbody), 4)
    points = np.tile(np.vstack([np.zeros(3), np.eye(3)]), (nbody, 1))
    position, J = point_jacobians(hand, q, bodies, points, actuated=True)
    position = position.reshape(len(q), nbody, 4, 3)
    J = J.reshape(len(q), nbody, 4, 3, hand.na)
    axes = position[:, :, 1:] - position[:, :, :1]  # (B, nb, 3 axes, 3)
    difference = J[:, :, 1:] - J[:, :, :1]  # (B, nb, 3 axes, 3, na)
    angular = 0.5 * np.cross(axes[..., None, :], np.moveaxis(difference, -1, -2)).sum(axis=2)  # (B, nb, na, 3)
    return _Frames(
        body_position=position[:, :, 0],
        body_rotation=np.swapaxes(axes, -1, -2),
        origin_jacobian=J[:, :, 0],
        angular_jacobian=np.swapaxes(angular, -1, -2),
    )


def _point_jacobians(frames: _Frames, rows: np.ndarray, bodies: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(..., 3, na) root-frame Jacobians of points (..., 3) [m, root frame] fixed to ``bodies`` in configurations
    ``rows`` of the batch (int arrays broadcast to the points' leading shape)."""
    lever = points - frames.body_position[rows, bodies]
    return frames.origin_jacobian[rows, bodies] - skew(lever) @ frames.angular_jacobian[rows, bodies]


def _pose_jacobian(R: np.ndarray, p_root: np.ndarray, J_root: np.ndarray, translate: bool) -> np.ndarray:
    """(B, K, 3, 6 + na) object-frame derivative of ``h + R p_root`` (or of ``R p_root`` for directions)."""
    B, K = p_root.shape[:2]
    out = np.zeros((B, K, 3, POSE_DOF + J_root.shape[-1]))
    if translate:
        out[..., :3] = np.eye(3)
    out[..., 3:6] = -(R[:, None] @ skew(p_root))
    out[..., 6:] = R[:, None] @ J_root
    return out


def geom_poses(problem: GraspProblem, position: np.ndarray, rotation: np.ndarray, frames: _Frames) -> tuple[np.ndarray, np.ndarray]:
    """Poses of the collision geoms in the object frame: positions (B, G, 3) [m], rotations (B, G, 3, 3)."""
    return geom_poses_from_bodies(problem, position, rotation, frames.body_position, frames.body_rotation)


def geom_poses_from_bodies(
    problem: GraspProblem, position: np.ndarray, rotation: np.ndarray, body_position: np.ndarray, body_rotation: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Geom poses (B, G, 3) [m], (B, G, 3, 3) in the object frame from body poses (B, nbody, 3), (B, nbody, 3, 3) in
    the root frame and the root pose ``position`` (B, 3) [m], ``rotation`` (B, 3, 3) in the object frame."""
    bodies = problem.geom_bodies
    Rb = body_rotation[:, bodies]
    p_root = body_position[:, bodies] + (Rb @ problem.geom_local_position[:, :, None])[..., 0]
    R_root = Rb @ problem.geom_local_rotation
    return (
        position[:, None, :] + p_root @ np.swapaxes(rotation, 1, 2),
        rotation[:, None] @ R_root,
    )


_MIN_STEP = 1e-3  # [m]


def project_witness(
    problem: GraspProblem,
    geom_p: np.ndarray,
    geom_R: np.ndarray,
    witness: np.ndarray,
    steps: int = 2,
    columns: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Improve witness points (B, G, 3) [m] (geom frames) toward each geom's minimum of sd; never makes one worse.

    Args:
        geom_p: (B, G, 3) [m], geom_R (B, G, 3, 3): the geoms' poses in the object frame.
        steps: projected steps ``x <- proj_G(x - max(|sd|, 1 mm) grad sd)``.
        columns: (G',) int the geoms (indices into ``problem.geoms``) the arrays hold, if not all of them.

    Returns:
        The witness points (B, G, 3) [m] (geom frames) and their signed distances (B, G) [m].
    """
    obj = problem.obj
    columns = np.arange(len(problem.geoms)) if columns is None else np.asarray(columns)
    probes = problem.geom_probes[columns]  # (G, P, 3)
    own = problem.probe_mask[columns]  # (G, P): padding repeats a geom's first probe, so it never wins the argmin
    probe_x = geom_p[:, :, None, :] + probes[None] @ np.swapaxes(geom_R, -1, -2)
    probe_sd = np.full(probe_x.shape[:3], np.inf)
    probe_sd[:, own] = obj.signed_distance(probe_x[:, own])
    best = np.argmin(probe_sd, axis=2)  # (B, G)
    x = geom_p + np.einsum("bgij,bgj->bgi", geom_R, witness)
    sd = obj.signed_distance(x)
    replace = probe_sd[np.arange(len(x))[:, None], np.arange(x.shape[1])[None], best] < sd
    witness = np.where(replace[..., None], probes[np.arange(x.shape[1])[None], best], witness)
    x = geom_p + np.einsum("bgij,bgj->bgi", geom_R, witness)
    sd, gradient = obj.signed_distance_and_gradient(x)
    for _ in range(steps):
        moved = x - np.maximum(np.abs(sd), _MIN_STEP)[..., None] * gradient
        local = np.einsum("bgji,bgj->bgi", geom_R, moved - geom_p)
        candidate = np.empty_like(local)
        for group in _projection_groups(problem, tuple(int(c) for c in columns)):
            if len(group) == 1:
                candidate[:, group[0]] = problem.geoms[columns[group[0]]].project_local(local[:, group[0]])
            else:  # geoms of one mesh (the Shadow hand's four distal links): one query for all their points
                candidate[:, group] = problem.geoms[columns[group[0]]].project_local(local[:, group])
        x_new = geom_p + np.einsum("bgij,bgj->bgi", geom_R, candidate)
        sd_new, gradient_new = obj.signed_distance_and_gradient(x_new)
        better = sd_new < sd
        witness = np.where(better[..., None], candidate, witness)
        x = np.where(better[..., None], x_new, x)
        sd = np.where(better, sd_new, sd)
        gradient = np.where(better[..., None], gradient_new, gradient)
    return witness, sd


def _projection_groups(problem: GraspProblem, columns: tuple[int, ...]) -> list[list[int]]:
    """Positions in ``columns`` grouped by the mesh their geoms share (a primitive geom alone): the geoms of one
    :class:`~synergrasp.grasp.mesh_geom.MeshGeometry` project their points in one query (the same points)."""
    groups: dict[int, list[int]] = {}
    for position, column in enumerate(columns):
        mesh = problem.geoms[column].mesh
        groups.setdefault(id(mesh) if mesh is not None else -1 - position, []).append(position)
    return list(groups.values())


_SEED_SPACING = 0.012  # [m] surface samples used to seed the witness points


def initial_witness(problem: GraspProblem, position: np.ndarray, rotation: np.ndarray, actuated: np.ndarray) -> np.ndarray:
    """(B, G, 3) [m] each geom's surface sample of smallest signed distance, in the geom frame."""
    frames = _frames(problem.hand, actuated)
    samples = hand_surface_points(problem.hand, _SEED_SPACING)
    body_position = position[:, None, :] + frames.body_position @ np.swapaxes(rotation, 1, 2)
    body_rotation = rotation[:, None] @ frames.body_rotation
    sd = problem.obj.signed_distance(points_in_object_frame(body_position, body_rotation, samples.body, samples.local))
    witness = np.empty((len(position), len(problem.geoms), 3))
    for g, geom in enumerate(problem.geoms):
        columns = np.flatnonzero(samples.geom == g)
        best = columns[np.argmin(sd[:, columns], axis=1)]
        witness[:, g] = (samples.local[best] - geom.position) @ geom.rotation
    return witness


def _normal_jacobian(obj: SignedDistanceObject, x: np.ndarray, gradient: np.ndarray, dx: np.ndarray) -> np.ndarray:
    """(B, K, 3, n) derivative of the inward unit normal ``-grad sd / |grad sd|`` at points x (B, K, 3) [m] moving as
    dx (B, K, 3, n); the Hessian of sd comes from central differences of its gradient over ``_HESSIAN_STEP``."""
    columns = []
    for axis in range(3):
        offset = np.zeros(3)
        offset[axis] = _HESSIAN_STEP
        _, plus = obj.signed_distance_and_gradient(x + offset)
        _, minus = obj.signed_distance_and_gradient(x - offset)
        columns.append((plus - minus) / (2.0 * _HESSIAN_STEP))
    hessian = np.stack(columns, axis=-1)  # (B, K, 3, 3)
    norm = np.maximum(np.linalg.norm(gradient, axis=-1), 1e-12)
    n = gradient / norm[..., None]
    tangent = np.eye(3) - n[..., :, None] * n[..., None, :]
    return -np.einsum("bkij,bkjl,bklv->bkiv", tangent, hessian, dx) / norm[..., None, None]


_HESSIAN_STEP = 1.5e-3  # [m]


def linearize(
    problem: GraspProblem,
    position: np.ndarray,
    rotation: np.ndarray,
    actuated: np.ndarray,
    witness: np.ndarray,
    contacting: np.ndarray,
    update_witness: bool = True,
) -> Linearization:
    """Residuals and Jacobians at ``(position (B, 3) [m], rotation (B, 3, 3), actuated (B, na) [rad])``.

    ``witness`` (B, G, 3) [m] are the geoms' witness points from the previous evaluation (geom frames); they are
    improved here (unless ``update_witness`` is False: the Jacobian is that of the points held fixed to their geoms)
    and returned in the result. ``contacting`` (B, G) bool marks the geoms pulled onto the surface
    (:meth:`GraspProblem.contact_set`).

    Rows: per geom, contact ``w_c (sd - d_target)`` (contacting geoms only) and non-penetration
    ``w_p max(0, m - sd)``; then the net wrench of unit inward normal forces at the contacting geoms,
    ``w_f sum_g n_g`` and ``w_f sum_g (x_g - c) x n_g / L`` (c the centre of mass, L the bounding radius), whose
    zero is the equilibrium a force-closure grasp squeezes into.
    """
    hand, obj, w = problem.hand, problem.obj, problem.weights
    frames = _frames(hand, actuated)
    geom_p, geom_R = geom_poses(problem, position, rotation, frames)
    if update_witness:
        witness, _ = project_witness(problem, geom_p, geom_R, witness)
    x = geom_p + np.einsum("bgij,bgj->bgi", geom_R, witness)
    geom_sd, geom_gradient = obj.signed_distance_and_gradient(x)
    x_root = np.einsum("bji,bgj->bgi", rotation, x - position[:, None, :])
    J_root = _point_jacobians(frames, np.arange(len(x_root))[:, None], problem.geom_bodies[None], x_root)
    dx = _pose_jacobian(rotation, x_root, J_root, True)
    dsd = np.einsum("bgx,bgxv->bgv", geom_gradient, dx)

    contact_r = w.contact * np.where(contacting, geom_sd - problem.contact_target, 0.0)
    contact_J = w.contact * dsd * contacting[..., None]
    violation = w.penetration_margin - geom_sd
    active = violation > 0
    penetration_r = w.penetration * np.where(active, violation, 0.0)
    penetration_J = -w.penetration * dsd * active[..., None]

    norm = np.maximum(np.linalg.norm(geom_gradient, axis=-1, keepdims=True), 1e-12)
    normal = -geom_gradient / norm * contacting[..., None]  # (B, G, 3) inward unit normals of the contacting geoms
    dn = _normal_jacobian(obj, x, geom_gradient, dx) * contacting[..., None, None]
    scale = 1.0 / float(obj.bounding_radius)
    lever = (x - np.asarray(obj.center_of_mass)) * contacting[..., None]
    force_r = w.force_closure * normal.sum(axis=1)
    force_J = w.force_closure * dn.sum(axis=1)
    torque_r = w.force_closure * scale * np.cross(lever, normal).sum(axis=1)
    dlever = dx * contacting[..., None, None]
    torque_J = w.force_closure * scale * (
        np.cross(dlever, normal[..., None], axis=2) + np.cross(lever[..., None], dn, axis=2)
    ).sum(axis=1)

    self_r, self_J = _self_collision_rows(problem, actuated, frames)
    residual = np.concatenate([contact_r, penetration_r, force_r, torque_r, self_r], axis=1)
    jacobian = np.concatenate([contact_J, penetration_J, force_J, torque_J, self_J], axis=1)
    return Linearization(residual=residual, jacobian=jacobian, witness=witness, penetration_sd=geom_sd)


def _self_collision_rows(problem: GraspProblem, actuated: np.ndarray, frames: _Frames
                         ) -> tuple[np.ndarray, np.ndarray]:
    """The self-collision rows ``w_p max(0, m - d)`` (B, P) of the hand's self-collision pairs, d the signed
    distance of each pair's closest contact, and their Jacobians (B, P, 6 + na): ``-w_p n . (J_2 - J_1)`` of the
    contact point fixed to each body (the root pose does not move one link against another)."""
    pairs = problem.self_pairs
    batch = len(actuated)
    if not len(pairs):
        return np.zeros((batch, 0)), np.zeros((batch, 0, problem.n_variables))
    w = problem.weights
    contacts = self_contacts(problem.hand, problem.hand.joints_from_actuated(actuated))
    violation = w.penetration_margin - contacts.distance
    active = violation > 0
    jacobian = np.zeros((batch, len(pairs), problem.n_variables))
    rows, pair = np.nonzero(active)  # few: most pairs are apart farther than the margin
    if rows.size:
        point = contacts.point[rows, pair]
        J1 = _point_jacobians(frames, rows, pairs.bodies[pair, 0], point)
        J2 = _point_jacobians(frames, rows, pairs.bodies[pair, 1], point)
        jacobian[rows, pair, POSE_DOF:] = -w.penetration * np.einsum("kx,kxa->ka", contacts.normal[rows, pair], J2 - J1)
    return w.penetration * np.where(active, violation, 0.0), jacobian


def linearize_distances(
    problem: GraspProblem, position: np.ndarray, rotation: np.ndarray, actuated: np.ndarray, witness: np.ndarray
) -> np.ndarray:
    """(B, G) [m] the geoms' signed distances at their (improved) witness points, without Jacobians."""
    poses = body_poses(problem.hand, problem.hand.joints_from_actuated(actuated))
    geom_p, geom_R = geom_poses_from_bodies(problem, position, rotation, poses.position, poses.rotation)
    return project_witness(problem, geom_p, geom_R, witness)[1]


def retract(
    problem: GraspProblem, position: np.ndarray, rotation: np.ndarray, actuated: np.ndarray, step: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Apply steps (B, 6 + na): ``h + dh``, ``R exp([dw])``, ``clip(a + da)``."""
    lower, upper = problem.bounds
    new_rotation = rotation @ matrix_exp(step[:, 3:6])
    u, _, vt = np.linalg.svd(new_rotation)  # re-orthonormalize against round-off drift
    new_rotation = u @ vt
    return position + step[:, :3], new_rotation, np.clip(actuated + step[:, 6:], lower, upper)
