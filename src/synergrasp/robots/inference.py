"""What a hand's MJCF does not say, inferred from its structure and collision geometry.

A hand as its maker ships it (MuJoCo Menagerie's) often has no sites, and its tree may start above the palm (a
forearm, a wrist). These functions read a compiled ``mujoco.MjModel`` and find:

* the **root body** (:func:`infer_root_body`): the palm, the deepest body from which every jointed finger hangs;
  the bodies above it and the joints on it or above it (a wrist) are the mount, not fingers;
* the **palm frame** (:func:`infer_palm_site`): a frame on the palmar face of the palm's collision geometry, its z
  axis the approach direction (out of the palm, the side the fingers close to) and its y axis toward the fingers;
* the **fingertips** (:func:`infer_fingertip_sites`): a point on the pad of each finger's last link with collision
  geometry, on the side it flexes to.

Each returns frames as sites by body + offset, the form of a sidecar's ``[sites]`` table, so that every scene built
from the MJCF file gets them (:func:`synergrasp.robots.model.add_sidecar_sites`). A sidecar overrides any of them.
"""

from __future__ import annotations

import mujoco
import numpy as np

from synergrasp.spatial import matrix_to_quat, quat_to_matrix

PALM_SITE = "synergrasp_palm"
"""Name of the inferred palm site."""

FINGERTIP_PREFIX = "synergrasp_tip_"
"""Prefix of the inferred fingertip sites (followed by the name of the body they are on)."""

_JOINTED = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))

FINGERTIP_DIRECTIONS = 1000
"""Support directions of a fingertip's primitives (about 6 degrees apart) when its pad point is sought."""

SAMPLE_CONFIGURATIONS = 256
"""Configurations drawn uniformly within the joint limits to find the side the fingers close to."""


def body_descends_from(m: mujoco.MjModel, body: int, root: int) -> bool:
    """Whether MuJoCo body ``body`` is ``root`` or lies below it in the kinematic tree."""
    while body > 0:
        if body == root:
            return True
        body = int(m.body_parentid[body])
    return False


def _children(m: mujoco.MjModel, body: int) -> list[int]:
    return [b for b in range(body + 1, m.nbody) if int(m.body_parentid[b]) == body]


def _has_joint(m: mujoco.MjModel, body: int) -> bool:
    return any(int(m.jnt_type[j]) in _JOINTED for j in range(int(m.body_jntadr[body]),
                                                              int(m.body_jntadr[body] + m.body_jntnum[body])))


def infer_root_body(m: mujoco.MjModel, top: int) -> int:
    """The hand's root body in the subtree of ``top`` (a child of the world): going down from ``top`` while a single
    child's subtree holds every hinge or slide joint below, the first body with two or more such children (the palm,
    from which the fingers hang). ``top`` for a single chain (a one-finger gripper: nothing to tell a wrist from a
    finger)."""
    def jointed_below(body: int) -> bool:
        return any(_has_joint(m, b) for b in range(body, m.nbody) if body_descends_from(m, b, body))

    root = top
    while True:
        jointed = [c for c in _children(m, root) if jointed_below(c)]
        if len(jointed) > 1:
            return root
        if not jointed:
            return top
        root = jointed[0]


