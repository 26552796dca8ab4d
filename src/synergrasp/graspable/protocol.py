"""Paper 2's synthesis protocol: start poses in a ball around the object, and the evaluation table's metrics.

Paper 2 (section V) starts 100 trials from hand positions drawn inside a 0.4 m sphere around the object, the palm
normal pointing at the object centre, and reports how many reach the graspable space, their iterations, how many
are kinematically feasible, and two distances: start to final hand position, and start to the nearest GMM centre.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from synergrasp._validation import as_batch, check_int, check_positive
from synergrasp.errors import InvalidParameterError
from synergrasp.graspable.paper import PAPER_START_RADIUS
from synergrasp.graspable.synthesis import SynthesisResult


def perpendicular_basis(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (batch, 3) completing unit ``direction`` (batch, 3) to a right-handed frame ``(e1, e2, d)``."""
    helper = np.zeros_like(direction)
    use_y = np.abs(direction[:, 0]) > 0.9
    helper[~use_y, 0] = 1.0
    helper[use_y, 1] = 1.0
    e1 = np.cross(helper, direction)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, np.cross(direction, e1)


def palm_facing_rotation(direction: np.ndarray, roll: np.ndarray, approach_axis: np.ndarray) -> np.ndarray:
    """Rotations ``R_object_hand`` (batch, 3, 3) that turn the hand's approach axis onto ``direction``.

    direction: (batch, 3) [-] where the palm should face, in the object frame (normalized here).
    roll: (batch,) [rad] rotation of the hand about that direction (zero: a fixed, arbitrary reference roll).
    approach_axis: (3,) [-] the palm's approach axis in the hand root body's frame.
    ``R @ approach_axis == direction / |direction|`` for every row.
    """
    axis = np.asarray(approach_axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    target = direction / np.linalg.norm(direction, axis=1, keepdims=True)
    a1, a2 = perpendicular_basis(axis[None])
    basis_hand = np.stack([a1[0], a2[0], axis], axis=1)  # (3, 3), columns (a1, a2, axis)
    d1, d2 = perpendicular_basis(target)
    cos_roll, sin_roll = np.cos(roll)[:, None], np.sin(roll)[:, None]
    rolled1 = cos_roll * d1 + sin_roll * d2
    rolled2 = np.cross(target, rolled1)
    basis_object = np.stack([rolled1, rolled2, target], axis=2)  # (batch, 3, 3)
    return basis_object @ basis_hand.T


def initial_poses(
    n_trials: int,
    approach_axis: np.ndarray,
    palm_offset: np.ndarray,
    radius: float = PAPER_START_RADIUS,
    center: np.ndarray = (0.0, 0.0, 0.0),
    random_state: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Paper 2's start poses: palm points uniform in a ball, the palm facing the centre, a uniform random roll.

    n_trials: number of poses.
    approach_axis: (3,) [-] palm approach axis in the hand root body's frame (e.g. +z for the Barrett hand).
    palm_offset: (3,) [m] the palm point in the hand root body's frame.
    radius: [m] radius of the ball of palm points; center: (3,) [m] the object centre in the object frame.
    Returns ``position`` (n_trials, 3) [m], the root body's origins ``palm - R @ palm_offset``, and
    ``rotation`` (n_trials, 3, 3), ``R_object_hand``, with ``R @ approach_axis`` pointing from the palm point
    to the centre.
    """
    count = check_int("n_trials", n_trials, minimum=1)
    ball_radius = check_positive("radius", radius)
    axis, _ = as_batch("approach_axis", approach_axis, (3,))
    offset, _ = as_batch("palm_offset", palm_offset, (3,))
    centre, _ = as_batch("center", center, (3,))
    if np.linalg.norm(axis) == 0:
        raise InvalidParameterError("The 'approach_axis' parameter must be a nonzero vector. Got (0, 0, 0) instead.")
    rng = np.random.default_rng(random_state)
    directions = rng.standard_normal((count, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    distances = ball_radius * rng.random(count) ** (1.0 / 3.0)
    palm = centre + distances[:, None] * directions
    rotation = palm_facing_rotation(-directions, rng.uniform(-np.pi, np.pi, count), axis[0])
    return palm - rotation @ offset[0], rotation


def joints_within_limits(joints: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Kinematic feasibility (batch,) bool: every joint (batch, nj) [rad] inside [lower, upper] (nj,) [rad]."""
    return np.all((joints >= np.asarray(lower)) & (joints <= np.asarray(upper)), axis=1)


@dataclass(frozen=True)
class SynthesisMetrics:
    """Paper 2's evaluation table for one batch of synthesis trials (distances in metres, unscaled)."""

    trials: int
    reached: int
    iterations_mean: float
    iterations_min: int
    iterations_max: int
    kinematically_feasible: int
    distance_init_final_m_mean: float
    distance_init_final_m_std: float
    distance_init_nearest_center_m_mean: float
    distance_init_nearest_center_m_std: float

    def as_dict(self) -> dict[str, float | int]:
        """The metrics as a flat dictionary, in the table's order."""
        return dataclasses.asdict(self)


def synthesis_metrics(
    result: SynthesisResult, center_positions: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> SynthesisMetrics:
    """The evaluation table of a synthesis run.

    result: the trials' :class:`SynthesisResult`.
    center_positions: (K, 3) [m] position part of the GMM centres, in the object frame (unscaled).
    lower, upper: (nj,) [rad] joint limits; a final grasp is kinematically feasible when all joints lie inside.
    Standard deviations are population ones (ddof 0).
    """
    centres = np.asarray(center_positions, dtype=np.float64).reshape(-1, 3)
    moved = np.linalg.norm(result.position - result.init_position, axis=1)
    to_centres = np.linalg.norm(result.init_position[:, None, :] - centres[None], axis=2).min(axis=1)
    return SynthesisMetrics(
        trials=int(result.trials),
        reached=int(np.count_nonzero(result.reached)),
        iterations_mean=float(result.iterations.mean()),
        iterations_min=int(result.iterations.min()),
        iterations_max=int(result.iterations.max()),
        kinematically_feasible=int(np.count_nonzero(joints_within_limits(result.joints, lower, upper))),
        distance_init_final_m_mean=float(moved.mean()),
        distance_init_final_m_std=float(moved.std()),
        distance_init_nearest_center_m_mean=float(to_centres.mean()),
        distance_init_nearest_center_m_std=float(to_centres.std()),
    )
