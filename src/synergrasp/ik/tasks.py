"""CLIK tasks on a :class:`~synergrasp.robots.RobotModel`: site positions and site orientations, through a linear
map from the CLIK variables to the model's joints.

The variables ``z`` (batch, k) give the joints as ``q = offset + z @ matrix.T``:

- a hand's motors: ``matrix`` = the coupling (nj, na), ``offset`` = the coupling offset;
- a hand's synergies: ``matrix`` = coupling @ S (S the (na, ns) synergy directions), ``offset`` = the mean posture's
  joints, so that the Jacobian with respect to the synergy coefficients is J S;
- a sub-chain of an arm: ``matrix`` selects the moving joints, ``offset`` holds the fixed ones.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from synergrasp.ik.clik import Residual
from synergrasp.robots import RobotModel, site_poses_and_jacobians
from synergrasp.spatial import matrix_to_quat, quaternion_error


@dataclass(frozen=True)
class JointMap:
    """Joints ``q = offset + z @ matrix.T`` from CLIK variables ``z``.

    Attributes:
        matrix: (nj, k) joints per unit of each variable.
        offset: (nj,) or (batch, nj) joints at z = 0 [rad].
    """

    matrix: np.ndarray
    offset: np.ndarray

    def joints(self, z: np.ndarray) -> np.ndarray:
        """Joints (batch, nj) [rad] of variables z (batch, k)."""
        return self.offset + z @ self.matrix.T

    @classmethod
    def actuated(cls, model: RobotModel) -> JointMap:
        """The hand's actuated coordinates (motors, in ``model.actuated_names`` order) as variables."""
        return cls(np.asarray(model.coupling), np.asarray(model.coupling_offset))

    @classmethod
    def subset(cls, model: RobotModel, moving: Sequence[int], fixed: np.ndarray) -> JointMap:
        """Joints ``moving`` (indices into the model's joints) as variables; the others keep ``fixed`` (batch, nj)."""
        moving = np.asarray(moving, dtype=np.int64)
        matrix = np.zeros((model.nj, len(moving)))
        matrix[moving, np.arange(len(moving))] = 1.0
        offset = np.array(fixed, dtype=np.float64)
        offset[..., moving] = 0.0
        return cls(matrix, offset)


def positions_residual(model: RobotModel, joint_map: JointMap, sites: Sequence[str], targets: np.ndarray) -> Residual:
    """Task: sites at ``targets`` (batch, nsite, 3) [m] in the root frame; e (batch, 3 nsite)."""
    sites = tuple(sites)
    targets = np.asarray(targets, dtype=np.float64)

    def residual(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = joint_map.joints(z)
        poses, jacobians = site_poses_and_jacobians(model, q, sites)
        position = poses.position
        J = jacobians[:, :, :3] @ joint_map.matrix
        error = (targets - position).reshape(len(z), -1)
        return error, J.reshape(len(z), -1, J.shape[-1])

    return residual


def pose_residual(
    model: RobotModel,
    joint_map: JointMap,
    site: str,
    *,
    target_position: np.ndarray | None = None,
    target_quaternion: np.ndarray | None = None,
) -> Residual:
    """Task: ``site`` at ``target_position`` (batch, 3) [m] and/or ``target_quaternion`` (batch, 4) in the root frame.

    The error stacks the position error (3) then the quaternion orientation error e_o (3), for those given.
    """
    position_d = None if target_position is None else np.asarray(target_position, dtype=np.float64)
    quat_d = None if target_quaternion is None else np.asarray(target_quaternion, dtype=np.float64)

    def residual(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = joint_map.joints(z)
        pose, jacobians = site_poses_and_jacobians(model, q, [site])
        J = jacobians[:, 0] @ joint_map.matrix
        errors, rows = [], []
        if position_d is not None:
            errors.append(position_d - pose.position[:, 0])
            rows.append(J[:, :3])
        if quat_d is not None:
            errors.append(quaternion_error(quat_d, matrix_to_quat(pose.rotation[:, 0])))
            rows.append(J[:, 3:])
        return np.concatenate(errors, axis=-1), np.concatenate(rows, axis=-2)

    return residual