def _body_points(m: mujoco.MjModel, body: int, directions: np.ndarray) -> np.ndarray:
    """(n, 3) [m] distinct points on the collision geoms of ``body`` (those with contype or conaffinity set), in
    the body frame: each primitive's support points in ``directions`` (k, 3) (in the geom frame), each mesh's
    vertices."""
    points = []
    for g in range(int(m.body_geomadr[body]), int(m.body_geomadr[body] + m.body_geomnum[body])):
        if m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0:
            continue
        kind, size = int(m.geom_type[g]), m.geom_size[g]
        d = directions
        if kind == int(mujoco.mjtGeom.mjGEOM_SPHERE):
            local = size[0] * d
        elif kind == int(mujoco.mjtGeom.mjGEOM_BOX):
            local = size * np.sign(d)
        elif kind == int(mujoco.mjtGeom.mjGEOM_ELLIPSOID):
            local = size**2 * d / np.linalg.norm(size * d, axis=1, keepdims=True)
        elif kind in (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_CYLINDER)):
            end = np.outer(np.sign(d[:, 2]), [0.0, 0.0, size[1]])
            if kind == int(mujoco.mjtGeom.mjGEOM_CAPSULE):
                local = size[0] * d + end
            else:
                radial = d * [1.0, 1.0, 0.0]
                norm = np.linalg.norm(radial, axis=1, keepdims=True)
                local = size[0] * radial / np.where(norm > 0, norm, 1.0) + end
        elif kind == int(mujoco.mjtGeom.mjGEOM_MESH):
            mesh = int(m.geom_dataid[g])
            start, count = int(m.mesh_vertadr[mesh]), int(m.mesh_vertnum[mesh])
            local = np.asarray(m.mesh_vert[start:start + count], dtype=np.float64)
        else:
            continue
        points.append(local @ quat_to_matrix(m.geom_quat[g]).T + m.geom_pos[g])
    # without repeats: a box's 8 corners are the support points of many directions, unevenly
    return np.unique(np.round(np.concatenate(points), 12), axis=0) if points else np.zeros((0, 3))


def _directions(count: int = 98) -> np.ndarray:
    """(count, 3) unit vectors spread over the sphere (a Fibonacci lattice)."""
    index = np.arange(count) + 0.5
    z = 1.0 - 2.0 * index / count
    phi = index * np.pi * (3.0 - np.sqrt(5.0))
    rho = np.sqrt(1.0 - z * z)
    return np.stack([rho * np.cos(phi), rho * np.sin(phi), z], axis=1)


def _in_root(data: mujoco.MjData, root: int, body: int, points: np.ndarray) -> np.ndarray:
    """Points (n, 3) of ``body``'s frame expressed in ``root``'s frame (kinematics of ``data`` current)."""
    R_root = data.xmat[root].reshape(3, 3)
    world = points @ data.xmat[body].reshape(3, 3).T + data.xpos[body]
    return (world - data.xpos[root]) @ R_root


def _depth(m: mujoco.MjModel, body: int) -> int:
    depth = 0
    while body > 0:
        body, depth = int(m.body_parentid[body]), depth + 1
    return depth


def _linked_children(m: mujoco.MjModel, root: int) -> list[list[int]]:
    """The children of ``root``, grouped where an active connect or weld equality joins their subtrees (the driver
    and the rocker of a four-bar finger are one digit), each group in body order."""
    children = _children(m, root)
    group = {c: c for c in children}

    def top(body: int) -> int:
        while body > 0 and int(m.body_parentid[body]) != root:
            body = int(m.body_parentid[body])
        return body

    def find(c: int) -> int:
        while group[c] != c:
            c = group[c]
        return c

    for e in range(m.neq):
        if not m.eq_active0[e] or int(m.eq_type[e]) not in (int(mujoco.mjtEq.mjEQ_CONNECT), int(mujoco.mjtEq.mjEQ_WELD)):
            continue
        ends = [int(m.eq_obj1id[e]), int(m.eq_obj2id[e])]
        if int(m.eq_objtype[e]) == int(mujoco.mjtObj.mjOBJ_SITE):
            ends = [int(m.site_bodyid[s]) for s in ends if s >= 0]
        tops = [top(b) for b in ends if b > 0]
        if len(tops) == 2 and all(t in group for t in tops):
            group[find(tops[0])] = find(tops[1])
    groups: dict[int, list[int]] = {}
    for c in children:
        groups.setdefault(find(c), []).append(c)
    return sorted(groups.values())


