"""Closed-loop inverse kinematics (CLIK), batched over independent problems.

A task is a function ``residual(q) -> (e, J)`` of a batch of configurations ``q`` (batch, n) giving the task error
``e`` (batch, m) and its Jacobian ``J = -de/dq`` (batch, m, n) (the Jacobian of the task *output*: for a tracking
error e = x_d - x(q) it is dx/dq). The first-order CLIK law (Siciliano et al.) is

    qdot = J^+ K e + (I - J^+ J) qdot_0,        q_{k+1} = q_k + T qdot,

with ``K`` the gain [1/s], ``T`` the integration step [s] and ``qdot_0`` a joint velocity projected into the task's
null space (a secondary objective). ``J^+`` is the pseudo-inverse with damping that switches on only near a
singularity (smallest singular value below ``singular_threshold``), so that away from singularities the null-space
projector is exact and the secondary objective does not disturb the task.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from synergrasp._validation import check_int, check_positive

Residual = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""q (batch, n) -> (error (batch, m), Jacobian of the task output (batch, m, n))."""

NullVelocity = Callable[[np.ndarray], np.ndarray]
"""q (batch, n) -> secondary joint velocity qdot_0 (batch, n) [rad/s]."""

Projection = Callable[[np.ndarray], np.ndarray]
"""q (batch, n) -> q (batch, n) after each step, e.g. clipping to joint limits."""


@dataclass(frozen=True)
class ClikSettings:
    """Gains and stopping rules of :func:`solve_clik`.

    Attributes:
        gain: K [1/s], a scalar or one value per task row (m,).
        dt: T [s], the integration step; K T = 0.5 by default (the error halves per step near the solution).
        max_iterations: most steps per problem.
        tolerance: stop a problem when its error norm is below this.
        step_tolerance: also stop when a step moves q by less than this [rad] (a least-squares fit has e != 0).
        damping: largest damping factor lambda of the damped least-squares pseudo-inverse.
        singular_threshold: damping grows as the smallest singular value falls below this.
    """

    gain: float | tuple[float, ...] = 500.0
    dt: float = 1e-3
    max_iterations: int = 500
    tolerance: float = 1e-10
    step_tolerance: float = 1e-12
    damping: float = 0.05
    singular_threshold: float = 0.02

    def __post_init__(self) -> None:
        np.vectorize(lambda g: check_positive("gain", g))(np.asarray(self.gain, dtype=np.float64))
        check_positive("dt", self.dt)
        check_int("max_iterations", self.max_iterations, minimum=0)
        check_positive("tolerance", self.tolerance, allow_zero=True)
        check_positive("step_tolerance", self.step_tolerance, allow_zero=True)
        check_positive("damping", self.damping, allow_zero=True)
        check_positive("singular_threshold", self.singular_threshold, allow_zero=True)


@dataclass(frozen=True)
class ClikResult:
    """Outcome of :func:`solve_clik` for a batch of problems.

    Attributes:
        q: (batch, n) final configurations.
        error: (batch, m) final task errors.
        error_norm: (batch,) their Euclidean norms.
        iterations: (batch,) int, steps taken per problem.
        converged: (batch,) bool, error norm below the tolerance.
    """

    q: np.ndarray
    error: np.ndarray
    error_norm: np.ndarray
    iterations: np.ndarray
    converged: np.ndarray


def damped_pseudo_inverse(
    J: np.ndarray, damping: float = 0.0, singular_threshold: float = 0.0, rank_tolerance: float = 1e-10
) -> tuple[np.ndarray, np.ndarray]:
    """Pseudo-inverses (batch, n, m) of Jacobians (batch, m, n), and the null-space projectors (batch, n, n).

    For a full-rank wide J this is the right pseudo-inverse J^T (J J^T)^-1; a tall J gets the least-squares left
    inverse. Singular values s below ``singular_threshold`` are damped as s / (s^2 + lambda^2), with
    lambda^2 = damping^2 (1 - (s_min / singular_threshold)^2) (zero away from singularities). The projector
    I - V_r V_r^T spans the exact null space (right singular vectors with s <= rank_tolerance * s_max).
    """
    U, s, Vt = np.linalg.svd(J, full_matrices=True)
    n = J.shape[-1]
    s_min = s[..., -1:]
    if singular_threshold > 0:
        ratio = np.clip(s_min / singular_threshold, 0.0, 1.0)
        lam2 = damping**2 * (1 - ratio**2)
    else:
        lam2 = np.zeros_like(s_min)
    denominator = s**2 + lam2
    inverse = np.where(denominator > 0, s / np.where(denominator > 0, denominator, 1.0), 0.0)
    k = s.shape[-1]
    V = np.swapaxes(Vt[..., :k, :], -1, -2)  # (batch, n, k)
    J_pinv = (V * inverse[..., None, :]) @ np.swapaxes(U[..., :, :k], -1, -2)
    in_range = s > rank_tolerance * np.maximum(s[..., :1], 1e-300)
    Vr = V * in_range[..., None, :]
    projector = np.eye(n) - Vr @ np.swapaxes(Vr, -1, -2)
    return J_pinv, projector


