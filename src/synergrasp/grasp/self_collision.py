"""Collisions of a hand with itself, by MuJoCo's own collision detection on the hand's model.

A hand whose MJCF lets its links collide with each other (MuJoCo Menagerie's do: a thumb cannot pass through the
palm) must not be given grasps where they interpenetrate: the physics scene keeps those collisions, and such a grasp
is thrown open there. Hands whose geoms never collide with each other (the built-in ones: ``contype`` 0) have no
self-collision pairs, and nothing here costs them anything.

The pairs are the body pairs MuJoCo may report: some geom of one and some geom of the other pass its
``contype``/``conaffinity`` filter, they are not parent and child, not excluded by a ``<contact><exclude>``, and a
joint of the hand lies between them (two bodies fixed to each other keep whatever contact they have). Bodies above
the root body (a forearm) count as part of the root. Positions and normals are in the hand's root body frame.
"""

from __future__ import annotations

import copy
import threading
import weakref
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from synergrasp.robots.model import RobotModel

SELF_MARGIN = 5e-3
"""[m] self-contacts are measured from this far apart (a contact's distance is then in [-depth, margin])."""


@dataclass(frozen=True)
class SelfContacts:
    """The closest contact of each self-collision pair, for a batch of configurations.

    Attributes:
        distance: (B, P) [m] signed distance (negative: penetration), :data:`SELF_MARGIN` where apart farther.
        point: (B, P, 3) [m] the contact point (midway between the surfaces), root frame.
        normal: (B, P, 3) unit normal from the pair's first body to its second, root frame.
    """

    distance: np.ndarray
    point: np.ndarray
    normal: np.ndarray


@dataclass(frozen=True, eq=False)
class SelfCollisionPairs:
    """The body pairs of a hand that may collide (see the module docstring).

    Attributes:
        bodies: (P, 2) int indices into ``hand.tree.body_names`` (a body above the root is the root, 0).
        mj_bodies: (P, 2) int the MuJoCo ids of the pairs' bodies (before that mapping).
    """

    bodies: np.ndarray
    mj_bodies: np.ndarray

    def __len__(self) -> int:
        return len(self.bodies)


def _tree_index(hand: RobotModel) -> np.ndarray:
    """(nbody,) int: each MuJoCo body's index in the kinematic tree, 0 for the bodies above the root, -1 for others."""
    m = hand.mj_model
    index = np.full(m.nbody, -1, dtype=np.int64)
    index[hand.tree.mj_body] = np.arange(len(hand.tree.mj_body))
    index[list(hand.mount.bodies)] = 0
    return index


@lru_cache(maxsize=16)
def self_collision_pairs(hand: RobotModel) -> SelfCollisionPairs:
    """The hand's self-collision pairs (:class:`SelfCollisionPairs`), in MuJoCo body id order."""
    m, tree = hand.mj_model, hand.tree
    index = _tree_index(hand)
    excluded = {int(s) for s in m.exclude_signature[:m.nexclude]} if m.nexclude else set()
    filter_parent = not m.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_FILTERPARENT)
    geoms = [g for g in range(m.ngeom) if index[m.geom_bodyid[g]] >= 0
             and (m.geom_contype[g] or m.geom_conaffinity[g])]
    pairs = set()
    for i, g1 in enumerate(geoms):
        for g2 in geoms[i + 1:]:
            b1, b2 = sorted((int(m.geom_bodyid[g1]), int(m.geom_bodyid[g2])))
            if b1 == b2 or (b1, b2) in pairs:
                continue
            if not (m.geom_contype[g1] & m.geom_conaffinity[g2] or m.geom_contype[g2] & m.geom_conaffinity[g1]):
                continue
            if filter_parent and (int(m.body_parentid[b2]) == b1 or int(m.body_parentid[b1]) == b2):
                continue
            if (b1 << 16) + b2 in excluded or (b2 << 16) + b1 in excluded:
                continue
            t1, t2 = int(index[b1]), int(index[b2])
            chain = tree.body_ancestors[t1] ^ tree.body_ancestors[t2]  # the bodies between them
            if not any(tree.body_joints[b] for b in chain):
                continue  # fixed to each other
            pairs.add((b1, b2))
    mj_bodies = np.array(sorted(pairs), dtype=np.int64).reshape(-1, 2)
    return SelfCollisionPairs(bodies=index[mj_bodies], mj_bodies=mj_bodies)


