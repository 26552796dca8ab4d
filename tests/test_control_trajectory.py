"""Quintic time law and angle-axis pose trajectories (paper 1, eqs. 9-12) against their analytic properties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from synergrasp.control import PoseTrajectory, quintic_duration, quintic_time_law
from synergrasp.errors import InvalidParameterError
from synergrasp.spatial import axis_angle_matrix, matrix_log, rotation_angle

finite = st.floats(-1.0, 1.0, allow_nan=False)


@pytest.mark.parametrize("duration, length", [(1.0, 1.0), (2.5, 0.3), (0.4, -0.2)])
def test_quintic_boundary_conditions(duration, length):
    law = quintic_time_law([0.0, duration], duration, length)
    np.testing.assert_allclose(law.s, [0.0, length], atol=1e-15)
    np.testing.assert_allclose(law.s_dot, [0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(law.s_ddot, [0.0, 0.0], atol=1e-15)


@pytest.mark.parametrize("duration, length", [(1.0, 1.0), (2.5, 0.3)])
def test_quintic_peak_speed_is_15_L_over_8_T_at_half_time(duration, length):
    t = np.linspace(0.0, duration, 10001)
    law = quintic_time_law(t, duration, length)
    assert law.s_dot.max() == pytest.approx(15 * length / (8 * duration), rel=1e-7)
    assert t[np.argmax(law.s_dot)] == pytest.approx(duration / 2, abs=1e-3)
    assert quintic_duration(length, law.s_dot.max()) == pytest.approx(duration, rel=1e-7)
    assert np.all(np.diff(law.s) >= 0)


def test_quintic_derivatives_match_finite_differences():
    duration, length, h = 1.7, 0.45, 1e-6
    t = np.linspace(0.05, 1.65, 33)
    law, ahead, behind = (quintic_time_law(t + d, duration, length) for d in (0.0, h, -h))
    np.testing.assert_allclose(law.s_dot, (ahead.s - behind.s) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(law.s_ddot, (ahead.s_dot - behind.s_dot) / (2 * h), atol=1e-6)


def test_quintic_clamps_outside_the_interval_and_checks_duration():
    law = quintic_time_law([-1.0, 5.0], 2.0, 0.7)
    np.testing.assert_allclose(law.s, [0.0, 0.7])
    np.testing.assert_allclose(law.s_dot, [0.0, 0.0])
    with pytest.raises(InvalidParameterError, match="'duration'"):
        quintic_time_law(0.0, 0.0)


def _rotation(vector):
    vector = np.asarray(vector, dtype=np.float64)
    angle = np.linalg.norm(vector)
    return np.eye(3) if angle == 0 else axis_angle_matrix(vector / angle, angle)


@settings(max_examples=30, deadline=None)
@given(st.lists(finite, min_size=3, max_size=3), st.lists(finite, min_size=3, max_size=3),
       st.lists(finite, min_size=3, max_size=3), st.lists(finite, min_size=3, max_size=3))
def test_pose_trajectory_reaches_the_final_pose_on_the_segment(p_i, p_f, v_i, v_f):
    R_i, R_f = _rotation(np.array(v_i) * 2), _rotation(np.array(v_f) * 2)
    trajectory = PoseTrajectory.between(p_i, R_i, p_f, R_f, 1.3)
    ref = trajectory.sample(np.linspace(0.0, 1.3, 27))
    np.testing.assert_allclose(ref.position[-1], p_f, atol=1e-12)
    np.testing.assert_allclose(ref.rotation[0], R_i, atol=1e-12)
    np.testing.assert_allclose(ref.rotation[-1], R_f, atol=1e-9)
    np.testing.assert_allclose(ref.velocity[[0, -1]], 0.0, atol=1e-12)
    np.testing.assert_allclose(ref.angular_velocity[[0, -1]], 0.0, atol=1e-12)
    # every position on the segment p_i -> p_f (eq. 9)
    offset = ref.position - np.asarray(p_i)
    direction = np.asarray(p_f) - np.asarray(p_i)
    if np.linalg.norm(direction) > 1e-9:
        np.testing.assert_allclose(np.cross(offset, direction), 0.0, atol=1e-10)
    # one fixed axis r^i (eq. 12): R_i^T R(t) is a rotation about it
    if trajectory.angle > 1e-6:
        relative = matrix_log(np.swapaxes(R_i, -1, -2)[None] @ ref.rotation)[1:]
        angles = np.linalg.norm(relative, axis=1)
        np.testing.assert_allclose(np.cross(relative, trajectory.axis), 0.0, atol=1e-8)
        np.testing.assert_allclose(angles, rotation_angle(R_i, ref.rotation[1:]), atol=1e-8)


def test_angular_velocity_is_theta_dot_R_i_r_and_matches_finite_differences():
    R_i = _rotation([0.3, -0.5, 0.2])
    R_f = _rotation([-0.4, 0.9, 1.1])
    trajectory = PoseTrajectory.between(np.zeros(3), R_i, np.ones(3), R_f, 2.0)
    t, h = np.linspace(0.1, 1.9, 19), 1e-6
    ref = trajectory.sample(t)
    theta_dot = quintic_time_law(t, 2.0, trajectory.angle).s_dot
    np.testing.assert_allclose(ref.angular_velocity, theta_dot[:, None] * (R_i @ trajectory.axis), atol=1e-14)
    ahead, behind = trajectory.sample(t + h).rotation, trajectory.sample(t - h).rotation
    numeric = matrix_log(ahead @ np.swapaxes(behind, -1, -2)) / (2 * h)  # world-frame angular velocity
    np.testing.assert_allclose(ref.angular_velocity, numeric, atol=1e-6)


def test_pure_rotation_and_rest_trajectories():
    R_f = _rotation([0.0, 0.0, 1.0])
    turn = PoseTrajectory.between(np.zeros(3), np.eye(3), np.zeros(3), R_f, 1.0).sample([0.5, 1.0])
    np.testing.assert_allclose(turn.position, 0.0)
    np.testing.assert_allclose(turn.rotation[-1], R_f, atol=1e-12)
    rest = PoseTrajectory.between(np.ones(3), R_f, np.ones(3), R_f, 1.0).sample([0.0, 0.5, 1.0])
    np.testing.assert_allclose(rest.rotation, np.broadcast_to(R_f, (3, 3, 3)), atol=1e-12)
    np.testing.assert_allclose(rest.velocity, 0.0)