def digits(m: mujoco.MjModel, root: int) -> list[tuple[int, int]]:
    """(digit base, tip body) of each finger of the hand rooted at ``root``: the children of the root with a hinge
    or slide joint in their subtree (children whose subtrees a linkage closes into a loop are one finger, its base
    the first of them), and in each finger the deepest body with collision geometry (the last link; a tie goes to
    the body farthest from the root at qpos0)."""
    data = mujoco.MjData(m)
    mujoco.mj_kinematics(m, data)
    result = []
    for bases in _linked_children(m, root):
        base = bases[0]
        subtree = [b for b in range(base, m.nbody) if any(body_descends_from(m, b, c) for c in bases)]
        if not any(_has_joint(m, b) for b in subtree):
            continue
        links = [b for b in subtree if len(_body_points(m, b, _directions(6)))]
        if not links:
            continue
        tip = max(links, key=lambda b: (_depth(m, b), float(np.linalg.norm(data.xpos[b] - data.xpos[root]))))
        result.append((base, tip))
    return result


def _rigid_bodies(m: mujoco.MjModel, root: int) -> list[int]:
    """The root body and the bodies fixed to it (reached with no joint on the way)."""
    bodies = [root]
    for b in range(root + 1, m.nbody):
        if int(m.body_parentid[b]) in bodies and not int(m.body_jntnum[b]):
            bodies.append(b)
    return bodies


def _sample_configurations(m: mujoco.MjModel, joint_ids: list[int], count: int) -> np.ndarray:
    """(count, nj) configurations drawn uniformly within the joints' limits (+-pi or +-0.1 m where unlimited), with
    a fixed seed."""
    lower = np.array([m.jnt_range[j, 0] if m.jnt_limited[j] else -np.pi for j in joint_ids])
    upper = np.array([m.jnt_range[j, 1] if m.jnt_limited[j] else np.pi for j in joint_ids])
    slide = np.array([int(m.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_SLIDE) for j in joint_ids])
    lower = np.where(slide & ~m.jnt_limited[joint_ids].astype(bool), -0.1, lower)
    upper = np.where(slide & ~m.jnt_limited[joint_ids].astype(bool), 0.1, upper)
    return np.random.default_rng(0).uniform(lower, upper, size=(count, len(joint_ids)))


def infer_palm_site(m: mujoco.MjModel, root: int, joint_ids: list[int], fingers: list[tuple[int, int]]
                    ) -> tuple[np.ndarray, np.ndarray]:
    """The palm frame in the root body frame, as (position (3,) [m], rotation (3, 3), columns x, y, z), z the
    approach axis; ``fingers`` are the hand's :func:`digits`.

    * z, the palm normal: the axis of least spread of the palm's collision geometry (the root body and the bodies
      fixed to it), pointing to the side where the fingertips are on average over configurations drawn within the
      joint limits (fingers flex further than they extend);
    * y, toward the fingers: from the palm's centre to the mean of the finger bases, across z;
    * the origin: on the palmar face of the palm geometry, at the point of the palm below where the fingertips are
      on average (clamped into the palm's extent).

    Raises:
        ValueError: the palm has no collision geometry, or the hand has no finger.
    """
    directions = _directions()
    data = mujoco.MjData(m)
    mujoco.mj_kinematics(m, data)
    palm = np.concatenate([_in_root(data, root, b, _body_points(m, b, directions)) for b in _rigid_bodies(m, root)])
    if len(palm) < 4 or not fingers:
        raise ValueError("the palm has no collision geometry or the hand no finger")
    centre = 0.5 * (palm.min(axis=0) + palm.max(axis=0))
    _, vectors = np.linalg.eigh(np.cov((palm - centre).T))
    normal = vectors[:, 0]
    tips = []
    for q in _sample_configurations(m, joint_ids, SAMPLE_CONFIGURATIONS):
        data.qpos[m.jnt_qposadr[joint_ids]] = q
        mujoco.mj_kinematics(m, data)
        tips.append([(data.xpos[tip] - data.xpos[root]) @ data.xmat[root].reshape(3, 3) for _, tip in fingers])
    data.qpos[:] = m.qpos0
    mujoco.mj_kinematics(m, data)
    reach = np.mean(tips, axis=(0, 1)) - centre
    if reach @ normal < 0:
        normal = -normal
    bases = np.mean([_in_root(data, root, base, np.zeros((1, 3)))[0] for base, _ in fingers], axis=0)
    distal = (bases - centre) - ((bases - centre) @ normal) * normal
    if np.linalg.norm(distal) < 1e-9:
        distal = vectors[:, 2] - (vectors[:, 2] @ normal) * normal
    distal /= np.linalg.norm(distal)
    rotation = np.stack([np.cross(distal, normal), distal, normal], axis=1)
    local = (palm - centre) @ rotation  # palm points in the palm frame (centre origin)
    below = np.clip(reach @ rotation[:, :2], local[:, :2].min(axis=0), local[:, :2].max(axis=0))
    position = centre + rotation[:, :2] @ below + local[:, 2].max() * normal
    return position, rotation


