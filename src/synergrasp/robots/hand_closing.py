"""How a hand opens and closes, from its model: the open hand, the bounds of its actuated coordinates, and the way
each coordinate closes.

:func:`closing_directions` is what generation, refinement, placement and the physics execution close with: the
sidecar's ``closing_directions`` where it names an actuator, 0 (held) for its ``posture_actuators``, else the
geometric guess (:func:`geometric_closing_direction`: the way that brings the fingertips toward a point in front of
the palm; 0 for a coordinate that hardly moves them, such as a spread).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from synergrasp.robots.kinematics import site_poses
from synergrasp.robots.model import RobotModel

GRASP_DEPTH = 0.05
"""[m] the grasp centre's distance in front of the palm, for :func:`geometric_closing_direction`."""


MIN_CLOSING_GAIN = 1e-3
"""[m] the least a coordinate's full travel must bring the fingertips nearer the grasp centre to close the hand."""

CLOSING_FRACTION = 0.05
"""... and the least as a fraction of the fingertips' mean distance to the grasp centre at the open hand: a finger
spread swings the fingertips around the centre and brings them a little nearer, a flexion more. Measured: spreads
at most 2.3 % (the Shadow hand's little finger), flexions 4.9 % (the Shadow's thumb middle joint, held by this
threshold) to 20 % (the Barrett), the SVH's index MCP at 5.1 %."""


def open_hand(hand: RobotModel) -> np.ndarray:
    """(na,) [rad] the open hand: every actuated coordinate at 0, clipped into the coupled limits."""
    lower, upper = actuated_bounds(hand)
    return np.clip(np.zeros(hand.na), lower, upper)


def actuated_bounds(hand: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """(na,), (na,) bounds of the actuated coordinates such that every coupled joint stays within its limits.

    A joint that follows one actuated coordinate, ``q = c a + o``, bounds ``a`` to ``[(l - o) / c, (u - o) / c]``
    (reversed for ``c < 0``); joints that mix several coordinates are not used to bound them.
    """
    lower = np.full(hand.na, -np.inf)
    upper = np.full(hand.na, np.inf)
    C, offset = hand.coupling, hand.coupling_offset
    for j in range(hand.nj):
        columns = np.flatnonzero(np.abs(C[j]) > 1e-12)
        if columns.size != 1:
            continue
        k = int(columns[0])
        c = C[j, k]
        bounds = sorted(((hand.joint_lower[j] - offset[j]) / c, (hand.joint_upper[j] - offset[j]) / c))
        lower[k] = max(lower[k], bounds[0])
        upper[k] = min(upper[k], bounds[1])
    return lower, upper


def geometric_closing_direction(hand: RobotModel) -> np.ndarray:
    """(na,) +1 / -1 / 0 per actuated coordinate: moving it that way brings the fingertips toward the grasp centre.

    The grasp centre is a point ``GRASP_DEPTH`` in front of the palm along the approach axis; a coordinate whose full
    travel brings the fingertips nearer to it by less than :data:`MIN_CLOSING_GAIN` or :data:`CLOSING_FRACTION`
    of their mean distance to it (a spread) gets 0.
    """
    tips = hand.fingertip_sites or hand.contact_sites
    if not tips:
        return np.zeros(hand.na)
    q_open = hand.joints_from_actuated(open_hand(hand))
    if hand.palm_site is not None:
        palm = site_poses(hand, q_open, [hand.palm_site])
        centre = palm.position[0] + GRASP_DEPTH * (palm.rotation[0] @ hand.approach_axis)
    else:
        centre = GRASP_DEPTH * hand.approach_axis
    base = open_hand(hand)
    # row 0: the open hand; rows 1 + 2k, 2 + 2k: coordinate k at its lower, upper bound (kept where infinite)
    bounds = np.stack(actuated_bounds(hand), axis=1)  # (na, 2)
    configurations = np.repeat(base[None], 1 + 2 * hand.na, axis=0)
    rows = np.arange(hand.na)
    configurations[1 + 2 * rows, rows] = np.where(np.isfinite(bounds[:, 0]), bounds[:, 0], base)
    configurations[2 + 2 * rows, rows] = np.where(np.isfinite(bounds[:, 1]), bounds[:, 1], base)
    tips_at = site_poses(hand, hand.joints_from_actuated(configurations), list(tips)).position  # (1 + 2 na, T, 3)
    distance = np.linalg.norm(tips_at - centre, axis=2).mean(axis=1)
    gains = (distance[0] - distance[1:]).reshape(hand.na, 2)  # how much nearer each bound brings the fingertips
    closes = gains.max(axis=1) > max(MIN_CLOSING_GAIN, CLOSING_FRACTION * distance[0])
    return np.where(closes, np.where(gains[:, 0] > gains[:, 1], -1.0, 1.0), 0.0)


@lru_cache(maxsize=32)
def closing_directions(hand: RobotModel) -> np.ndarray:
    """(na,) +1 / -1 / 0 per actuated coordinate: the way it moves when the hand closes (0: held at the grasp's
    value), in the order of the actuated coordinates (see the module docstring). Read-only."""
    direction = geometric_closing_direction(hand)
    for actuator in hand.posture_actuators:
        direction[hand.actuator_coordinate(actuator)] = 0.0
    for actuator, sense in hand.closing_overrides:
        direction[hand.actuator_coordinate(actuator)] = float(sense)
    direction.setflags(write=False)
    return direction
