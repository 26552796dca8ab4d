"""Start configurations of the grasp-generation trials: start positions x an Euler-angle grid of orientations.

Each trial starts with the hand open (every closing coordinate at 0, clipped into its limits; the spread coordinates,
those :func:`~synergrasp.robots.hand_closing.closing_directions` holds (0), at one of ``SPREAD_VALUES`` in turn, but a
coordinate that moves the thumb alone into opposition at its opposed value,
:func:`~synergrasp.robots.hand_closing.opposition`) and
its palm's approach axis pointing at one *aim point* of the object, from one *approach direction*, rolled about
that direction by one *roll* angle, and backed off along the approach direction so far that no part of the hand can be within
``CLEARANCE`` of the object (its distance from the aim point exceeds the object's and the hand's reach);
:mod:`synergrasp.generate.closing` then moves it in until it touches.

* Aim points (``positions``): points on the object's principal axis (the first principal component of surface
  samples) through its centre of mass, spread evenly over the middle ``AIM_SPAN`` of its extent along that axis
  (one point: the centre of mass).
* Orientations (``orientations``): an Euler-angle grid ``azimuth x elevation x roll`` of the approach direction
  ``d = -(cos el cos az, cos el sin az, sin el)`` (the hand sits at ``aim - s d``): azimuths evenly over 360 degrees,
  elevations evenly strictly between -90 and 90 degrees (the poles would repeat one direction for every azimuth),
  rolls evenly over 360 degrees. The default 637 is 13 azimuths x 7 elevations x 7 rolls. Another count ``N`` takes
  the grid ``(n_az, n_el, n_roll)`` with the default's proportions whose size is the smallest at least ``N``, and keeps
  ``N`` of its orientations, evenly spaced in the grid order.
* The seed jitters every start pose a little (a rotation of up to ``JITTER_ANGLE`` about a random axis and a shift of up
  to ``JITTER_FRACTION`` of the object's bounding radius), so that different seeds give different datasets; the
  grid itself does not depend on the seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from synergrasp._validation import check_int
from synergrasp.grasp.contacts import SignedDistanceObject, hand_surface_points
from synergrasp.grasp.self_collision import self_collision_pairs, self_penetration
from synergrasp.robots.hand_closing import actuated_bounds, closing_directions, open_hand, opposition
from synergrasp.robots.kinematics import body_poses, site_poses
from synergrasp.robots.model import RobotModel
from synergrasp.spatial import axis_angle_matrix

DEFAULT_POSITIONS = 5
DEFAULT_ORIENTATIONS = 637
GRID_SHAPE = (13, 7, 7)
"""Default Euler-angle grid: azimuths x elevations x rolls of the approach direction."""

AIM_SPAN = 0.6
"""Aim points cover this fraction of the object's extent along its principal axis."""

SPREAD_VALUES = (0.0, math.pi / 6.0, math.pi / 3.0, math.pi / 2.0)
"""[rad] values the spread coordinates take, trial k getting ``SPREAD_VALUES[k % 4]`` (clipped into its limits; for a
hand whose fingers would cross each other there, the negative value or 0)."""

JITTER_ANGLE = math.radians(3.0)
JITTER_FRACTION = 0.02
CLEARANCE = 0.01
"""[m] least distance at the start between the hand and the object."""

_SURFACE_SAMPLES = 2000
_START_SPACING = 0.01  # [m] surface samples of the hand used to measure its reach from the palm


@dataclass(frozen=True, eq=False)
class Trials:
    """Start configurations of a batch of trials.

    Attributes:
        position: (batch, 3) [m] hand root origin in the object frame.
        rotation: (batch, 3, 3) hand root orientation in the object frame.
        actuated: (batch, na) [rad] actuated coordinates (the open hand).
        aim: (batch, 3) [m] the aim point of each trial, object frame.
    """

    position: np.ndarray
    rotation: np.ndarray
    actuated: np.ndarray
    aim: np.ndarray

    def __len__(self) -> int:
        return len(self.position)

    def subset(self, index: np.ndarray) -> Trials:
        """The trials at ``index`` (int array)."""
        return Trials(self.position[index], self.rotation[index], self.actuated[index], self.aim[index])


