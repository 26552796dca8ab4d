"""Contact evaluation and the exact feasibility checks of a grasp, measured on the exact object geometry.

A grasp is a hand root pose ``T_object_root`` (``position`` (batch, 3) [m], ``rotation`` (batch, 3, 3)) plus every
joint of the hand (batch, nj) [rad]. Three measurements decide whether it is *feasible* (DESIGN.md, grasp file):

* **contacts**: the hand's collision geoms (links) whose point closest to the object (the *witness point* the
  penetration search finds) is within ``Tolerances.contact_distance`` (sd <= 2 mm): one contact per touching link,
  wherever along the link it touches. The contact point is the witness projected onto the surface, the normal the
  object's inward normal there. (The count of contact *sites* within the distance is kept as ``site_contacts``.)
* **penetration**: the deepest point of the hand's collision geometry inside the object,
  ``max(0, max_x -sd(x))`` over the hand's geoms (>= 0) [m];
* **epsilon** (Q1) and **volume** (Q2): Ferrari-Canny quality of the contacts (points projected onto the surface,
  inward normals ``-grad sd``), about the object's centre of mass with the bounding radius as torque scale.

Penetration is measured against the object's exact signed distance, for every MuJoCo primitive of the hand (sphere,
capsule, cylinder, box, ellipsoid) and for mesh geoms (their triangles, sampled as :mod:`synergrasp.grasp.mesh_geom`
says; a mesh larger than its limits is refused). It is found in three steps:
surface samples of every geom at a coarse spacing for every grasp; for the (grasp, geom) pairs the coarse samples
cannot clear (``sd`` of the closest sample below the coarse covering radius, so that by the signed distance's
1-Lipschitz property no other point of the geom can be inside), samples at ``Tolerances.sample_spacing``; then a
projected ascent of the depth ``-sd`` over the solid geom from the deepest fine sample. The sampled value is a lower
bound of the true depth, short of it by at most the covering radius before the ascent; the ascent closes that gap.
The argument needs every surface point of a geom within :func:`_covering_radius` of one of its samples at that
spacing: the primitives' grids and Fibonacci caps are built so, the mesh samples are proven so (their module
docstring) and both are tested.

All tolerances live in one frozen dataclass, :class:`Tolerances`, whose :meth:`Tolerances.attrs` go into the grasp
file's attributes.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache
from typing import Protocol

import mujoco
import numpy as np

from synergrasp._validation import as_batch, check_int, check_positive
from synergrasp.errors import InvalidParameterError, ModelError
from synergrasp.grasp.mesh_geom import MeshGeometry, check_mesh_size
from synergrasp.grasp.quality import DEFAULT_CONE_EDGES, DEFAULT_FRICTION, ferrari_canny_batch
from synergrasp.grasp.self_collision import self_penetration
from synergrasp.robots.kinematics import body_poses, site_positions
from synergrasp.robots.model import RobotModel
from synergrasp.spatial import quat_to_matrix


class SignedDistanceObject(Protocol):
    """What the checks need of an object (every :class:`synergrasp.objects.base.GraspObject` has it)."""

    def signed_distance(self, points: object) -> np.ndarray: ...

    def signed_distance_and_gradient(self, points: object) -> tuple[np.ndarray, np.ndarray]: ...

    @property
    def center_of_mass(self) -> np.ndarray: ...

    @property
    def bounding_radius(self) -> float: ...


@dataclass(frozen=True)
class Tolerances:
    """The exact checks' thresholds, in one place.

    Attributes:
        penetration: largest allowed penetration of hand geometry into the object [m].
        contact_distance: a geom counts as a contact when its closest point has ``sd <=`` this [m].
        min_contacts: contacts a feasible grasp needs (a hand with two fingertip sites needs two).
        friction: Coulomb friction coefficient of the Ferrari-Canny quality [-].
        cone_edges: edges of the linearized friction cone.
        sample_spacing: spacing of the fine surface samples of the hand geoms in the penetration check [m].
        coarse_spacing: spacing of the coarse surface samples that clear far-away geoms [m].
    """

    penetration: float = 1e-3
    contact_distance: float = 2e-3
    min_contacts: int = 3
    friction: float = DEFAULT_FRICTION
    cone_edges: int = DEFAULT_CONE_EDGES
    sample_spacing: float = 2e-3
    coarse_spacing: float = 1.6e-2

    def __post_init__(self) -> None:
        check_positive("penetration", self.penetration, allow_zero=True)
        check_positive("contact_distance", self.contact_distance)
        check_int("min_contacts", self.min_contacts, minimum=1)
        check_positive("friction", self.friction, allow_zero=True)
        check_int("cone_edges", self.cone_edges, minimum=3)
        check_positive("sample_spacing", self.sample_spacing)
        check_positive("coarse_spacing", self.coarse_spacing)

    def contacts_required(self, hand: RobotModel) -> int:
        """Contacts a feasible grasp of ``hand`` needs: ``min_contacts``, or 2 for a hand with 2 fingertip sites."""
        fingers = len(hand.fingertip_sites)
        if fingers == 2:
            return min(self.min_contacts, 2)
        return self.min_contacts

    def attrs(self) -> dict[str, float | int]:
        """The tolerances as file attributes, keys prefixed ``tolerance_``."""
        return {f"tolerance_{key}": value for key, value in asdict(self).items()}


@dataclass(frozen=True, eq=False)
class GraspEvaluation:
    """Exact checks of a batch of grasps; every field has the batch as first axis.

    Attributes:
        feasible: (batch,) bool, all checks passed.
        contacts: (batch,) int, collision geoms (links) whose closest point is within the contact distance.
        site_contacts: (batch,) int, contact sites (``hand.contact_sites``) within the contact distance (secondary).
        penetration: (batch,) [m] deepest penetration of the hand's collision geometry into the object or into
            itself (:func:`~synergrasp.grasp.self_collision.self_penetration`; >= 0).
        epsilon, volume: (batch,) Ferrari-Canny Q1 and Q2 of the contacts (0 without force closure).
        contact_mask: (batch, ngeom) bool, which of :func:`hand_collision_geoms` are contacts.
        contact_points: (batch, ngeom, 3) [m] each geom's witness point projected onto the surface, object frame.
        contact_normals: (batch, ngeom, 3) inward unit surface normals there, object frame.
        geom_distance: (batch, ngeom) [m] signed distance of each geom's witness point (see :class:`GeomClearance`).
    """

    feasible: np.ndarray
    contacts: np.ndarray
    site_contacts: np.ndarray
    penetration: np.ndarray
    epsilon: np.ndarray
    volume: np.ndarray
    contact_mask: np.ndarray
    contact_points: np.ndarray
    contact_normals: np.ndarray
    geom_distance: np.ndarray


# ----------------------------------------------------------------------------------------------- hand geometry
_SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX, _MESH = (
    int(mujoco.mjtGeom.mjGEOM_SPHERE),
    int(mujoco.mjtGeom.mjGEOM_CAPSULE),
    int(mujoco.mjtGeom.mjGEOM_ELLIPSOID),
    int(mujoco.mjtGeom.mjGEOM_CYLINDER),
    int(mujoco.mjtGeom.mjGEOM_BOX),
    int(mujoco.mjtGeom.mjGEOM_MESH),
)


@dataclass(frozen=True, eq=False)
class CollisionGeom:
    """One collision geom of a hand, fixed to a body of the kinematic tree.

    Attributes:
        name: MuJoCo geom name.
        body: index into ``hand.tree.body_names``.
        kind: MuJoCo geom type (``mujoco.mjtGeom`` value).
        size: (3,) MuJoCo size [m].
        position: (3,) [m] geom origin in the body frame.
        rotation: (3, 3) geom orientation in the body frame.
        mesh: the triangle mesh in the geom frame (mesh geoms), else None.
    """

    name: str
    body: int
    kind: int
    size: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    mesh: MeshGeometry | None = None

    def surface_samples(self, spacing: float) -> np.ndarray:
        """(n, 3) [m] points on the geom's surface, at most about ``spacing`` apart, in the body frame: every surface
        point lies within :func:`_covering_radius` (``spacing``) of one of them."""
        if self.mesh is not None:
            local = self.mesh.surface_samples(_covering_radius(spacing))
        else:
            local = _surface_samples_local(self.kind, self.size, spacing)
        return local @ self.rotation.T + self.position

    def project_local(self, points: np.ndarray) -> np.ndarray:
        """The closest points (..., 3) of the solid geom to ``points`` (..., 3), both in the geom frame [m].

        Exact for every primitive but the ellipsoid (radial projection); for a mesh geom see
        :meth:`MeshGeometry.project` (the closest point of its surface if the mesh has holes).
        """
        if self.mesh is not None:
            return self.mesh.project(points)
        return _project_local(self.kind, self.size, points)


def _fibonacci_sphere(n: int) -> np.ndarray:
    index = np.arange(n) + 0.5
    z = 1.0 - 2.0 * index / n
    phi = index * math.pi * (3.0 - math.sqrt(5.0))
    rho = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def _count(length: float, spacing: float) -> int:
    return max(2, int(math.ceil(length / spacing)) + 1)


def _rings(radius: float, heights: np.ndarray, spacing: float) -> np.ndarray:
    n_phi = max(3, int(math.ceil(2.0 * math.pi * radius / spacing)))
    phi = 2.0 * math.pi * np.arange(n_phi) / n_phi
    ring = np.stack([radius * np.cos(phi), radius * np.sin(phi)], axis=1)
    return np.concatenate([np.column_stack([ring, np.full(n_phi, z)]) for z in heights])


def _disc(radius: float, z: float, spacing: float) -> np.ndarray:
    points = [np.array([[0.0, 0.0, z]])]
    for rho in np.linspace(0.0, radius, _count(radius, spacing))[1:]:
        points.append(_rings(rho, np.array([z]), spacing))
    return np.concatenate(points)


def _surface_samples_local(kind: int, size: np.ndarray, spacing: float) -> np.ndarray:
    if kind == _SPHERE:
        n = max(12, int(math.ceil(4.0 * math.pi * size[0] ** 2 / spacing**2)))
        return size[0] * _fibonacci_sphere(n)
    if kind == _ELLIPSOID:
        n = max(12, int(math.ceil(4.0 * math.pi * float(np.max(size)) ** 2 / spacing**2)))
        return size * _fibonacci_sphere(n)
    if kind == _CAPSULE:
        radius, half = size[0], size[1]
        side = _rings(radius, np.linspace(-half, half, _count(2 * half, spacing)), spacing)
        cap = radius * _fibonacci_sphere(max(12, int(math.ceil(4.0 * math.pi * radius**2 / spacing**2))))
        caps = np.concatenate([cap[cap[:, 2] >= 0] + [0, 0, half], cap[cap[:, 2] < 0] - [0, 0, half]])
        return np.concatenate([side, caps])
    if kind == _CYLINDER:
        radius, half = size[0], size[1]
        side = _rings(radius, np.linspace(-half, half, _count(2 * half, spacing)), spacing)
        return np.concatenate([side, _disc(radius, half, spacing), _disc(radius, -half, spacing)])
    if kind == _BOX:
        faces = []
        for axis in range(3):
            u, v = [a for a in range(3) if a != axis]
            gu = np.linspace(-size[u], size[u], _count(2 * size[u], spacing))
            gv = np.linspace(-size[v], size[v], _count(2 * size[v], spacing))
            uu, vv = np.meshgrid(gu, gv, indexing="ij")
            for sign in (-1.0, 1.0):
                face = np.zeros((uu.size, 3))
                face[:, u], face[:, v], face[:, axis] = uu.ravel(), vv.ravel(), sign * size[axis]
                faces.append(face)
        return np.concatenate(faces)
    raise ModelError(f"hand geom type {mujoco.mjtGeom(kind).name} is not supported for collision checks")


def _project_local(kind: int, size: np.ndarray, points: np.ndarray) -> np.ndarray:
    if kind == _SPHERE:
        norm = np.linalg.norm(points, axis=-1, keepdims=True)
        return points * np.minimum(1.0, size[0] / np.maximum(norm, 1e-300))
    if kind == _ELLIPSOID:
        scaled = points / size
        norm = np.linalg.norm(scaled, axis=-1, keepdims=True)
        return scaled * np.minimum(1.0, 1.0 / np.maximum(norm, 1e-300)) * size
    if kind == _CAPSULE:
        axis_point = np.zeros_like(points)
        axis_point[..., 2] = np.clip(points[..., 2], -size[1], size[1])
        offset = points - axis_point
        norm = np.linalg.norm(offset, axis=-1, keepdims=True)
        return axis_point + offset * np.minimum(1.0, size[0] / np.maximum(norm, 1e-300))
    if kind == _CYLINDER:
        out = points.copy()
        radial = np.linalg.norm(points[..., :2], axis=-1, keepdims=True)
        out[..., :2] = points[..., :2] * np.minimum(1.0, size[0] / np.maximum(radial, 1e-300))
        out[..., 2] = np.clip(points[..., 2], -size[1], size[1])
        return out
    if kind == _BOX:
        return np.clip(points, -size, size)
    return points


def _mesh_geometry(m: mujoco.MjModel, geom: int, name: str) -> MeshGeometry:
    """The triangles of mesh geom ``geom`` (geom frame), refused up front when larger than the limits."""
    mesh = int(m.geom_dataid[geom])
    start, count = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
    face_start, face_count = int(m.mesh_faceadr[mesh]), int(m.mesh_facenum[mesh])
    check_mesh_size(name, count, face_count)
    if face_count == 0:
        raise ModelError(f"mesh geom {name!r} has no faces; the collision checks need a triangle mesh")
    vertices = np.array(m.mesh_vert[start : start + count], dtype=np.float64)
    faces = np.array(m.mesh_face[face_start : face_start + face_count], dtype=np.int64)
    return MeshGeometry(vertices=vertices, faces=faces)


def _shared_mesh(meshes: dict[int, MeshGeometry], m: mujoco.MjModel, geom: int, name: str) -> MeshGeometry:
    """The :class:`MeshGeometry` of mesh geom ``geom``, made once per MuJoCo mesh (kept in ``meshes``)."""
    mesh = int(m.geom_dataid[geom])
    if mesh not in meshes:
        meshes[mesh] = _mesh_geometry(m, geom, name)
    return meshes[mesh]


@lru_cache(maxsize=16)
def hand_collision_geoms(hand: RobotModel) -> tuple[CollisionGeom, ...]:
    """The hand's collision geoms (every geom on a body of the hand with ``contype`` or ``conaffinity`` set).

    Raises:
        ModelError: the hand has no collision geom, or a mesh geom has no faces or more than
            :data:`~synergrasp.grasp.mesh_geom.MAX_MESH_FACES` faces or
            :data:`~synergrasp.grasp.mesh_geom.MAX_MESH_VERTICES` vertices.
    """
    m = hand.mj_model
    tree_index = {int(b): i for i, b in enumerate(hand.tree.mj_body)}
    mount = {body: (p, R) for body, p, R in zip(hand.mount.bodies, hand.mount.position, hand.mount.rotation)}
    geoms = []
    meshes: dict[int, MeshGeometry] = {}  # one per MuJoCo mesh: geoms sharing a mesh share its samples
    for g in range(m.ngeom):
        body = int(m.geom_bodyid[g])
        if (body not in tree_index and body not in mount) or (m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0):
            continue
        kind = int(m.geom_type[g])
        if kind not in (_SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX, _MESH):
            continue  # planes, height fields, SDF plugins: not part of a hand
        position = np.array(m.geom_pos[g], dtype=np.float64)
        rotation = quat_to_matrix(m.geom_quat[g])
        if body in mount:  # a body above the root (a wrist, a forearm): rigid with the root at qpos0
            p_root_body, R_root_body = mount[body]
            position, rotation = p_root_body + R_root_body @ position, R_root_body @ rotation
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
        geoms.append(
            CollisionGeom(
                name=name,
                body=tree_index.get(body, 0),
                kind=kind,
                size=np.array(m.geom_size[g], dtype=np.float64),
                position=position,
                rotation=rotation,
                mesh=_shared_mesh(meshes, m, g, name) if kind == _MESH else None,
            )
        )
    if not geoms:
        raise ModelError(f"{hand.name}: the hand has no collision geom (contype/conaffinity all 0)")
    return tuple(geoms)


@dataclass(frozen=True, eq=False)
class SurfacePoints:
    """Surface samples of all collision geoms of a hand, fixed to bodies.

    Attributes:
        body: (n,) int body index of each point (into ``hand.tree.body_names``).
        local: (n, 3) [m] each point in its body frame.
        geom: (n,) int index into :func:`hand_collision_geoms` of the geom each point lies on.
    """

    body: np.ndarray
    local: np.ndarray
    geom: np.ndarray


@lru_cache(maxsize=32)
def hand_surface_points(hand: RobotModel, spacing: float) -> SurfacePoints:
    """Surface samples of every collision geom of ``hand`` at about ``spacing`` [m] (cached per hand and spacing)."""
    geoms = hand_collision_geoms(hand)
    samples = [geom.surface_samples(spacing) for geom in geoms]
    return SurfacePoints(
        body=np.concatenate([np.full(len(s), geom.body) for s, geom in zip(samples, geoms)]).astype(np.int64),
        local=np.concatenate(samples),
        geom=np.concatenate([np.full(len(s), i) for i, s in enumerate(samples)]).astype(np.int64),
    )


def points_in_object_frame(
    body_position: np.ndarray, body_rotation: np.ndarray, body: np.ndarray, local: np.ndarray
) -> np.ndarray:
    """Points fixed to bodies, in the object frame.

    Args:
        body_position: (batch, nbody, 3) [m] and body_rotation (batch, nbody, 3, 3): body poses, object frame.
        body: (n,) int body of each point; local: (n, 3) [m] the points in their body frames.

    Returns:
        (batch, n, 3) [m].
    """
    return body_position[:, body] + np.einsum("bnij,nj->bni", body_rotation[:, body], local)


def _covering_radius(spacing: float) -> float:
    """Upper bound [m] on the distance of any geom surface point to its nearest sample at ``spacing``.

    Box faces and rings are sampled at steps of at most ``spacing`` in each direction (half-diagonal
    ``spacing / sqrt(2)``); the Fibonacci caps have a somewhat larger spread, hence the margin. Mesh geoms are
    sampled to this radius by construction (:meth:`MeshGeometry.surface_samples`).
    """
    return 0.8 * spacing


_ASCENT_STEPS = 6


_PAIR_BLOCK = 2_000_000
"""(fine, coarse) sample pairs measured at once by :func:`_nearest_samples` (bounds its memory to about 64 MB)."""


def _nearest_samples(fine: np.ndarray, coarse: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each of ``fine`` (n, 3): the index of the nearest of ``coarse`` (m, 3) (the first of equals) and its
    distance [m], by blocks of all pairs (the primitives' few samples)."""
    nearest, distance = np.empty(len(fine), dtype=np.int64), np.empty(len(fine))
    rows = max(1, _PAIR_BLOCK // max(1, len(coarse)))
    for start in range(0, len(fine), rows):
        gap = np.linalg.norm(fine[start:start + rows, None, :] - coarse[None], axis=2)
        nearest[start:start + rows] = np.argmin(gap, axis=1)
        distance[start:start + rows] = gap[np.arange(len(gap)), nearest[start:start + rows]]
    return nearest, distance


@lru_cache(maxsize=256)
def _fine_samples(hand: RobotModel, geom: int, coarse_spacing: float, fine_spacing: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fine samples (n, 3) of geom ``geom`` (index into :func:`hand_collision_geoms`) in the body frame, the coarse
    sample (column of the coarse set) nearest each, and their distances (n,) [m]. Made when first needed: a geom
    that never comes near an object (a forearm) is never sampled finely."""
    collision_geom = hand_collision_geoms(hand)[geom]
    coarse = hand_surface_points(hand, coarse_spacing)
    fine = collision_geom.surface_samples(fine_spacing)
    columns = np.flatnonzero(coarse.geom == geom)
    if collision_geom.mesh is not None:  # many samples: a KD-tree, no all-pairs array
        from scipy.spatial import cKDTree  # loaded here: only mesh geoms need it, scipy.spatial is slow to import

        distance, nearest = cKDTree(coarse.local[columns]).query(fine)
    else:
        nearest, distance = _nearest_samples(fine, coarse.local[columns])
    return fine, columns[nearest], distance


@dataclass(frozen=True, eq=False)
class GeomClearance:
    """Each collision geom's point closest to (or deepest inside) the object, for a batch of hand poses.

    Attributes:
        distance: (batch, ngeom) [m] signed distance of that point (negative: the geom penetrates that deep). Exact
            (up to the ascent's convergence) for geoms within ``near`` of the surface; for the others a sampled value
            that is at least ``near``.
        witness: (batch, ngeom, 3) [m] the point, object frame.
        near: [m] the threshold below which ``distance`` is refined.
    """

    distance: np.ndarray
    witness: np.ndarray
    near: float


def geom_clearance(
    hand: RobotModel,
    obj: SignedDistanceObject,
    body_position: np.ndarray,
    body_rotation: np.ndarray,
    tolerances: Tolerances,
) -> GeomClearance:
    """Signed distance and witness point of every collision geom of the hand, on the exact object geometry.

    Three steps: surface samples of every geom at ``tolerances.coarse_spacing``; for the (grasp, geom) pairs the
    coarse samples cannot place beyond the contact distance (by the 1-Lipschitz property of sd), the fine samples
    (``tolerances.sample_spacing``) that could beat the best coarse sample; then a projected descent of sd over the
    solid geom from the best fine sample.

    Args:
        body_position: (batch, nbody, 3) [m], body_rotation (batch, nbody, 3, 3): poses of every body of the hand's
            kinematic tree in the object frame.
    """
    batch = body_position.shape[0]
    geoms = hand_collision_geoms(hand)
    coarse = hand_surface_points(hand, tolerances.coarse_spacing)
    points = points_in_object_frame(body_position, body_rotation, coarse.body, coarse.local)
    distance_all = obj.signed_distance(points)  # (B, n)
    near = tolerances.contact_distance + _covering_radius(tolerances.coarse_spacing)
    distance = np.empty((batch, len(geoms)))
    witness = np.empty((batch, len(geoms), 3))
    rows = np.arange(batch)
    for g, geom in enumerate(geoms):
        columns = np.flatnonzero(coarse.geom == g)
        best = columns[np.argmin(distance_all[:, columns], axis=1)]
        distance[:, g] = distance_all[rows, best]
        witness[:, g] = points[rows, best]
        trials = np.flatnonzero(distance[:, g] < near)
        if trials.size == 0:
            continue
        fine, nearest, gap = _fine_samples(hand, g, tolerances.coarse_spacing, tolerances.sample_spacing)
        # a fine sample can only beat the best coarse one if its nearest coarse sample is close enough to it
        candidate = distance_all[trials][:, nearest] - gap < distance[trials, g][:, None]
        t_index, f_index = np.nonzero(candidate)
        Rb = body_rotation[trials, geom.body]  # (t, 3, 3)
        pb = body_position[trials, geom.body]
        if t_index.size:
            x_fine = pb[t_index] + np.einsum("kij,kj->ki", Rb[t_index], fine[f_index])
            d_fine = obj.signed_distance(x_fine)
            order = np.lexsort((d_fine, t_index))
            first = order[np.r_[True, t_index[order][1:] != t_index[order][:-1]]]
            owner = t_index[first]
            improve = d_fine[first] < distance[trials[owner], g]
            distance[trials[owner[improve]], g] = d_fine[first][improve]
            witness[trials[owner[improve]], g] = x_fine[first][improve]
        x = witness[trials, g].copy()
        best_d = distance[trials, g].copy()
        R_geom = Rb @ geom.rotation  # geom frame in the object frame
        p_geom = pb + Rb @ geom.position
        step = tolerances.sample_spacing
        for _ in range(_ASCENT_STEPS):
            _, gradient = obj.signed_distance_and_gradient(x)
            moved = x - step * gradient
            local_moved = np.einsum("tji,tj->ti", R_geom, moved - p_geom)
            x = p_geom + np.einsum("tij,tj->ti", R_geom, geom.project_local(local_moved))
            d = obj.signed_distance(x)
            better = d < best_d
            best_d = np.where(better, d, best_d)
            witness[trials[better], g] = x[better]
            x = np.where(better[:, None], x, witness[trials, g])
            step *= 0.7
        distance[trials, g] = best_d
    return GeomClearance(distance=distance, witness=witness, near=near)


def _as_grasps(hand: RobotModel, position: object, rotation: object, joints: object) -> tuple[np.ndarray, ...]:
    h, _ = as_batch("position", position, (3,))
    R, _ = as_batch("rotation", rotation, (3, 3))
    q, _ = as_batch("joints", joints, (hand.nj,))
    if not (len(h) == len(R) == len(q)):
        raise InvalidParameterError(
            f"The 'position', 'rotation' and 'joints' parameters must have the same batch size. "
            f"Got {len(h)}, {len(R)} and {len(q)} instead."
        )
    return h, R, q


def _grasp_clearance(hand: RobotModel, obj: SignedDistanceObject, h: np.ndarray, R: np.ndarray, q: np.ndarray,
                     tolerances: Tolerances) -> GeomClearance:
    """:func:`geom_clearance` of checked grasps ``T_object_root`` = (``h``, ``R``) with joints ``q``."""
    poses = body_poses(hand, q)
    body_position = h[:, None, :] + poses.position @ np.swapaxes(R, 1, 2)
    body_rotation = R[:, None] @ poses.rotation
    return geom_clearance(hand, obj, body_position, body_rotation, tolerances)


def grasp_penetration(
    hand: RobotModel,
    obj: SignedDistanceObject,
    position: object,
    rotation: object,
    joints: object,
    tolerances: Tolerances | None = None,
) -> np.ndarray:
    """(batch,) [m] deepest penetration (>= 0) of the hand's collision geometry into the object or into itself: the
    ``penetration`` of :func:`evaluate_grasps` (same arguments) without the contacts and the grasp quality."""
    h, R, q = _as_grasps(hand, position, rotation, joints)
    return _penetration(hand, _grasp_clearance(hand, obj, h, R, q, tolerances or Tolerances()), q)


def _penetration(hand: RobotModel, clearance: GeomClearance, q: np.ndarray) -> np.ndarray:
    """(batch,) [m] the deepest of the geoms' penetrations into the object and the hand's into itself (>= 0)."""
    return np.maximum(np.maximum(-clearance.distance.min(axis=1), 0.0), self_penetration(hand, q))


def evaluate_grasps(
    hand: RobotModel,
    obj: SignedDistanceObject,
    position: object,
    rotation: object,
    joints: object,
    tolerances: Tolerances | None = None,
) -> GraspEvaluation:
    """Exact checks of grasps ``T_object_root`` = (``position``, ``rotation``) with ``joints``.

    Args:
        hand: the hand.
        obj: the object (signed distance in its own frame).
        position: (batch, 3) [m] hand root body origin in the object frame.
        rotation: (batch, 3, 3) hand root body orientation in the object frame (columns = body axes).
        joints: (batch, nj) [rad] every joint of the hand, MJCF order.
        tolerances: thresholds (default :class:`Tolerances`()).

    Returns:
        :class:`GraspEvaluation`.
    """
    tolerances = tolerances or Tolerances()
    h, R, q = _as_grasps(hand, position, rotation, joints)
    batch = len(h)
    clearance = _grasp_clearance(hand, obj, h, R, q, tolerances)
    penetration = _penetration(hand, clearance, q)
    sd, gradient = obj.signed_distance_and_gradient(clearance.witness)
    mask = clearance.distance <= tolerances.contact_distance
    norms = np.linalg.norm(gradient, axis=-1, keepdims=True)
    normals = -gradient / np.where(norms > 0, norms, 1.0)
    normals = np.where(norms > 0, normals, np.array([0.0, 0.0, 1.0]))
    points = clearance.witness - sd[..., None] * gradient
    contacts = mask.sum(axis=1)
    if hand.contact_sites:
        sites = site_positions(hand, q, hand.contact_sites, base_position=h, base_rotation=R)
        site_contacts = (np.abs(obj.signed_distance(sites)) <= tolerances.contact_distance).sum(axis=1)
    else:
        site_contacts = np.zeros(batch, dtype=np.int64)
    quality = ferrari_canny_batch(
        points,
        normals,
        np.asarray(obj.center_of_mass, dtype=np.float64),
        float(obj.bounding_radius),
        mask,
        friction=tolerances.friction,
        cone_edges=tolerances.cone_edges,
    ) if points.shape[1] else None
    epsilon = quality.epsilon if quality is not None else np.zeros(batch)
    volume = quality.volume if quality is not None else np.zeros(batch)
    force_closure = quality.force_closure if quality is not None else np.zeros(batch, dtype=bool)
    feasible = (
        (penetration <= tolerances.penetration)
        & (contacts >= tolerances.contacts_required(hand))
        & force_closure
        & hand.within_limits(q)
    )
    return GraspEvaluation(
        feasible=feasible,
        contacts=contacts.astype(np.int64),
        site_contacts=site_contacts.astype(np.int64),
        penetration=penetration,
        epsilon=epsilon,
        volume=volume,
        contact_mask=mask,
        contact_points=points,
        contact_normals=normals,
        geom_distance=clearance.distance,
    )
