"""Operational-space trajectories of paper 1, eqs. (9)-(12): a straight segment and an angle-axis rotation, both timed
by the fifth-order (quintic) law with zero velocity and acceleration at both ends.

* Time law (eq. 10 with its boundary conditions): s(t) = L (10 tau^3 - 15 tau^4 + 6 tau^5), tau = t / T in [0, 1];
  its peak speed, at tau = 1/2, is 15 L / (8 T).
* Position (eq. 9): p(s) = p_i + s (p_f - p_i) / ||p_f - p_i||, s in [0, L = ||p_f - p_i||].
* Orientation (eqs. 11-12): R^i_f = R_i^T R_f has angle theta_f and axis r^i (expressed in the initial frame);
  R_e(t) = R_i R(theta(t), r^i), theta(t) the same quintic law over [0, theta_f]; angular velocity (world frame)
  omega(t) = theta_dot(t) R_i r^i.

Times outside [0, T] are clamped: the trajectory rests at its ends.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synergrasp._validation import as_batch, check_positive
from synergrasp.spatial import axis_angle_matrix, matrix_log, matrix_to_quat

QUINTIC_PEAK_SPEED = 15.0 / 8.0
"""Peak of s_dot in units of L / T for the quintic law (at t = T / 2)."""


@dataclass(frozen=True)
class TimeLaw:
    """Samples of a time law: s (batch,) [path unit], s_dot (batch,) [unit/s], s_ddot (batch,) [unit/s^2]."""

    s: np.ndarray
    s_dot: np.ndarray
    s_ddot: np.ndarray


def quintic_time_law(t: object, duration: float, length: float = 1.0) -> TimeLaw:
    """The quintic law from 0 to ``length`` over ``duration`` [s] at times ``t`` (batch,) [s] (clamped to [0, T]).

    Zero velocity and acceleration at t = 0 and t = T; s(T) = length.
    """
    duration = check_positive("duration", duration)
    t = np.clip(np.atleast_1d(np.asarray(t, dtype=np.float64)), 0.0, duration)
    tau = t / duration
    s = length * tau**3 * (10 - 15 * tau + 6 * tau**2)
    s_dot = length / duration * 30 * tau**2 * (1 - 2 * tau + tau**2)
    s_ddot = length / duration**2 * 60 * tau * (1 - 3 * tau + 2 * tau**2)
    return TimeLaw(s, s_dot, s_ddot)


def quintic_duration(length: float, peak_speed: float) -> float:
    """Shortest duration [s] whose quintic law over ``length`` stays at or below ``peak_speed`` (same units / s)."""
    check_positive("peak_speed", peak_speed)
    return QUINTIC_PEAK_SPEED * abs(float(length)) / peak_speed


@dataclass(frozen=True)
class PoseReference:
    """Reference samples of a pose trajectory, world frame.

    Attributes:
        position: (batch, 3) [m]; velocity: (batch, 3) [m/s]; acceleration: (batch, 3) [m/s^2].
        rotation: (batch, 3, 3); angular_velocity: (batch, 3) [rad/s]; angular_acceleration: (batch, 3) [rad/s^2].
        quaternion: (batch, 4) the rotations as unit quaternions (w >= 0), for the CLIK orientation error.
    """

    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    rotation: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    quaternion: np.ndarray


@dataclass(frozen=True)
class PoseTrajectory:
    """A straight-line, angle-axis pose trajectory from ``T_world_initial`` to ``T_world_final`` in ``duration``.

    Attributes:
        initial_position, final_position: (3,) [m]; initial_rotation, final_rotation: (3, 3).
        duration: T [s].
        length: ||p_f - p_i|| [m]; direction: (3,) unit vector (zeros for a pure rotation).
        angle: theta_f [rad] in [0, pi]; axis: r^i (3,), unit, in the initial frame (zeros without rotation).
    """

    initial_position: np.ndarray
    initial_rotation: np.ndarray
    final_position: np.ndarray
    final_rotation: np.ndarray
    duration: float
    length: float
    direction: np.ndarray
    angle: float
    axis: np.ndarray

    @classmethod
    def between(cls, initial_position: object, initial_rotation: object, final_position: object,
                final_rotation: object, duration: float) -> PoseTrajectory:
        """The trajectory between two poses (positions (3,) [m], rotations (3, 3)) over ``duration`` [s]."""
        p_i, _ = as_batch("initial_position", initial_position, (3,))
        p_f, _ = as_batch("final_position", final_position, (3,))
        R_i, _ = as_batch("initial_rotation", initial_rotation, (3, 3))
        R_f, _ = as_batch("final_rotation", final_rotation, (3, 3))
        duration = check_positive("duration", duration)
        delta = p_f[0] - p_i[0]
        length = float(np.linalg.norm(delta))
        direction = delta / length if length > 0 else np.zeros(3)
        rotation_vector = matrix_log(R_i[0].T @ R_f[0])
        angle = float(np.linalg.norm(rotation_vector))
        axis = rotation_vector / angle if angle > 0 else np.zeros(3)
        return cls(p_i[0], R_i[0], p_f[0], R_f[0], duration, length, direction, angle, axis)

    def sample(self, t: object) -> PoseReference:
        """The reference at times ``t`` (batch,) [s] (clamped to [0, T])."""
        path = quintic_time_law(t, self.duration, self.length)
        turn = quintic_time_law(t, self.duration, self.angle)
        position = self.initial_position + path.s[:, None] * self.direction
        rotation = self.initial_rotation @ axis_angle_matrix(self.axis, turn.s)
        world_axis = self.initial_rotation @ self.axis
        return PoseReference(
            position=position,
            velocity=path.s_dot[:, None] * self.direction,
            acceleration=path.s_ddot[:, None] * self.direction,
            rotation=rotation,
            angular_velocity=turn.s_dot[:, None] * world_axis,
            angular_acceleration=turn.s_ddot[:, None] * world_axis,
            quaternion=matrix_to_quat(rotation),
        )