def grid_shape(orientations: int) -> tuple[int, int, int]:
    """The (azimuths, elevations, rolls) grid for ``orientations`` trials (its size may exceed the count)."""
    orientations = check_int("orientations", orientations, minimum=1)
    base = np.array(GRID_SHAPE, dtype=np.float64)
    scale = (orientations / base.prod()) ** (1.0 / 3.0)
    while True:
        shape = tuple(int(v) for v in np.maximum(1, np.round(base * scale)))
        if math.prod(shape) >= orientations:
            return shape
        scale *= 1.02


def approach_rotations(orientations: int) -> np.ndarray:
    """(orientations, 3, 3) frames whose third column is the approach direction ``d`` and first the roll reference.

    Columns ``(u, v, d)`` right-handed: ``d`` from the hand toward the object, ``u`` rotated by the roll angle about d.
    """
    n_az, n_el, n_roll = grid_shape(orientations)
    azimuth = 2.0 * math.pi * np.arange(n_az) / n_az
    elevation = -0.5 * math.pi + math.pi * (np.arange(n_el) + 0.5) / n_el
    roll = 2.0 * math.pi * np.arange(n_roll) / n_roll
    az, el, ro = (a.ravel() for a in np.meshgrid(azimuth, elevation, roll, indexing="ij"))
    keep = np.round(np.linspace(0, az.size - 1, orientations)).astype(np.int64)
    az, el, ro = az[keep], el[keep], ro[keep]
    d = -np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], axis=1)
    east = np.stack([-np.sin(az), np.cos(az), np.zeros_like(az)], axis=1)  # horizontal, orthogonal to d
    north = np.cross(d, east)
    u = np.cos(ro)[:, None] * east + np.sin(ro)[:, None] * north
    v = np.cross(d, u)
    return np.stack([u, v, d], axis=2)


def aim_points(obj: SignedDistanceObject, positions: int) -> np.ndarray:
    """(positions, 3) [m] aim points on the object's principal axis through its centre of mass."""
    positions = check_int("positions", positions, minimum=1)
    center = np.asarray(obj.center_of_mass, dtype=np.float64)
    if positions == 1:
        return center[None]
    samples = np.asarray(obj.sample_surface(_SURFACE_SAMPLES, seed=0).points)
    centred = samples - center
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    axis = vt[0]
    extent = centred @ axis
    offsets = np.linspace(extent.min(), extent.max(), positions) * AIM_SPAN
    return center + offsets[:, None] * axis


