"""Rigid-transform helpers for object poses (quaternions scalar-first, MuJoCo's order)."""

from __future__ import annotations

import numpy as np

from synergrasp._validation import as_batch
from synergrasp.errors import InvalidParameterError
from synergrasp.spatial import quat_to_matrix

IDENTITY_QUAT = (1.0, 0.0, 0.0, 0.0)
ORIGIN = (0.0, 0.0, 0.0)


def check_pose(position: object, quat: object) -> tuple[tuple[float, float, float], tuple[float, ...]]:
    """Return ``(position, quat)`` as tuples after validation; the quaternion is normalized.

    ``position`` (3,) [m]; ``quat`` (4,) scalar-first (w, x, y, z), any non-zero norm.
    """
    p, single_p = as_batch("position", position, (3,))
    q, single_q = as_batch("quat", quat, (4,))
    if not (single_p and single_q):
        raise InvalidParameterError(
            f"The 'position' and 'quat' parameters must be single (3,) and (4,) arrays. "
            f"Got shapes {np.shape(position)} and {np.shape(quat)} instead."
        )
    norm = float(np.linalg.norm(q[0]))
    if norm < 1e-12:
        raise InvalidParameterError("The 'quat' parameter must be a non-zero quaternion. Got (0, 0, 0, 0) instead.")
    q = q[0] / norm
    if q[0] < 0:  # one canonical sign per rotation keeps equal poses equal
        q = -q
    return tuple(float(v) for v in p[0]), tuple(float(v) for v in q)


def homogeneous(position: tuple[float, ...], quat: tuple[float, ...]) -> np.ndarray:
    """The (4, 4) homogeneous transform of a pose."""
    transform = np.eye(4)
    transform[:3, :3] = quat_to_matrix(quat)
    transform[:3, 3] = position
    return transform