def infer_fingertip_sites(m: mujoco.MjModel, root: int, fingers: list[tuple[int, int]]
                          ) -> list[tuple[int, np.ndarray]]:
    """(tip body, point (3,) [m] in its frame) per finger of ``fingers`` (:func:`digits`): the point of the last link's
    collision geometry farthest along its pad direction tilted toward the tip (pad + tip / 2). The pad direction
    is the way the link moves when its nearest hinge (its own or the closest above it) turns toward the larger
    side of its range; the tip direction goes from that hinge's axis to the link's geometry."""
    data = mujoco.MjData(m)
    mujoco.mj_kinematics(m, data)
    directions = _directions(FINGERTIP_DIRECTIONS)
    sites = []
    for _, tip in fingers:
        points = _body_points(m, tip, directions)
        centroid = points.mean(axis=0)
        body, hinge = tip, -1
        while body != root and hinge < 0:
            hinges = [j for j in range(int(m.body_jntadr[body]), int(m.body_jntadr[body] + m.body_jntnum[body]))
                      if int(m.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE)]
            hinge = hinges[-1] if hinges else -1
            body = int(m.body_parentid[body]) if hinge < 0 else body
        if hinge < 0:
            sites.append((tip, centroid))
            continue
        # the hinge's anchor and axis in the tip body's frame
        R_tip = data.xmat[tip].reshape(3, 3)
        anchor = R_tip.T @ (data.xanchor[hinge] - data.xpos[tip])
        axis = R_tip.T @ data.xaxis[hinge]
        lower, upper = m.jnt_range[hinge] if m.jnt_limited[hinge] else (-1.0, 1.0)
        sense = 1.0 if upper + lower >= 0 else -1.0
        lever = centroid - anchor
        pad = sense * np.cross(axis, lever)
        toward_tip = lever - (lever @ axis) * axis
        if np.linalg.norm(pad) < 1e-9:
            sites.append((tip, centroid))
            continue
        direction = pad / np.linalg.norm(pad) + 0.5 * toward_tip / max(np.linalg.norm(toward_tip), 1e-12)
        sites.append((tip, points[int(np.argmax(points @ direction))]))
    return sites


def inferred_sites(m: mujoco.MjModel, root: int, joint_ids: list[int], *, palm: bool, fingertips: bool
                   ) -> list[tuple[str, str, tuple[float, ...], tuple[float, ...]]]:
    """The inferred palm site (``palm``; none where the palm has no collision geometry or the hand no finger) and
    fingertip sites (``fingertips``) as sidecar site entries (site, body, pos (3,) [m], quat (4,)), the palm's
    :data:`PALM_SITE` on the root body."""
    name = lambda b: mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"  # noqa: E731
    fingers = digits(m, root)
    entries = []
    if palm:
        try:
            position, rotation = infer_palm_site(m, root, joint_ids, fingers)
            entries.append((PALM_SITE, name(root), tuple(position.tolist()),
                            tuple(matrix_to_quat(rotation).tolist())))
        except ValueError:
            pass
    if fingertips:
        for body, point in infer_fingertip_sites(m, root, fingers):
            entries.append((FINGERTIP_PREFIX + name(body), name(body), tuple(point.tolist()), (1.0, 0.0, 0.0, 0.0)))
    return entries
