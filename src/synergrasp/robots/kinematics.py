"""Batched forward kinematics and site Jacobians of a :class:`~synergrasp.robots.model.RobotModel`.

Every function takes a batch of joint configurations ``q`` of shape (batch, nj) [rad] (a single (nj,) broadcasts as
a batch of one and the batch axis is then dropped from the result) and works on the whole batch at once: the only
Python loop is over the bodies of the kinematic tree. Poses are in the robot's root body frame unless a base pose
``T_ref_root`` (``base_position`` (batch, 3) [m], ``base_rotation`` (batch, 3, 3)) is given, in which case they are
in that reference frame (for a hand, usually the object frame).

Two engines give the same numbers. Batches of up to :data:`MUJOCO_BATCH` configurations go through MuJoCo's own
``mj_kinematics`` and ``mj_jacSite``, one configuration at a time (a few microseconds each in C: the CLIK solvers'
batches of tens). Larger batches go through a folded NumPy pass that follows ``mj_kinematics`` (body offset, then
each joint rotating about its anchor, with joint positions measured from the joint's ``ref``); its cost barely grows
with the batch. Both are tested against each other and against MuJoCo.
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from synergrasp._validation import as_batch
from synergrasp.errors import InvalidParameterError, NotFoundError
from synergrasp.robots import _folded as F
from synergrasp.robots.model import RobotModel


@dataclass(frozen=True)
class SitePoses:
    """Poses of a set of sites for a batch of configurations.

    Attributes:
        position: (batch, nsite, 3) [m] site origins in the reference frame.
        rotation: (batch, nsite, 3, 3) site orientations (columns = site axes) in the reference frame.
    """

    position: np.ndarray
    rotation: np.ndarray


MUJOCO_BATCH = 64
"""Batches of at most this many configurations take MuJoCo's kinematics (row by row); larger ones the folded pass.
``benchmarks/bench_kinematics_engines.py`` measures both (docs/benchmarks.md): MuJoCo's cost grows with the batch,
the folded pass's barely; they break even at about 64-128 configurations."""


class _MujocoWorkspace:
    """One ``MjData`` of a robot for :func:`_mujoco_rows`, with the root frame's pose in MuJoCo's world frame.

    The root frame is the root body's frame with its own joints at their ``ref``: it does not move with the robot's
    joints (the joints above the root body stay at ``qpos0``), so it is measured once.
    """

    def __init__(self, model: RobotModel):
        m, tree = model.mj_model, model.tree
        self.data = mujoco.MjData(m)
        self.root_rotation = model.mount.root_rotation
        self.root_position = model.mount.root_position
        self.at_world = bool(np.all(self.root_rotation == np.eye(3)) and np.all(self.root_position == 0.0))
        self.qpos = m.jnt_qposadr[tree.mj_joint]
        self.dof = m.jnt_dofadr[tree.mj_joint]
        self.jacp = np.zeros((3, m.nv))
        self.jacr = np.zeros((3, m.nv))


_WORKSPACES = threading.local()


def _workspace(model: RobotModel) -> _MujocoWorkspace:
    """This thread's workspace of ``model`` (MjData is not shared between threads)."""
    cache = getattr(_WORKSPACES, "by_model", None)
    if cache is None:
        cache = _WORKSPACES.by_model = weakref.WeakKeyDictionary()
    workspace = cache.get(model)
    if workspace is None:
        workspace = cache[model] = _MujocoWorkspace(model)
    return workspace


