"""The spatial core: known answers, MuJoCo's own quaternion routines and SciPy's rotations agree with it."""

import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from synergrasp.spatial import (axis_angle_matrix, axis_angle_quat, matrix_exp, matrix_log, matrix_to_quat,
                                quat_conjugate, quat_multiply, quat_to_matrix, quaternion_error, rotation_about_z,
                                rotation_angle, skew)


@pytest.fixture(scope="module")
def quaternions() -> np.ndarray:
    """(64, 4) random unit quaternions (w, x, y, z), both signs of w, and the four 180 deg turns (Shepperd pivots)."""
    q = np.random.default_rng(0).normal(size=(60, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    return np.concatenate([q, np.eye(4)])


def test_quarter_turn_about_z_maps_x_to_y():
    q = axis_angle_quat([0.0, 0.0, 1.0], np.pi / 2)
    np.testing.assert_allclose(q, [np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)])
    np.testing.assert_allclose(quat_to_matrix(q) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(quat_to_matrix(q), rotation_about_z(np.pi / 2), atol=1e-15)


def test_skew_is_the_cross_product():
    rng = np.random.default_rng(1)
    v, u = rng.normal(size=(2, 10, 3))
    np.testing.assert_allclose(skew(v) @ u[..., None], np.cross(v, u)[..., None], atol=1e-14)
    np.testing.assert_array_equal(skew(v), -np.swapaxes(skew(v), -1, -2))


def test_quaternions_to_matrices_agree_with_mujoco_and_scipy(quaternions):
    R = quat_to_matrix(quaternions)
    for q, matrix in zip(quaternions, R):
        expected = np.zeros(9)
        mujoco.mju_quat2Mat(expected, q)
        np.testing.assert_allclose(matrix, expected.reshape(3, 3), atol=1e-14)
    np.testing.assert_allclose(R, Rotation.from_quat(quaternions, scalar_first=True).as_matrix(), atol=1e-14)


def test_matrix_to_quat_inverts_and_picks_non_negative_w(quaternions):
    q = matrix_to_quat(quat_to_matrix(quaternions))
    assert np.all(q[:, 0] >= 0)
    np.testing.assert_allclose(q, np.where(quaternions[:, :1] < 0, -quaternions, quaternions), atol=1e-14)


def test_hamilton_product_is_matrix_product_and_agrees_with_mujoco(quaternions):
    a, b = quaternions[:32], quaternions[32:]
    product = quat_multiply(a, b)
    np.testing.assert_allclose(quat_to_matrix(product), quat_to_matrix(a) @ quat_to_matrix(b), atol=1e-14)
    for qa, qb, qab in zip(a, b, product):
        expected = np.zeros(4)
        mujoco.mju_mulQuat(expected, qa, qb)
        np.testing.assert_allclose(qab, expected, atol=1e-15)
    np.testing.assert_allclose(quat_multiply(a, quat_conjugate(a)), np.tile([1.0, 0, 0, 0], (32, 1)), atol=1e-15)


def test_exp_and_log_are_inverse_and_agree_with_axis_angle():
    rng = np.random.default_rng(2)
    axis = rng.normal(size=(50, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    angle = rng.uniform(0.0, np.pi - 1e-3, size=50)
    omega = axis * angle[:, None]
    R = matrix_exp(omega)
    np.testing.assert_allclose(R, axis_angle_matrix(axis, angle), atol=1e-14)
    np.testing.assert_allclose(R, quat_to_matrix(axis_angle_quat(axis, angle)), atol=1e-14)
    np.testing.assert_allclose(matrix_log(R), omega, atol=1e-12)
    np.testing.assert_allclose(rotation_angle(np.eye(3), R), angle, atol=1e-7)


def test_exp_below_the_series_threshold_is_first_order():
    omega = np.array([[3e-9, -2e-9, 1e-9], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(matrix_exp(omega), np.eye(3) + skew(omega), atol=1e-17)


def test_rotation_angle_of_known_turns():
    assert rotation_angle(np.eye(3), rotation_about_z(0.3)) == pytest.approx(0.3)
    assert rotation_angle(rotation_about_z(-2.0), rotation_about_z(2.0)) == pytest.approx(2 * np.pi - 4.0)
    assert rotation_angle(np.eye(3), np.diag([-1.0, -1.0, 1.0])) == pytest.approx(np.pi)


def test_quaternion_error_is_the_rotation_vector_half_sine(quaternions):
    """|e_o| = sin(theta / 2) along the axis from the current to the desired orientation, for either sign of q_d."""
    turn = axis_angle_quat([1.0, 0.0, 0.0], 0.5)
    current = quaternions[:10]
    desired = quat_multiply(turn, current)
    expected = np.tile([np.sin(0.25), 0.0, 0.0], (10, 1))
    np.testing.assert_allclose(quaternion_error(desired, current), expected, atol=1e-14)
    np.testing.assert_allclose(quaternion_error(-desired, current), expected, atol=1e-14)
