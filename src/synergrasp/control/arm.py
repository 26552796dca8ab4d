"""Arm control of paper 1, section 4: first-order CLIK on the palm pose with the right pseudo-inverse of the geometric
Jacobian and the unit-quaternion orientation error, within the arm's joint and velocity limits.

One control step (period ``dt``) from the joint reference q_k::

    e_p = p_d - p(q_k),   e_o = quaternion_error(Q_d, Q(q_k))          (methods.md, Siciliano et al.)
    qdot = J^+ [v_d + K_p e_p; omega_d + K_o e_o] + (I - J^+ J) K_n (q_rest - q_k)
    qdot <- qdot / max(1, max_i |qdot_i| / qdot_max_i)                  (velocity limits, direction kept)
    q_{k+1} = clip(q_k + dt qdot, lower + margin, upper - margin)       (joint limits)

J^+ = J^T (J J^T)^-1 for the 6 x 7 Jacobian of the redundant LWR (damped only near a singularity,
:func:`synergrasp.ik.clik.damped_pseudo_inverse`); the null-space term keeps the spare degree of freedom near a
rest posture. The loop is closed on the *reference* (the kinematic CLIK of the paper); the simulated arm follows q_k
through its joint servos.

:class:`SiteKinematics` gives the pose and Jacobian by MuJoCo's own kinematics on the robot's compiled model, a fast
one-configuration path for control loops; it agrees with the batched :mod:`synergrasp.robots.kinematics`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from synergrasp._validation import as_batch, check_positive
from synergrasp.control.trajectory import PoseReference, PoseTrajectory
from synergrasp.errors import InvalidParameterError, ModelError, NotFoundError
from synergrasp.ik.clik import damped_pseudo_inverse
from synergrasp.robots.model import RobotModel


class SiteKinematics:
    """Pose and geometric Jacobian of one site with respect to some of a robot's joints (the others held).

    The frame is the robot's root frame (its MJCF world). Holds a private ``mujoco.MjData`` workspace.

    Args:
        robot: the robot (its compiled MuJoCo model is used).
        site: the site's name (e.g. the palm site).
        joints: names of the controlled joints, in the order of ``q`` (e.g. the 7 arm joints).
        fixed: (nj,) [rad] values of every robot joint (``robot.joint_names`` order) the controlled ones start from;
            the others keep them (default: zeros).
    """

    def __init__(self, robot: RobotModel, site: str, joints: Sequence[str], fixed: object = None):
        model = robot.mj_model
        self._model = model
        self._data = mujoco.MjData(model)
        self._site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
        if self._site < 0:
            raise NotFoundError("site", site, robot.tree.site_names)
        ids = [robot.joint_index(name) for name in joints]  # NotFoundError for an unknown joint
        mj_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, robot.joint_names[i]) for i in ids]
        if any(model.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE for j in mj_ids):
            raise ModelError(f"{robot.name}: the controlled joints must be hinge joints")
        self.joint_names = tuple(joints)
        self._qpos = np.array([model.jnt_qposadr[j] for j in mj_ids])
        self._dof = np.array([model.jnt_dofadr[j] for j in mj_ids])
        if fixed is not None:
            values, _ = as_batch("fixed", fixed, (robot.nj,))
            all_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in robot.joint_names]
            self._data.qpos[[model.jnt_qposadr[j] for j in all_ids]] = values[0]
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))

    @property
    def n(self) -> int:
        """Number of controlled joints."""
        return len(self.joint_names)

    def _update(self, q: np.ndarray) -> None:
        q = np.asarray(q, dtype=np.float64)
        if q.shape != (self.n,):
            raise InvalidParameterError(f"The 'q' parameter must be an array of shape ({self.n},). "
                                        f"Got shape {q.shape} instead.")
        self._data.qpos[self._qpos] = q
        mujoco.mj_kinematics(self._model, self._data)
        mujoco.mj_comPos(self._model, self._data)

    def pose(self, q: object) -> tuple[np.ndarray, np.ndarray]:
        """``T_root_site`` at joints ``q`` (n,) [rad]: position (3,) [m] and rotation (3, 3)."""
        self._update(np.asarray(q, dtype=np.float64))
        return self._data.site_xpos[self._site].copy(), self._data.site_xmat[self._site].reshape(3, 3).copy()

    def pose_and_jacobian(self, q: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (3,) [m], rotation (3, 3) and geometric Jacobian (6, n) (rows [v; omega]) at ``q`` (n,) [rad]."""
        self._update(np.asarray(q, dtype=np.float64))
        mujoco.mj_jacSite(self._model, self._data, self._jacp, self._jacr, self._site)
        J = np.vstack([self._jacp[:, self._dof], self._jacr[:, self._dof]])
        return self._data.site_xpos[self._site].copy(), self._data.site_xmat[self._site].reshape(3, 3).copy(), J


@dataclass(frozen=True)
class JointLimits:
    """Position limits ``lower``, ``upper`` (n,) [rad] and speed limits ``max_velocity`` (n,) [rad/s]."""

    lower: np.ndarray
    upper: np.ndarray
    max_velocity: np.ndarray

    @classmethod
    def of(cls, robot: RobotModel, joints: Sequence[str]) -> JointLimits:
        """The MJCF ranges and the sidecar's ``max_velocity`` of ``joints`` (infinite speed where it has none)."""
        index = [robot.joint_index(name) for name in joints]
        speed = np.full(robot.nj, np.inf) if robot.max_velocity is None else np.asarray(robot.max_velocity)
        return cls(np.array(robot.joint_lower[index]), np.array(robot.joint_upper[index]), np.array(speed[index]))


