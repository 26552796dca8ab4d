"""Batched unit quaternions (scalar first, ``(w, x, y, z)``) and rotation matrices, and the CLIK orientation error.

Every function takes arrays with any leading batch shape: quaternions ``(..., 4)``, matrices ``(..., 3, 3)``
(columns = the rotated frame's axes in the reference frame).
"""

from __future__ import annotations

import numpy as np


def skew(v: np.ndarray) -> np.ndarray:
    """Skew-symmetric matrices S(v) (..., 3, 3) of vectors v (..., 3), so that S(v) @ u = v x u."""
    v = np.asarray(v, dtype=np.float64)
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) with a non-negative scalar part (the canonical one of the pair +-q)."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def quat_mean(q: np.ndarray) -> np.ndarray:
    """Mean orientation (4,) (w >= 0) of unit quaternions (N, 4): the eigenvector of sum_i q_i q_i^T with the largest
    eigenvalue (Markley et al., 2007). It minimizes the summed squared chordal distance of the rotation matrices and
    ignores each row's sign, so q and -q count as the same rotation."""
    q = np.asarray(q, dtype=np.float64).reshape(-1, 4)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    _, vectors = np.linalg.eigh(q.T @ q)
    return quat_normalize(vectors[:, -1])


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of quaternions (..., 4) (w, x, y, z); q and -q give the same matrix."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def matrix_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) (w >= 0) of rotation matrices (..., 3, 3) (Shepperd's method, stable everywhere)."""
    R = np.asarray(R, dtype=np.float64)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    # 4 q_i^2 for i = w, x, y, z; take the largest as pivot
    squares = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22], axis=-1)
    pivot = np.argmax(squares, axis=-1)
    d21, d02, d10 = R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]
    s21, s02, s10 = R[..., 2, 1] + R[..., 1, 2], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 0] + R[..., 0, 1]
    candidates = np.stack(
        [
            np.stack([squares[..., 0], d21, d02, d10], axis=-1),
            np.stack([d21, squares[..., 1], s10, s02], axis=-1),
            np.stack([d02, s10, squares[..., 2], s21], axis=-1),
            np.stack([d10, s02, s21, squares[..., 3]], axis=-1),
        ],
        axis=-2,
    )
    q = np.take_along_axis(candidates, pivot[..., None, None], axis=-2)[..., 0, :]
    return quat_normalize(q)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products a * b (..., 4), so that R(a * b) = R(a) @ R(b)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    wa, va = a[..., :1], a[..., 1:]
    wb, vb = b[..., :1], b[..., 1:]
    w = wa * wb - np.sum(va * vb, axis=-1, keepdims=True)
    v = wa * vb + wb * va + np.cross(va, vb)
    return np.concatenate([w, v], axis=-1)


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugates (..., 4): the inverse rotation of a unit quaternion."""
    q = np.asarray(q, dtype=np.float64)
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


def quaternion_error(q_desired: np.ndarray, q_current: np.ndarray) -> np.ndarray:
    """The CLIK orientation error e_o (..., 3) between unit quaternions (..., 4), both in the same reference frame.

    e_o = eta_e eps_d - eta_d eps_e - S(eps_d) eps_e (Siciliano et al.), the vector part of Q_d * Q_e^-1; it is
    zero exactly when the two orientations agree. Q_d's sign is flipped where eta_e eta_d + eps_e . eps_d < 0, so
    q and -q (one rotation) give the same error and the error always points along the shorter way round.
    """
    qd = np.asarray(q_desired, dtype=np.float64)
    qe = np.asarray(q_current, dtype=np.float64)
    flip = np.sum(qd * qe, axis=-1, keepdims=True) < 0
    qd = np.where(flip, -qd, qd)
    eta_d, eps_d = qd[..., :1], qd[..., 1:]
    eta_e, eps_e = qe[..., :1], qe[..., 1:]
    return eta_e * eps_d - eta_d * eps_e - np.cross(eps_d, eps_e)


def rotation_angle(R_a: np.ndarray, R_b: np.ndarray) -> np.ndarray:
    """Angle (...,) [rad] of the rotation between orientations R_a and R_b (..., 3, 3), in [0, pi]."""
    relative = np.swapaxes(R_a, -1, -2) @ R_b
    cosine = (np.trace(relative, axis1=-2, axis2=-1) - 1) / 2
    return np.arccos(np.clip(cosine, -1.0, 1.0))


def rotation_about_z(angle: float) -> np.ndarray:
    """R_z(angle) (3, 3) [angle in rad]."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def axis_angle_matrix(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about unit axes (..., 3) by angles (...) [rad] (Rodrigues)."""
    axis = np.asarray(axis, dtype=np.float64)
    angle = np.asarray(angle, dtype=np.float64)[..., None, None]
    K = skew(axis)
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * (K @ K)


def matrix_log(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) [rad] (axis times angle, angle in [0, pi]) of rotation matrices (..., 3, 3)."""
    q = matrix_to_quat(R)
    w, v = q[..., 0], q[..., 1:]
    norm = np.linalg.norm(v, axis=-1)
    angle = 2 * np.arctan2(norm, w)
    scale = np.where(norm > 1e-12, angle / np.maximum(norm, 1e-300), 2.0)
    return v * scale[..., None]


def matrix_exp(omega: np.ndarray) -> np.ndarray:
    """Rotation matrices exp([omega]x) (..., 3, 3) of rotation vectors omega (..., 3) [rad] (Rodrigues, with the
    series of sin(t)/t and (1 - cos t)/t^2 below 1e-8 rad): the inverse of :func:`matrix_log`."""
    omega = np.asarray(omega, dtype=np.float64)
    angle = np.linalg.norm(omega, axis=-1)
    small = angle < 1e-8
    safe = np.where(small, 1.0, angle)
    K = skew(omega)
    a = np.where(small, 1.0 - angle**2 / 6.0, np.sin(angle) / safe)[..., None, None]
    b = np.where(small, 0.5 - angle**2 / 24.0, (1.0 - np.cos(angle)) / safe**2)[..., None, None]
    return np.eye(3) + a * K + b * (K @ K)


def axis_angle_quat(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) of turns by angles (...) [rad] about unit axes (..., 3)."""
    axis = np.asarray(axis, dtype=np.float64)
    half = np.asarray(angle, dtype=np.float64)[..., None] / 2
    return np.concatenate([np.cos(half), np.sin(half) * axis], axis=-1)