def _mujoco_rows(model: RobotModel, q: np.ndarray, mj_ids: np.ndarray, *, bodies: bool = False,
                 jacobians: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Root-frame poses of sites (or ``bodies``) ``mj_ids`` (MuJoCo ids) for configurations ``q`` (batch, nj) by
    MuJoCo, one configuration at a time: positions (batch, n, 3) [m], rotations (batch, n, 3, 3) and, with
    ``jacobians`` (sites only), geometric Jacobians (batch, n, 6, nj)."""
    m, w = model.mj_model, _workspace(model)
    d = w.data
    batch, n = q.shape[0], len(mj_ids)
    position = np.empty((batch, n, 3))
    rotation = np.empty((batch, n, 9))
    J = np.empty((batch, n, 6, model.nj)) if jacobians else None
    xpos, xmat = (d.xpos, d.xmat) if bodies else (d.site_xpos, d.site_xmat)
    for i in range(batch):
        d.qpos[w.qpos] = q[i]
        mujoco.mj_kinematics(m, d)
        position[i] = xpos[mj_ids]
        rotation[i] = xmat[mj_ids]
        if J is not None:
            mujoco.mj_comPos(m, d)
            for k, site in enumerate(mj_ids):
                mujoco.mj_jacSite(m, d, w.jacp, w.jacr, int(site))
                J[i, k, :3] = w.jacp[:, w.dof]
                J[i, k, 3:] = w.jacr[:, w.dof]
    rotation = rotation.reshape(batch, n, 3, 3)
    if not w.at_world:
        R_t = w.root_rotation.T
        position = (position - w.root_position) @ w.root_rotation
        rotation = R_t @ rotation
        if J is not None:
            J = J.reshape(batch, n, 2, 3, model.nj)
            J = (R_t @ J).reshape(batch, n, 6, model.nj)
    return position, rotation, J


@dataclass(frozen=True)
class _Pass:
    """What one forward pass leaves, in folded form: body poses and, per joint, its anchor and axis (for Jacobians)."""

    body_position: dict[int, F.Vec]
    body_rotation: dict[int, F.Mat]
    joint_anchor: dict[int, F.Vec]
    joint_axis: dict[int, F.Vec]


def _forward(model: RobotModel, q: np.ndarray, bodies: set[int], *, track_joints: bool) -> _Pass:
    """Poses (root frame) of ``bodies`` (closed under ancestors) for configurations ``q`` (batch, nj).

    A body's rotation is kept as ``parent @ local`` while its joints are applied, ``local`` starting as the constant
    body rotation, so that vectors are moved by two cheap folded products and only one full product is paid per body.
    """
    tree = model.tree
    identity = F.const_mat(np.eye(3))
    position: dict[int, F.Vec] = {}
    rotation: dict[int, F.Mat] = {}
    anchors: dict[int, F.Vec] = {}
    axes: dict[int, F.Vec] = {}
    for b in sorted(bodies):
        parent = int(tree.body_parent[b])
        R_parent = identity if parent < 0 else rotation[parent]
        local = F.const_mat(tree.body_rot[b])
        p = F.const_vec(tree.body_pos[b])
        if parent >= 0:
            p = F.vadd(position[parent], F.matvec(R_parent, p))
        for j in tree.body_joints[b]:
            value = q[:, j] - tree.joint_ref[j]
            jpos = F.const_vec(tree.joint_pos[j])
            axis_world = F.matvec(R_parent, F.matvec(local, F.const_vec(tree.joint_axis[j])))
            anchor = F.vadd(p, F.matvec(R_parent, F.matvec(local, jpos)))
            if tree.joint_is_hinge[j]:
                local = F.matmul(local, F.rotation_about(tree.joint_axis[j], value))
                p = F.vsub(anchor, F.matvec(R_parent, F.matvec(local, jpos)))
            else:
                p = F.vadd(p, F.vscale(axis_world, value))
            if track_joints:
                anchors[j] = anchor
                axes[j] = axis_world
        position[b] = p
        rotation[b] = F.matmul(R_parent, local)
    return _Pass(position, rotation, anchors, axes)


def _vector(entries: F.Vec, batch: int) -> np.ndarray:
    """(batch, 3) array of a folded vector."""
    return F.materialize_vec(entries, np.empty((batch, 3)))


def _matrix(entries: F.Mat, batch: int) -> np.ndarray:
    """(batch, 3, 3) array of a folded matrix."""
    return F.materialize_mat(entries, np.empty((batch, 3, 3)))


def _column(entry: F.Entry, batch: int) -> np.ndarray:
    return np.full((batch, 1), entry) if isinstance(entry, float) else entry[:, None]


def _body_points(state: _Pass, body: int, points: np.ndarray, batch: int) -> np.ndarray:
    """(batch, npoint, 3) [m] root-frame positions of ``points`` (npoint, 3) fixed in ``body``'s frame."""
    R = state.body_rotation[body]
    p = state.body_position[body]
    out = np.empty((batch, points.shape[0], 3))
    for i in range(3):
        acc = _column(p[i], batch) + _column(R[i][0], batch) * points[:, 0]
        acc = acc + _column(R[i][1], batch) * points[:, 1]
        out[..., i] = acc + _column(R[i][2], batch) * points[:, 2]
    return out


def _translational_block(model: RobotModel, state: _Pass, body: int, p: np.ndarray, batch: int) -> np.ndarray:
    """(batch, npoint, 3, nj) translational Jacobian of root-frame points ``p`` (batch, npoint, 3) fixed to ``body``."""
    tree = model.tree
    block = np.zeros((batch, p.shape[1], 3, model.nj))
    for j in np.flatnonzero(np.isin(tree.joint_body, list(tree.body_ancestors[body]))):
        axis = _vector(state.joint_axis[int(j)], batch)[:, None, :]
        if tree.joint_is_hinge[j]:
            block[..., j] = np.cross(axis, p - _vector(state.joint_anchor[int(j)], batch)[:, None, :])
        else:
            block[..., j] = axis
    return block


def _site_indices(model: RobotModel, sites: Sequence[str] | None) -> np.ndarray:
    if sites is None:
        return np.arange(len(model.tree.site_names))
    return np.array([model.site_index(s) for s in sites], dtype=np.int64)


def _needed_bodies(model: RobotModel, bodies: np.ndarray) -> set[int]:
    needed: set[int] = set()
    for b in bodies:
        needed |= model.tree.body_ancestors[int(b)]
    return needed


def _apply_base(
    position: np.ndarray, rotation: np.ndarray | None, base_position: object, base_rotation: object, batch: int
) -> tuple[np.ndarray, np.ndarray | None]:
    """Express (batch, n, 3) positions and (batch, n, 3, 3) rotations given in the root frame in the reference frame."""
    if base_position is None and base_rotation is None:
        return position, rotation
    h, _ = as_batch("base_position", np.zeros(3) if base_position is None else base_position, (3,))
    Rb, _ = as_batch("base_rotation", np.eye(3) if base_rotation is None else base_rotation, (3, 3))
    h = np.broadcast_to(h, (batch, 3))
    Rb = np.broadcast_to(Rb, (batch, 3, 3))
    position = h[:, None, :] + np.einsum("bij,bnj->bni", Rb, position)
    if rotation is not None:
        rotation = np.einsum("bij,bnjk->bnik", Rb, rotation)
    return position, rotation


def site_poses(
    model: RobotModel,
    q: object,
    sites: Sequence[str] | None = None,
    *,
    base_position: object = None,
    base_rotation: object = None,
) -> SitePoses:
    """Poses of ``sites`` (default: every site) for configurations ``q`` (batch, nj) [rad].

    Returns positions (batch, nsite, 3) [m] and rotations (batch, nsite, 3, 3) in the root frame, or in the frame
    of the base pose ``T_ref_root`` when ``base_position`` (batch, 3) [m] / ``base_rotation`` (batch, 3, 3) are given.
    """
    q, single = as_batch("q", q, (model.nj,))
    index = _site_indices(model, sites)
    if q.shape[0] <= MUJOCO_BATCH:
        position, rotation, _ = _mujoco_rows(model, q, model.tree.mj_site[index])
    else:
        state = _forward(model, q, _needed_bodies(model, model.tree.site_body[index]), track_joints=False)
        position, rotation = _site_poses_of(model, state, index, q.shape[0])
    position, rotation = _apply_base(position, rotation, base_position, base_rotation, q.shape[0])
    if single:
        return SitePoses(position[0], rotation[0])
    return SitePoses(position, rotation)


def _site_poses_of(model: RobotModel, state, index: np.ndarray, batch: int) -> tuple[np.ndarray, np.ndarray]:
    """Positions (batch, nsite, 3) [m] and rotations (batch, nsite, 3, 3) of sites ``index`` from a forward pass."""
    tree = model.tree
    body_of = tree.site_body[index]
    position = np.empty((batch, len(index), 3))
    rotation = np.empty((batch, len(index), 3, 3))
    for b in np.unique(body_of):
        rows = np.flatnonzero(body_of == b)
        position[:, rows] = _body_points(state, int(b), tree.site_pos[index[rows]], batch)
        for k in rows:
            F.materialize_mat(F.matmul(state.body_rotation[int(b)], F.const_mat(tree.site_rot[index[k]])), rotation[:, k])
    return position, rotation


def site_positions(
    model: RobotModel,
    q: object,
    sites: Sequence[str] | None = None,
    *,
    base_position: object = None,
    base_rotation: object = None,
) -> np.ndarray:
    """Site origins (batch, nsite, 3) [m]; like :func:`site_poses` without the orientations."""
    return site_poses(model, q, sites, base_position=base_position, base_rotation=base_rotation).position


def body_poses(model: RobotModel, q: object, bodies: Sequence[str] | None = None) -> SitePoses:
    """Poses of ``bodies`` (default: every body of the robot) in the root frame, (batch, nbody, 3) and (..., 3, 3)."""
    q, single = as_batch("q", q, (model.nj,))
    names = model.tree.body_names
    if bodies is None:
        index = np.arange(len(names))
    else:
        missing = [b for b in bodies if b not in names]
        if missing:
            raise NotFoundError("body", missing[0], names)
        index = np.array([names.index(b) for b in bodies], dtype=np.int64)
    batch = q.shape[0]
    if batch <= MUJOCO_BATCH:
        position, rotation, _ = _mujoco_rows(model, q, model.tree.mj_body[index], bodies=True)
    else:
        state = _forward(model, q, _needed_bodies(model, index), track_joints=False)
        position = np.stack([_vector(state.body_position[int(b)], batch) for b in index], axis=1)
        rotation = np.stack([_matrix(state.body_rotation[int(b)], batch) for b in index], axis=1)
    if single:
        return SitePoses(position[0], rotation[0])
    return SitePoses(position, rotation)


def site_jacobians(model: RobotModel, q: object, sites: Sequence[str] | None = None, *, actuated: bool = False) -> np.ndarray:
    """Geometric Jacobians of ``sites`` in the root frame, (batch, nsite, 6, nj) (rows: linear [m/rad], angular).

    Row blocks are ``[v; omega]`` of the site origin, as ``mujoco.mj_jacSite`` gives them (``jacp`` then ``jacr``).
    With ``actuated=True`` the Jacobian is taken with respect to the actuated coordinates through the coupling,
    (batch, nsite, 6, na).
    """
    return site_poses_and_jacobians(model, q, sites, actuated=actuated)[1]


def site_poses_and_jacobians(model: RobotModel, q: object, sites: Sequence[str] | None = None, *,
                             actuated: bool = False) -> tuple[SitePoses, np.ndarray]:
    """:func:`site_poses` and :func:`site_jacobians` of the same sites from one forward pass (the same values)."""
    q, single = as_batch("q", q, (model.nj,))
    index = _site_indices(model, sites)
    if q.shape[0] <= MUJOCO_BATCH:
        position, rotation, J = _mujoco_rows(model, q, model.tree.mj_site[index], jacobians=True)
        if actuated:
            J = J @ model.coupling
    else:
        state = _forward(model, q, _needed_bodies(model, model.tree.site_body[index]), track_joints=True)
        position, rotation = _site_poses_of(model, state, index, q.shape[0])
        J = _site_jacobians_of(model, state, index, q.shape[0], actuated)
    if single:
        return SitePoses(position[0], rotation[0]), J[0]
    return SitePoses(position, rotation), J


def _site_jacobians_of(model: RobotModel, state, index: np.ndarray, batch: int, actuated: bool) -> np.ndarray:
    """Jacobians (batch, nsite, 6, nj or na) of sites ``index`` from a forward pass that tracked the joint axes."""
    tree = model.tree
    body_of = tree.site_body[index]
    J = np.zeros((batch, len(index), 6, model.nj))
    for b in np.unique(body_of):
        rows = np.flatnonzero(body_of == b)
        p = _body_points(state, int(b), tree.site_pos[index[rows]], batch)
        block = np.zeros((batch, len(rows), 6, model.nj))
        block[:, :, :3] = _translational_block(model, state, int(b), p, batch)
        for j in np.flatnonzero(np.isin(tree.joint_body, list(tree.body_ancestors[int(b)]))):
            if tree.joint_is_hinge[j]:
                block[:, :, 3:, j] = _vector(state.joint_axis[int(j)], batch)[:, None, :]
        J[:, rows] = block
    return J @ model.coupling if actuated else J


def point_jacobians(
    model: RobotModel, q: object, bodies: Sequence[int], points: object, *, actuated: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """Positions and translational Jacobians of points fixed to bodies, in the root frame.

    Args:
        q: (batch, nj) [rad] configurations.
        bodies: (npoint,) indices into ``model.tree.body_names`` of the body each point is fixed to.
        points: (npoint, 3) [m] each point in its body's frame.
        actuated: take the Jacobian with respect to the actuated coordinates (through the coupling).

    Returns:
        ``(positions (batch, npoint, 3) [m], jacobians (batch, npoint, 3, nj or na) [m/rad])``.
    """
    q, single = as_batch("q", q, (model.nj,))
    bodies = np.asarray(bodies, dtype=np.int64)
    points, _ = as_batch("points", points, (3,))
    if bodies.shape != (points.shape[0],):
        raise InvalidParameterError(
            f"The 'bodies' parameter must have one entry per point ({points.shape[0]}). Got shape {bodies.shape} instead."
        )
    needed = _needed_bodies(model, bodies)
    state = _forward(model, q, needed, track_joints=True)
    batch = q.shape[0]
    tree = model.tree
    used, slot = np.unique(bodies, return_inverse=True)
    origin = np.stack([_vector(state.body_position[int(b)], batch) for b in used], axis=1)[:, slot]  # (batch, n, 3)
    R = np.stack([_matrix(state.body_rotation[int(b)], batch) for b in used], axis=1)[:, slot]  # (batch, n, 3, 3)
    position = origin + R[..., 0] * points[:, 0, None] + R[..., 1] * points[:, 1, None] + R[..., 2] * points[:, 2, None]
    # per joint, all the points it moves at once (those on the bodies below it), rather than per body
    J = np.zeros((batch, len(bodies), 3, model.nj))
    for j in np.flatnonzero(np.isin(tree.joint_body, list(needed))):
        rows = np.flatnonzero(np.array([int(tree.joint_body[j]) in tree.body_ancestors[int(b)] for b in used])[slot])
        axis = _vector(state.joint_axis[int(j)], batch)[:, None, :]
        column = J[..., j]  # (batch, n, 3), a view
        if tree.joint_is_hinge[j]:
            column[:, rows] = np.cross(axis, position[:, rows] - _vector(state.joint_anchor[int(j)], batch)[:, None, :])
        else:
            column[:, rows] = axis
    if actuated:
        J = J @ model.coupling
    if single:
        return position[0], J[0]
    return position, J
