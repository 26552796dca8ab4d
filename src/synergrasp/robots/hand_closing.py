"""How a hand opens and closes, from its model: the open hand, the bounds of its actuated coordinates, and the way
each coordinate closes, and which held coordinate turns the thumb into opposition.

:func:`closing_directions` is what generation, refinement, placement and the physics execution close with: the
sidecar's ``closing_directions`` where it names an actuator, 0 (held) for its ``posture_actuators``, else the
geometric guess (:func:`geometric_closing_direction`: the way that brings the fingertips toward the grasp centre, a
point in front of the palm; 0 for a coordinate that hardly moves them, such as a spread). :func:`opposition` is the
coordinate the generation starts at its opposed value and the placement tries values of.
"""

from __future__ import annotations

from dataclasses import dataclass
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


def grasp_centre(hand: RobotModel) -> np.ndarray:
    """(3,) [m] the grasp centre in the root frame: :data:`GRASP_DEPTH` in front of the palm site along the approach
    axis, at the open hand (the root origin's, without a palm site)."""
    if hand.palm_site is None:
        return GRASP_DEPTH * np.asarray(hand.approach_axis, dtype=np.float64)
    palm = site_poses(hand, hand.joints_from_actuated(open_hand(hand)), [hand.palm_site])
    return palm.position[0] + GRASP_DEPTH * (palm.rotation[0] @ hand.approach_axis)


def geometric_closing_direction(hand: RobotModel) -> np.ndarray:
    """(na,) +1 / -1 / 0 per actuated coordinate: moving it that way brings the fingertips toward the grasp centre.

    The grasp centre is a point ``GRASP_DEPTH`` in front of the palm along the approach axis; a coordinate whose full
    travel brings the fingertips nearer to it by less than :data:`MIN_CLOSING_GAIN` or :data:`CLOSING_FRACTION`
    of their mean distance to it (a spread) gets 0.
    """
    tips = hand.fingertip_sites or hand.contact_sites
    if not tips:
        return np.zeros(hand.na)
    centre = grasp_centre(hand)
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


OPPOSITION_VALUES = 41
"""Values, evenly over its range, at which a held coordinate's effect on the thumb is measured."""
CLOSING_STEPS = 21
"""Closing fractions, 0 (open) to 1 (every closing coordinate at its limit), of the path those values are tried on."""


@dataclass(frozen=True)
class Opposition:
    """The held coordinate that turns the thumb into opposition, and where it does.

    Attributes:
        coordinate: index of the actuated coordinate.
        value: [rad or m] its opposed value: the thumb's fingertip, closing with the hand, passes nearest the grasp
            centre (:func:`grasp_centre`).
        distance: [m] how near it passes there.
        fingertips: how many fingertips the coordinate moves (1: the thumb alone; the SVH's also spreads the ring
            and little finger).
        inferred: True when the sidecar names no ``opposition_actuator`` and the coordinate was inferred.
    """

    coordinate: int
    value: float
    distance: float
    fingertips: int
    inferred: bool


@lru_cache(maxsize=32)
def opposition(hand: RobotModel) -> Opposition | None:
    """The hand's opposition coordinate (its sidecar's ``opposition_actuator``, else inferred) and its opposed value.

    A held coordinate (:func:`closing_directions` 0) is swept over its range (:data:`OPPOSITION_VALUES` values, the
    other held coordinates at the open hand) while the closing coordinates move from the open hand to their limits
    together (:data:`CLOSING_STEPS` fractions); at each value, how near each fingertip comes to the grasp centre on
    that path is measured. The opposed value is where the fingertip the coordinate affects most comes nearest.

    Inferred: the thumb is the fingertip farthest from the mean of the others at the open hand (of three or more),
    and the coordinate is the held one that moves the thumb alone and changes its nearest approach the most (the
    Shadow Hand's THJ5, the Allegro's ``thj1``). None when no held coordinate moves the thumb alone (the Barrett's
    spread moves two fingers), or the hand has no held coordinates or fewer than three fingertips.
    """
    tips = list(hand.fingertip_sites or hand.contact_sites)
    if not tips:
        return None
    sweep = _ThumbSweep.of(hand, tips)
    if hand.opposition_actuator is not None:
        named = hand.actuator_coordinate(hand.opposition_actuator)
        values, nearest, moved = sweep.nearest_approach(named)
        tip = int(np.argmax(np.ptp(nearest, axis=0)))
        return _opposed(named, values, nearest[:, tip], int(moved.sum()), inferred=False)
    held = np.flatnonzero(closing_directions(hand) == 0)
    if len(tips) < 3 or not len(held):
        return None
    at_open = site_poses(hand, hand.joints_from_actuated(open_hand(hand)), tips).position
    others = (at_open.sum(axis=0) - at_open) / (len(tips) - 1)
    thumb = int(np.argmax(np.linalg.norm(at_open - others, axis=1)))
    best: tuple[float, Opposition] | None = None
    for k in held:
        values, nearest, moved = sweep.nearest_approach(int(k))
        if list(np.flatnonzero(moved)) != [thumb]:
            continue
        effect = float(np.ptp(nearest[:, thumb]))
        if best is None or effect > best[0]:
            best = (effect, _opposed(int(k), values, nearest[:, thumb], 1, inferred=True))
    return best[1] if best is not None else None


def _opposed(coordinate: int, values: np.ndarray, nearest: np.ndarray, fingertips: int, *, inferred: bool
             ) -> Opposition:
    index = int(np.argmin(nearest))
    return Opposition(coordinate, float(values[index]), float(nearest[index]), fingertips, inferred)


@dataclass(frozen=True)
class _ThumbSweep:
    """What every held coordinate's sweep shares: the closing path (S, na) from the open hand to the closing
    coordinates' limits, the grasp centre (3,) [m] and the fingertips measured."""

    hand: RobotModel
    path: np.ndarray
    centre: np.ndarray
    tips: list[str]

    @classmethod
    def of(cls, hand: RobotModel, tips: list[str]) -> _ThumbSweep:
        direction = closing_directions(hand)
        lower, upper = actuated_bounds(hand)
        base = open_hand(hand)
        limit = np.where(direction > 0, upper, lower)
        travel = np.where((direction != 0) & np.isfinite(limit), limit - base, 0.0)
        return cls(hand, base + np.linspace(0.0, 1.0, CLOSING_STEPS)[:, None] * travel, grasp_centre(hand), tips)

    def nearest_approach(self, coordinate: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``coordinate`` swept over its range (values (V,)) along the closing path: how near each fingertip comes
        to the grasp centre (V, T) [m], and which fingertips it moves (T,) bool."""
        hand = self.hand
        lower, upper = actuated_bounds(hand)
        finite = np.isfinite(lower[coordinate]) and np.isfinite(upper[coordinate])
        values = np.linspace(lower[coordinate], upper[coordinate], OPPOSITION_VALUES) if finite \
            else self.path[:1, coordinate]
        actuated = np.repeat(self.path[None], len(values), axis=0)
        actuated[:, :, coordinate] = values[:, None]
        at = site_poses(hand, hand.joints_from_actuated(actuated.reshape(-1, hand.na)), self.tips).position
        at = at.reshape(len(values), CLOSING_STEPS, len(self.tips), 3)
        nearest = np.linalg.norm(at - self.centre, axis=-1).min(axis=1)
        return values, nearest, np.ptp(at, axis=0).max(axis=(0, 2)) > 1e-9
