"""The feature layout of the graspable space: ``x = (o1, o2, h, extra)``.

``o1`` and ``o2`` are the first two columns of ``R_object_hand`` (the hand root body's orientation in the object
frame), ``h`` the position of that body in the object frame [m], and ``extra`` the finger posture: synergy
coefficients ``s`` [rad] for paper 2's method, joint angles ``q`` [rad] for the GMM + GMR baseline.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from synergrasp._validation import as_batch
from synergrasp.errors import InvalidParameterError

POSE_FEATURE_NAMES = ("o1_x", "o1_y", "o1_z", "o2_x", "o2_y", "o2_z", "h_x", "h_y", "h_z")
N_POSE_FEATURES = len(POSE_FEATURE_NAMES)
POSITION_COLUMNS = slice(6, 9)
POSTURE_COLUMNS = slice(9, None)
# Columns sharing one scale in model coordinates: the rotation block keeps the unit-vector geometry (so a Euclidean
# tangent projection is the steepest direction in model coordinates) and the position block keeps metres isotropic.
SCALE_GROUPS = (tuple(range(0, 6)), tuple(range(6, 9)))


def synergy_feature_names(n_synergies: int) -> tuple[str, ...]:
    """Names of the columns of ``x = (o1, o2, h, s)``: the pose names, then ``s_1 .. s_n``."""
    return POSE_FEATURE_NAMES + tuple(f"s_{i + 1}" for i in range(n_synergies))


def joint_feature_names(joint_names: Sequence[str]) -> tuple[str, ...]:
    """Names of the columns of ``x = (o1, o2, h, q)``: the pose names, then ``q_<joint name>``."""
    return POSE_FEATURE_NAMES + tuple(f"q_{name}" for name in joint_names)


def pose_features(position: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """The pose part ``(o1, o2, h)`` (batch, 9) of hand poses.

    position: (batch, 3) [m], the hand root body's origin in the object frame.
    rotation: (batch, 3, 3) [-], ``R_object_hand`` (columns = the body's axes in the object frame).
    """
    positions, _ = as_batch("position", position, (3,))
    rotations, _ = as_batch("rotation", rotation, (3, 3))
    if len(positions) != len(rotations):
        raise InvalidParameterError(
            f"The 'rotation' parameter must have as many rows as 'position' ({len(positions)}). "
            f"Got {len(rotations)} instead."
        )
    return np.concatenate([rotations[:, :, 0], rotations[:, :, 1], positions], axis=1)


def orthonormal_rotation(o1: np.ndarray, o2: np.ndarray) -> np.ndarray:
    """Rotations (batch, 3, 3) from approximate first two columns (batch, 3) by Gram-Schmidt; ``o3 = o1 x o2``.

    ``o1`` keeps its direction; ``o2`` loses its component along ``o1``. The result is orthonormal with det +1.
    """
    e1 = o1 / np.sqrt((o1 * o1).sum(axis=1, keepdims=True))
    e2 = o2 - (e1 * o2).sum(axis=1, keepdims=True) * e1
    e2 /= np.sqrt((e2 * e2).sum(axis=1, keepdims=True))
    # o3 = e1 x e2 as one product with the Levi-Civita symbol (cheaper than numpy.cross for small batches).
    e3 = (e1[:, :, None] * e2[:, None, :]).reshape(len(e1), 9) @ _LEVI_CIVITA
    return np.concatenate([e1, e2, e3], axis=1).reshape(len(e1), 3, 3).transpose(0, 2, 1)


def _levi_civita() -> np.ndarray:
    """(9, 3) epsilon_ijk arranged so that ``(a_j b_k).reshape(9) @ eps = a x b``."""
    symbol = np.zeros((3, 3, 3))
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        symbol[i, j, k], symbol[i, k, j] = 1.0, -1.0
    return symbol.transpose(1, 2, 0).reshape(9, 3)


_LEVI_CIVITA = _levi_civita()


def split_features(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rotation (batch, 3, 3) (re-orthonormalized), position (batch, 3) [m] and posture (batch, n) of features x."""
    rotation = orthonormal_rotation(x[:, 0:3], x[:, 3:6])
    return rotation, x[:, POSITION_COLUMNS], x[:, POSTURE_COLUMNS]