@dataclass(frozen=True)
class ArmControlSettings:
    """Gains and limits of the CLIK arm controller.

    Attributes:
        position_gain: K_p [1/s]; orientation_gain: K_o [1/s] (methods.md: about 100 and 80 at dt = 1 ms).
        dt: CLIK step [s].
        posture_gain: K_n [1/s], null-space pull toward the rest posture.
        limit_margin: the reference stays this far inside each joint range [rad].
        damping, singular_threshold: damped least squares near singularities (see ``damped_pseudo_inverse``).
    """

    position_gain: float = 100.0
    orientation_gain: float = 80.0
    dt: float = 1e-3
    posture_gain: float = 2.0
    limit_margin: float = 0.02
    damping: float = 0.05
    singular_threshold: float = 0.02

    def __post_init__(self) -> None:
        for name in ("position_gain", "orientation_gain", "dt"):
            check_positive(name, getattr(self, name))
        for name in ("posture_gain", "limit_margin", "damping", "singular_threshold"):
            check_positive(name, getattr(self, name), allow_zero=True)


@dataclass(frozen=True)
class ArmStep:
    """One control step: the next reference ``q`` (n,) [rad], the commanded ``qdot`` (n,) [rad/s] and the pose
    error (6,) before the step ([m] position, then the quaternion error's vector part)."""

    q: np.ndarray
    qdot: np.ndarray
    error: np.ndarray


@dataclass(frozen=True)
class ArmTracking:
    """A kinematic run of the controller along a trajectory: per step k = 0..K, time (K+1,) [s], the joint
    reference q (K+1, n) [rad], its velocity qdot (K+1, n) [rad/s] (the step that leaves q_k) and the pose error
    (K+1, 6) at q_k; position_error (K+1,) [m] and orientation_error (K+1,) (norm of e_o = sin(angle / 2))."""

    time: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    error: np.ndarray

    @property
    def position_error(self) -> np.ndarray:
        return np.linalg.norm(self.error[:, :3], axis=1)

    @property
    def orientation_error(self) -> np.ndarray:
        return np.linalg.norm(self.error[:, 3:], axis=1)


def _quaternion_error(q_desired: np.ndarray, R: np.ndarray) -> np.ndarray:
    """:func:`synergrasp.spatial.quaternion_error` of one desired unit quaternion (4,) and the current
    orientation R (3, 3), by MuJoCo's quaternion routines (the one-configuration path of a control loop):
    the vector part (3,) of +-Q_d * Q(R)^-1, the sign taking the shorter way round."""
    current, inverse, product = np.empty(4), np.empty(4), np.empty(4)
    mujoco.mju_mat2Quat(current, R.ravel())
    mujoco.mju_negQuat(inverse, current)
    mujoco.mju_mulQuat(product, q_desired, inverse)
    return product[1:] if np.dot(q_desired, current) >= 0 else -product[1:]


class ArmController:
    """The CLIK arm controller (module docstring) for one site of a robot and a set of its joints.

    Args:
        kinematics: the site's kinematics over the controlled joints.
        limits: joint and speed limits of those joints.
        rest: (n,) [rad] rest posture of the null-space term.
        settings: gains (default :class:`ArmControlSettings`()).
    """

    def __init__(self, kinematics: SiteKinematics, limits: JointLimits, rest: object,
                 settings: ArmControlSettings | None = None):
        self.kinematics = kinematics
        self.limits = limits
        rest_q, _ = as_batch("rest", rest, (kinematics.n,))
        self.rest = rest_q[0]
        self.settings = settings or ArmControlSettings()
        s = self.settings
        self._gain = np.array([s.position_gain] * 3 + [s.orientation_gain] * 3)

    def step(self, q: object, reference: PoseReference, index: int = 0) -> ArmStep:
        """One CLIK step from the joint reference ``q`` (n,) [rad] toward sample ``index`` of ``reference``."""
        s = self.settings
        q = np.asarray(q, dtype=np.float64)
        p, R, J = self.kinematics.pose_and_jacobian(q)
        error = np.empty(6)
        error[:3] = reference.position[index] - p
        error[3:] = _quaternion_error(reference.quaternion[index], R)
        twist = np.empty(6)
        twist[:3], twist[3:] = reference.velocity[index], reference.angular_velocity[index]
        J_pinv, projector = damped_pseudo_inverse(J[None], s.damping, s.singular_threshold)
        qdot = J_pinv[0] @ (twist + self._gain * error) + projector[0] @ (s.posture_gain * (self.rest - q))
        ratio = np.max(np.abs(qdot) / self.limits.max_velocity)
        if ratio > 1:
            qdot = qdot / ratio
        q_next = np.clip(q + s.dt * qdot, self.limits.lower + s.limit_margin, self.limits.upper - s.limit_margin)
        return ArmStep(q_next, (q_next - q) / s.dt, error)

    def track(self, trajectory: PoseTrajectory, q0: object, settle: float = 0.0) -> ArmTracking:
        """Run the controller kinematically along ``trajectory`` from ``q0`` (n,) [rad], then ``settle`` [s] more
        at its end; no simulator (the reference's own error is what a perfect arm would show)."""
        dt = self.settings.dt
        steps = int(np.ceil((trajectory.duration + check_positive("settle", settle, allow_zero=True)) / dt - 1e-9))
        time = np.arange(steps + 1) * dt
        reference = trajectory.sample(time)
        q = np.empty((steps + 1, self.kinematics.n))
        qdot = np.zeros_like(q)
        error = np.empty((steps + 1, 6))
        q[0] = np.asarray(q0, dtype=np.float64)
        for k in range(steps + 1):
            step = self.step(q[k], reference, k)
            error[k], qdot[k] = step.error, step.qdot
            if k < steps:
                q[k + 1] = step.q
        return ArmTracking(time, q, qdot, error)