def _random_rotations(rng: np.random.Generator, count: int, max_angle: float) -> np.ndarray:
    axis = rng.normal(size=(count, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return axis_angle_matrix(axis, rng.uniform(0.0, max_angle, size=count))


def _spread_starts(hand: RobotModel, lower: np.ndarray, upper: np.ndarray, spread: np.ndarray) -> np.ndarray:
    """(len(SPREAD_VALUES), nspread) [rad] the spread coordinates' start values: each of ``SPREAD_VALUES`` clipped
    into the coordinates' bounds, or its negative, or 0 (clipped), whichever first keeps the open hand out of
    itself (fingers that swing across each other; :func:`~synergrasp.grasp.self_collision.self_penetration`); the
    opposition coordinate (:func:`~synergrasp.robots.hand_closing.opposition`) at its opposed value in every one,
    if it moves the thumb alone."""
    values = np.asarray(SPREAD_VALUES)[:, None]
    starts = np.clip(np.broadcast_to(values, (len(values), len(spread))), lower[spread], upper[spread])
    opposed = opposition(hand)
    # one that moves other fingers too (the SVH's) is a spread, which gives the trials their variety
    thumb = np.zeros(len(spread), dtype=bool) if opposed is None or opposed.fingertips > 1 \
        else spread == opposed.coordinate
    if thumb.any():
        starts[:, thumb] = opposed.value
    if not len(self_collision_pairs(hand)) or not len(spread):
        return starts
    open_actuated = open_hand(hand)
    candidates = np.stack([starts, np.clip(-np.broadcast_to(values, starts.shape), lower[spread], upper[spread]),
                           np.broadcast_to(open_actuated[spread], starts.shape)], axis=1)  # (values, 3, nspread)
    candidates[:, :, thumb] = starts[:, None, thumb]
    actuated = np.broadcast_to(open_actuated, (*candidates.shape[:2], hand.na)).copy()
    actuated[..., spread] = candidates
    clear = self_penetration(hand, hand.joints_from_actuated(actuated.reshape(-1, hand.na))).reshape(
        candidates.shape[:2]) <= 0.0
    chosen = np.where(clear.any(axis=1), np.argmax(clear, axis=1), -1)
    rows = np.flatnonzero(chosen >= 0)
    starts[rows] = candidates[rows, chosen[rows]]
    return starts


def make_trials(
    hand: RobotModel,
    obj: SignedDistanceObject,
    positions: int = DEFAULT_POSITIONS,
    orientations: int = DEFAULT_ORIENTATIONS,
    seed: int = 0,
) -> Trials:
    """The ``positions x orientations`` start configurations (position-major order), see the module docstring."""
    seed = check_int("seed", seed, minimum=0)
    aims = aim_points(obj, positions)
    frames = approach_rotations(orientations)
    q_open = hand.joints_from_actuated(open_hand(hand))
    if hand.palm_site is not None:
        palm = site_poses(hand, q_open, [hand.palm_site])
        palm_position, palm_rotation = palm.position[0], palm.rotation[0]
    else:  # no palm site: the root frame is the palm frame
        palm_position, palm_rotation = np.zeros(3), np.eye(3)
    approach_root = palm_rotation @ hand.approach_axis  # approach axis in the root frame
    # A root frame (u_r, v_r, a_r) with a_r the approach axis; R maps it onto the trial frame (u, v, d).
    helper = np.eye(3)[int(np.argmin(np.abs(approach_root)))]
    u_r = np.cross(helper, approach_root)
    u_r /= np.linalg.norm(u_r)
    root_frame = np.stack([u_r, np.cross(approach_root, u_r), approach_root], axis=1)
    rotation = np.einsum("oij,kj->oik", frames, root_frame)  # (O, 3, 3): R = F root_frame^T
    rotation = np.broadcast_to(rotation, (len(aims), *rotation.shape)).reshape(-1, 3, 3)
    aim = np.repeat(aims, len(frames), axis=0)
    rng = np.random.default_rng(seed)
    count = len(aim)
    rotation = np.einsum("bij,bjk->bik", _random_rotations(rng, count, JITTER_ANGLE), rotation)
    aim = aim + rng.uniform(-1.0, 1.0, size=(count, 3)) * JITTER_FRACTION * float(obj.bounding_radius)
    direction = rotation @ approach_root  # (B, 3) approach direction in the object frame
    actuated = np.broadcast_to(open_hand(hand), (count, hand.na)).copy()
    lower, upper = actuated_bounds(hand)
    spread = np.flatnonzero(closing_directions(hand) == 0)
    actuated[:, spread] = _spread_starts(hand, lower, upper, spread)[np.arange(count) % len(SPREAD_VALUES)]
    # The palm site on the line through the aim point, far enough back that the hand surely clears the object.
    reach = float(np.max(np.linalg.norm(_hand_points_root(hand, actuated) - palm_position, axis=-1)))
    standoff = np.linalg.norm(aim - obj.center_of_mass, axis=1) + float(obj.bounding_radius) + reach + CLEARANCE
    position = aim - standoff[:, None] * direction - np.einsum("bij,j->bi", rotation, palm_position)
    return Trials(position=position, rotation=rotation, actuated=actuated, aim=aim)


def _hand_points_root(hand: RobotModel, actuated: np.ndarray) -> np.ndarray:
    """(B, n, 3) [m] coarse surface samples of the hand's geoms in the root frame for actuated (B, na) [rad]."""
    samples = hand_surface_points(hand, _START_SPACING)
    poses = body_poses(hand, hand.joints_from_actuated(np.unique(actuated, axis=0)))
    return poses.position[:, samples.body] + np.einsum("bnij,nj->bni", poses.rotation[:, samples.body], samples.local)