def clik_step(
    q: np.ndarray,
    error: np.ndarray,
    jacobian: np.ndarray,
    settings: ClikSettings,
    null_velocity: np.ndarray | None = None,
) -> np.ndarray:
    """One CLIK step: q + T (J^+ K e + (I - J^+ J) qdot_0), shapes as in :func:`solve_clik`."""
    J_pinv, projector = damped_pseudo_inverse(jacobian, settings.damping, settings.singular_threshold)
    gain = np.asarray(settings.gain, dtype=np.float64)
    qdot = np.einsum("bij,bj->bi", J_pinv, gain * error)
    if null_velocity is not None:
        qdot = qdot + np.einsum("bij,bj->bi", projector, null_velocity)
    return q + settings.dt * qdot


def bounded_clik_step(
    q: np.ndarray,
    error: np.ndarray,
    jacobian: np.ndarray,
    settings: ClikSettings,
    lower: np.ndarray,
    upper: np.ndarray,
    null_velocity: np.ndarray | None = None,
) -> np.ndarray:
    """:func:`clik_step` with the joint limits ``lower``, ``upper`` (n,) as constraints, the task first.

    The task: a joint its step would carry past a limit stops at it, and the task is left to the other joints, again
    until no free joint crosses a limit (the saturation in the null space of Flacco, De Luca and Khatib 2012,
    without its task scaling). Then the null-space velocity, in the null space of the joints still free: a joint it
    would carry past a limit keeps its task velocity and leaves the null space to the others. A joint at a limit
    leaves it whenever its step moves it inward; the null-space velocity never costs the task."""
    batch, n = q.shape
    gain = np.asarray(settings.gain, dtype=np.float64)

    def free_projection(free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return damped_pseudo_inverse(np.where(free[:, None, :], jacobian, 0.0), settings.damping,
                                     settings.singular_threshold)

    free = np.ones((batch, n), dtype=bool)
    stopped = np.zeros((batch, n))  # [rad/s] the velocities of the joints stopped at a limit
    for _ in range(n):
        J_pinv, projector = free_projection(free)
        task = gain * error - np.einsum("bij,bj->bi", jacobian, stopped)
        qdot = np.where(free, np.einsum("bij,bj->bi", J_pinv, task), stopped)
        step = q + settings.dt * qdot
        crossing = free & ((step < lower) | (step > upper))
        if not crossing.any():
            break
        stopped = np.where(crossing, (np.clip(step, lower, upper) - q) / settings.dt, stopped)
        free &= ~crossing
    if null_velocity is not None:
        for _ in range(n):
            secondary = np.einsum("bij,bj->bi", projector, np.where(free, null_velocity, 0.0))
            step = q + settings.dt * (qdot + secondary)
            crossing = free & ((step < lower) | (step > upper))
            if not crossing.any():
                break
            free &= ~crossing
            _, projector = free_projection(free)
        qdot = qdot + np.where(free, secondary, 0.0)
    return np.clip(q + settings.dt * qdot, lower, upper)


def solve_clik(
    residual: Residual,
    q0: np.ndarray,
    settings: ClikSettings = ClikSettings(),
    *,
    null_velocity: NullVelocity | None = None,
    project: Projection | None = None,
    bounds: tuple[np.ndarray, np.ndarray] | None = None,
) -> ClikResult:
    """Iterate the CLIK law from ``q0`` (batch, n) until each problem converges or ``max_iterations`` pass.

    A problem that has converged (error below ``tolerance``, or a step below ``step_tolerance``) stops moving while
    the others go on; there is no Python loop over the batch.

    Args:
        residual: the task, see :data:`Residual`.
        q0: (batch, n) initial configurations.
        settings: gains and stopping rules.
        null_velocity: optional secondary objective, see :data:`NullVelocity`.
        project: optional map applied after each step (joint limits clipped: the task does not know of them).
        bounds: optional joint limits (lower (n,), upper (n,)) as constraints of each step
            (:func:`bounded_clik_step`): the task and the null-space velocity are done by the joints not at a limit.
    """
    q = np.array(q0, dtype=np.float64, ndmin=2)
    batch = q.shape[0]
    active = np.ones(batch, dtype=bool)
    iterations = np.zeros(batch, dtype=np.int64)
    error, J = residual(q)
    for _ in range(settings.max_iterations):
        norm = np.linalg.norm(error, axis=-1)
        active &= norm > settings.tolerance
        if not active.any():
            break
        qdot0 = None if null_velocity is None else null_velocity(q)
        rows = np.flatnonzero(active)  # only the problems still moving pay for a step (the SVD)
        q_new = q.copy()
        null = None if qdot0 is None else qdot0[rows]
        q_new[rows] = (clik_step(q[rows], error[rows], J[rows], settings, null) if bounds is None else
                       bounded_clik_step(q[rows], error[rows], J[rows], settings, *bounds, null))
        if project is not None:
            q_new = project(q_new)
        moved = np.max(np.abs(q_new - q), axis=-1) > settings.step_tolerance
        active &= moved
        q = np.where(active[:, None], q_new, q)
        iterations += active
        error, J = residual(q)
    norm = np.linalg.norm(error, axis=-1)
    return ClikResult(q=q, error=error, error_norm=norm, iterations=iterations, converged=norm <= settings.tolerance)