class _Workspace:
    """A copy of the hand's MuJoCo model with every geom's margin :data:`SELF_MARGIN`, its data, and the map from
    body pairs to pair rows."""

    def __init__(self, hand: RobotModel):
        self.model = copy.deepcopy(hand.mj_model)
        self.model.geom_margin[:] = SELF_MARGIN
        self.data = mujoco.MjData(self.model)
        self.root_rotation = hand.mount.root_rotation
        self.root_position = hand.mount.root_position
        self.qpos = self.model.jnt_qposadr[hand.tree.mj_joint]
        pairs = self_collision_pairs(hand).mj_bodies
        self.row = np.full((self.model.nbody, self.model.nbody), -1, dtype=np.int64)
        self.row[pairs[:, 0], pairs[:, 1]] = np.arange(len(pairs))
        self.row[pairs[:, 1], pairs[:, 0]] = np.arange(len(pairs))


_WORKSPACES = threading.local()


def _workspace(hand: RobotModel) -> _Workspace:
    cache = getattr(_WORKSPACES, "by_hand", None)
    if cache is None:
        cache = _WORKSPACES.by_hand = weakref.WeakKeyDictionary()
    if hand not in cache:
        cache[hand] = _Workspace(hand)
    return cache[hand]


def self_contacts(hand: RobotModel, joints: np.ndarray) -> SelfContacts:
    """The closest contact of every self-collision pair of ``hand`` at configurations ``joints`` (B, nj) [rad]."""
    pairs = self_collision_pairs(hand)
    joints = np.asarray(joints, dtype=np.float64).reshape(-1, hand.nj)
    batch, count = len(joints), len(pairs)
    distance = np.full((batch, count), SELF_MARGIN)
    point = np.zeros((batch, count, 3))
    normal = np.zeros((batch, count, 3))
    if not count:
        return SelfContacts(distance, point, normal)
    w = _workspace(hand)
    m, d = w.model, w.data
    found: list[tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    for b in range(batch):
        d.qpos[w.qpos] = joints[b]
        mujoco.mj_kinematics(m, d)
        mujoco.mj_collision(m, d)
        n = d.ncon
        if n:
            c = d.contact
            found.append((b, c.geom[:n].copy(), c.dist[:n].copy(), c.pos[:n].copy(), c.frame[:n, :3].copy()))
    if found:
        config = np.concatenate([np.full(len(f[1]), f[0]) for f in found])
        geoms, dist, pos, frame = (np.concatenate([f[k] for f in found]) for k in range(1, 5))
        body1, body2 = m.geom_bodyid[geoms[:, 0]], m.geom_bodyid[geoms[:, 1]]
        rows = w.row[body1, body2]
        keep = np.flatnonzero(rows >= 0)
        # the deepest contact of each (configuration, pair): first after sorting by configuration, pair, distance
        keep = keep[np.lexsort((dist[keep], rows[keep], config[keep]))]
        first = np.ones(len(keep), dtype=bool)
        first[1:] = (config[keep][1:] != config[keep][:-1]) | (rows[keep][1:] != rows[keep][:-1])
        keep = keep[first]
        b_k, rows_k = config[keep], rows[keep]
        distance[b_k, rows_k] = dist[keep]
        point[b_k, rows_k] = pos[keep]
        # MuJoCo's normal points from geom 1 to geom 2; a pair's normal from its first body to its second
        flip = np.where(body1[keep] == pairs.mj_bodies[rows_k, 0], 1.0, -1.0)
        normal[b_k, rows_k] = flip[:, None] * frame[keep]
    point = (point - w.root_position) @ w.root_rotation
    normal = normal @ w.root_rotation
    return SelfContacts(distance, point, normal)


def self_penetration(hand: RobotModel, joints: np.ndarray) -> np.ndarray:
    """(B,) [m] the deepest penetration of the hand into itself at configurations ``joints`` (B, nj) (>= 0)."""
    contacts = self_contacts(hand, joints)
    if not contacts.distance.shape[1]:
        return np.zeros(len(contacts.distance))
    return np.maximum(-contacts.distance.min(axis=1), 0.0)
