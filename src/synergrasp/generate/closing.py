"""GraspIt!-style start of every trial, batched over trials: approach with the open hand, then close the fingers.

1. *Approach*: the hand moves along its approach axis until its collision geometry is ``CONTACT_GAP`` from the object.
   Sphere tracing: each step moves by the smallest signed distance of the geoms' witness points (tracked per trial and
   geom by :func:`synergrasp.generate.problem.project_witness`) less the gap; a hand whose travel takes it more than
   the object's bounding radius past its aim point without touching stops there.
2. *Close*: every finger's closing coordinate (:class:`Fingers`) advances toward its joint limit by conservative
   advancement, ``da = (d_f - gap) / v_f``, with ``d_f`` the smallest signed distance of the geoms the coordinate moves
   and ``v_f`` a bound on how fast any point of them moves per radian, so no finger jumps through a thin part. A finger
   stops within ``CLOSE_TOLERANCE`` of the gap or at its limit, or, by halving its step, just short of running into
   the hand itself (:mod:`synergrasp.grasp.self_collision`); all trials and fingers advance together. Spread
   coordinates keep the trial's value.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from synergrasp.generate.problem import (
    GraspProblem,
    actuated_speeds,
    geom_poses_from_bodies,
    project_witness,
)
from synergrasp.generate.trials import Trials
from synergrasp.grasp.contacts import hand_collision_geoms
from synergrasp.grasp.self_collision import self_collision_pairs, self_contacts
from synergrasp.robots.hand_closing import actuated_bounds, closing_directions, open_hand
from synergrasp.robots.kinematics import body_poses, site_poses
from synergrasp.robots.model import RobotModel

CONTACT_GAP = 5e-4
"""[m] signed distance at which the approach and the closing stop (a touch, not a press)."""
CLOSE_TOLERANCE = 2e-4
"""[m] a finger within this of the gap is done."""
APPROACH_ITERATIONS = 40
CLOSE_ITERATIONS = 40


@dataclass(frozen=True, eq=False)
class Fingers:
    """What closes the hand: one closing actuated coordinate per finger.

    Attributes:
        coordinate: (nf,) int closing actuated coordinates (``closing_directions`` non-zero).
        direction: (nf,) +1 / -1, the closing sense of each.
        geoms: (nf, G) bool, the collision geoms each coordinate moves.
        speed: (nf,) [m/rad] bound on the speed of any point of those geoms per unit of the coordinate
            (:func:`~synergrasp.generate.problem.actuated_speeds`).
        spread: (ns,) int the other actuated coordinates (spreads), held during the closing.
        self_pairs: (nf, P) bool, the self-collision pairs (:func:`~synergrasp.grasp.self_collision.
            self_collision_pairs`) with a link each coordinate moves (P = 0 for hands whose links never collide).
    """

    coordinate: np.ndarray
    direction: np.ndarray
    geoms: np.ndarray
    speed: np.ndarray
    spread: np.ndarray
    self_pairs: np.ndarray


@lru_cache(maxsize=16)
def hand_fingers(hand: RobotModel) -> Fingers:
    """The closing coordinates of ``hand``, the geoms they move and their speed bounds (at the open hand)."""
    direction = closing_directions(hand)
    coordinate = np.flatnonzero(direction)
    tree = hand.tree
    geoms = hand_collision_geoms(hand)
    moved = np.zeros((len(coordinate), len(geoms)), dtype=bool)
    for f, k in enumerate(coordinate):
        for j in np.flatnonzero(np.abs(hand.coupling[:, k]) > 1e-12):
            body = int(tree.joint_body[j])
            moved[f] |= np.array([body in tree.body_ancestors[g.body] for g in geoms])
    speed = actuated_speeds(hand)[coordinate]
    spread = np.flatnonzero(direction == 0)
    pair_bodies = self_collision_pairs(hand).bodies  # (P, 2)
    geom_body = np.array([g.body for g in geoms])
    self_pairs = np.array([np.isin(pair_bodies, geom_body[moved[f]]).any(axis=1) for f in range(len(coordinate))],
                          dtype=bool).reshape(len(coordinate), len(pair_bodies))
    return Fingers(coordinate=coordinate, direction=direction[coordinate], geoms=moved, speed=speed, spread=spread,
                   self_pairs=self_pairs)


def _geom_distances(problem: GraspProblem, position, rotation, actuated, witness, columns: np.ndarray):
    """Witness points (B, G', 3) and signed distances (B, G') of the geoms ``columns`` (G',) at the configurations."""
    poses = body_poses(problem.hand, problem.hand.joints_from_actuated(actuated))
    geom_p, geom_R = geom_poses_from_bodies(problem, position, rotation, poses.position, poses.rotation)
    return project_witness(problem, geom_p[:, columns], geom_R[:, columns], witness, columns=columns)


def open_hand_approach(hand: RobotModel, rotation: np.ndarray) -> np.ndarray:
    """(B, 3) the palm's approach axis at the open hand, in the object frame, for root orientations (B, 3, 3)
    (:func:`synergrasp.sim.execute.approach_direction` is the axis at given joints, in the root frame)."""
    q_open = hand.joints_from_actuated(open_hand(hand))
    palm = site_poses(hand, q_open, [hand.palm_site]).rotation[0] if hand.palm_site else np.eye(3)
    return rotation @ (palm @ hand.approach_axis)


def approach(problem: GraspProblem, trials: Trials) -> tuple[np.ndarray, np.ndarray]:
    """Move each trial's hand (joints held) along its approach axis until a geom is ``CONTACT_GAP`` from the object.

    Returns:
        position (B, 3) [m] the stopped root positions, and the geoms' witness points (B, G, 3) [m] (geom frames).
    """
    position = trials.position.copy()
    direction = open_hand_approach(problem.hand, trials.rotation)
    witness = np.broadcast_to(problem.geom_probes[:, 0], (len(position), len(problem.geoms), 3)).copy()
    # joints are held: the geoms' poses relative to the root are computed once, then only translated
    poses = body_poses(problem.hand, problem.hand.joints_from_actuated(trials.actuated))
    zero = np.zeros_like(position)
    geom_offset, geom_R = geom_poses_from_bodies(problem, zero, trials.rotation, poses.position, poses.rotation)
    # travel at which the trial's palm would be the object's bounding radius past its aim point
    limit = np.einsum("bi,bi->b", trials.aim - trials.position, direction) + float(problem.obj.bounding_radius)
    travelled = np.zeros(len(position))
    active = np.ones(len(position), dtype=bool)
    for _ in range(APPROACH_ITERATIONS):
        rows = np.flatnonzero(active)
        if rows.size == 0:
            break
        geom_p = geom_offset[rows] + position[rows, None, :]
        w, sd = project_witness(problem, geom_p, geom_R[rows], witness[rows])
        witness[rows] = w
        gap = sd.min(axis=1) - CONTACT_GAP
        position[rows] += direction[rows] * gap[:, None]
        travelled[rows] += gap
        active[rows] = (np.abs(gap) > CLOSE_TOLERANCE) & (travelled[rows] < limit[rows])
    return position, witness


def close(problem: GraspProblem, position: np.ndarray, rotation: np.ndarray, actuated: np.ndarray, witness: np.ndarray):
    """Close every finger (conservative advancement) until its links are ``CONTACT_GAP`` from the object or at the limit.

    Args:
        position: (B, 3) [m], rotation (B, 3, 3): root poses (held); actuated (B, na) [rad]: the start (open) values.
        witness: (B, G, 3) [m] witness points in the geom frames.

    Returns:
        actuated (B, na) [rad] of the closed hand, and the updated witness points.
    """
    fingers = hand_fingers(problem.hand)
    lower, upper = actuated_bounds(problem.hand)
    limit = np.where(fingers.direction > 0, upper[fingers.coordinate], lower[fingers.coordinate])
    actuated = actuated.copy()
    witness = witness.copy()
    moving = np.ones((len(position), len(fingers.coordinate)), dtype=bool)
    columns = np.flatnonzero(fingers.geoms.any(axis=0))  # only the geoms the fingers move
    member = fingers.geoms[:, columns]
    for _ in range(CLOSE_ITERATIONS):
        rows = np.flatnonzero(moving.any(axis=1))
        if rows.size == 0:
            break
        block = witness[rows]
        w, sd = _geom_distances(problem, position[rows], rotation[rows], actuated[rows], block[:, columns], columns)
        block[:, columns] = w
        witness[rows] = block
        finger_sd = np.where(member[None], sd[:, None, :], np.inf).min(axis=2)  # (b, nf)
        gap = finger_sd - CONTACT_GAP
        value = actuated[rows][:, fingers.coordinate]
        target = value + fingers.direction * gap / fingers.speed
        target = np.where(fingers.direction > 0, np.minimum(target, limit), np.maximum(target, limit))
        at_limit = np.isclose(value, limit) & (gap > 0)
        still = moving[rows] & (np.abs(gap) > CLOSE_TOLERANCE) & ~at_limit
        new = np.where(moving[rows], target, value)
        values = actuated[rows]
        values[:, fingers.coordinate] = new
        values = np.clip(values, lower, upper)
        blocked = _self_blocked(problem.hand, fingers, values) & moving[rows]
        hitting = np.flatnonzero(blocked.any(axis=1))
        if hitting.size:
            # a finger whose step runs it into the hand itself bisects the step (SELF_HALVINGS times) between where
            # it was and where it hit, keeps the last value clear of the hand and stops
            sub, stuck = values[hitting], blocked[hitting]
            attempt = sub[:, fingers.coordinate]
            low = np.where(stuck, value[hitting], attempt)  # clear of the hand
            high = attempt.copy()  # into the hand, for the blocked fingers
            for _ in range(SELF_HALVINGS):
                middle = np.where(stuck, 0.5 * (low + high), attempt)
                sub[:, fingers.coordinate] = middle
                hit = _self_blocked(problem.hand, fingers, sub) & stuck
                high = np.where(hit, middle, high)
                low = np.where(stuck & ~hit, middle, low)
            sub[:, fingers.coordinate] = low
            values[hitting] = sub
            still &= ~blocked
        actuated[rows] = values
        moving[rows] = still
    return actuated, witness


SELF_HALVINGS = 6
"""Bisections of a finger's step that ran it into the hand itself: it stops within 1/64 of that step of the
contact."""


def _self_blocked(hand: RobotModel, fingers: Fingers, actuated: np.ndarray) -> np.ndarray:
    """(B, nf) bool: the fingers that move a link of a penetrating self-collision pair at ``actuated`` (B, na);
    all False for a hand without self-collision pairs."""
    if not fingers.self_pairs.shape[1]:
        return np.zeros((len(actuated), len(fingers.coordinate)), dtype=bool)
    penetrating = self_contacts(hand, hand.joints_from_actuated(actuated)).distance < 0.0  # (B, P)
    return np.einsum("bp,fp->bf", penetrating, fingers.self_pairs) > 0
