"""Synergy-space hand control with per-motor force thresholds (paper 1, section 4, after its ref. [1]).

The exact law of ref. [1] is not public (methods.md); this is the reading implemented here. The motor reference m
(nu,) [rad] starts at the open hand and moves toward the closing target m_c = mu + S^T sigma_c, the synergy-space
point a little beyond the networks' target sigma_d (``overshoot`` of the way from the open hand's synergy
coordinates sigma_o to sigma_d, so a finger the plan left short of the object still reaches it)::

    mdot* = K (m_c - m)                       the motion toward the target; its synergy velocity is S mdot*
    motor i stops for good once |tau_i| >= tau_threshold_i on ``stop_checks`` consecutive steps
    mdot_i = 0 for stopped motors;  the free motors F take mdot*_F + S_F^+ (S mdot* - S_F mdot*_F)
                                      (re-projection: the synergy velocity the stopped motors no longer give is
                                      redistributed over the free ones, least squares, damped S_F^+)
    mdot <- mdot min(1, max_speed / max_i |mdot_i|)   (speed limit, direction kept)
    m <- clip(m + dt mdot, lower, upper)

S (ns, nu) holds the synergies as rows (orthonormal), mu (nu,) the mean posture, tau (nu,) the motors' efforts
(on the real SVH the motor currents; in simulation the actuator forces). With no stopped motor the motion is
straight toward m_c in motor space, which is synergy-space motion once the open hand's part off the synergy subspace
has decayed. Every motor whose threshold it passes stops; its reference then moves once ``grip_margin`` past its stop
position in its closing direction and stays: the servo holds its threshold effort plus the margin's worth on the
object (the motors of a real SVH stopped at a low current threshold give a grip too weak for a 2 s hold).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synergrasp._validation import as_batch, check_int, check_positive
from synergrasp.errors import InvalidParameterError


@dataclass(frozen=True)
class HandControlSettings:
    """Gains of the synergy-space hand controller.

    Attributes:
        gain: K [1/s] of the motion toward the closing target.
        overshoot: how far the closing target lies beyond the networks' target, as a fraction of the synergy-space
            distance from the open hand to that target (0: exactly the target).
        stop_checks: consecutive steps above the threshold before a motor stops.
        reprojection: redistribute the stopped motors' share of the synergy velocity over the free motors.
        reprojection_damping: damping of the pseudo-inverse S_F^+ (keeps a nearly rank-deficient S_F tame).
        max_speed: the motor velocity is scaled down (direction kept) so no motor exceeds this [rad/s]: the
            fingers meet the object slowly, and a servo's lag in free motion stays far below its threshold.
        grip_margin: when a motor stops, its reference jumps this far [rad] past its stop position in its closing
            direction (within its limits) and stays there: the servo then presses with about its threshold effort
            plus its stiffness times the margin, a grip that holds the object instead of merely touching it.
    """

    gain: float = 3.0
    max_speed: float = 0.8
    overshoot: float = 0.2
    stop_checks: int = 3
    reprojection: bool = True
    reprojection_damping: float = 0.3
    grip_margin: float = 0.15

    def __post_init__(self) -> None:
        check_positive("gain", self.gain)
        check_positive("max_speed", self.max_speed)
        check_positive("overshoot", self.overshoot, allow_zero=True)
        check_int("stop_checks", self.stop_checks, minimum=1)
        check_positive("reprojection_damping", self.reprojection_damping, allow_zero=True)
        check_positive("grip_margin", self.grip_margin, allow_zero=True)


@dataclass(frozen=True)
class HandState:
    """The controller's state: ``motors`` (nu,) [rad] reference, ``stopped`` (nu,) bool, ``over`` (nu,) int,
    consecutive steps each motor's effort has been above its threshold."""

    motors: np.ndarray
    stopped: np.ndarray
    over: np.ndarray


class SynergyHandController:
    """The controller of the module docstring for one grasp.

    Args:
        mean: (nu,) [rad] synergy mean posture mu; components: (ns, nu) synergies S (orthonormal rows).
        lower, upper: (nu,) [rad] motor limits.
        thresholds: (nu,) effort thresholds [N m] (np.inf: never stop).
        target: (ns,) the networks' synergy coefficients sigma_d.
        open_motors: (nu,) [rad] the open hand the closing starts from.
        settings: gains (default :class:`HandControlSettings`()).
    """

    def __init__(self, mean: object, components: object, lower: object, upper: object, thresholds: object,
                 target: object, open_motors: object, settings: HandControlSettings | None = None):
        S, _ = as_batch("components", components, np.shape(components)[-1:])
        nu = S.shape[1]
        self.components = S
        self.mean = _vector("mean", mean, nu)
        self.lower, self.upper = _vector("lower", lower, nu), _vector("upper", upper, nu)
        self.thresholds = np.asarray(thresholds, dtype=np.float64)
        if self.thresholds.shape != (nu,) or np.any(np.isnan(self.thresholds)) or np.any(self.thresholds <= 0):
            raise InvalidParameterError(f"The 'thresholds' parameter must be {nu} positive efforts. "
                                        f"Got {thresholds!r} instead.")
        target = _vector("target", target, S.shape[0])
        self.open_motors = np.clip(_vector("open_motors", open_motors, nu), self.lower, self.upper)
        self.settings = settings or HandControlSettings()
        open_sigma = S @ (self.open_motors - self.mean)
        self.target = target
        self.closing_sigma = target + self.settings.overshoot * (target - open_sigma)
        self.closing_motors = np.clip(self.mean + self.closing_sigma @ S, self.lower, self.upper)
        self.closing_direction = np.sign(self.closing_motors - self.open_motors)
        """(nu,) +1, -1 or 0: the way each motor moves from the open hand to its closing target."""

    def start(self, held: object = None) -> HandState:
        """The state at the open hand, no motor stopped but those of ``held`` ((nu,) bool, default none): posture
        motors that keep their start value through the closing (their share of the synergy motion re-projected)."""
        nu = len(self.mean)
        stopped = np.zeros(nu, dtype=bool) if held is None else _vector("held", held, nu).astype(bool)
        return HandState(self.open_motors.copy(), stopped, np.zeros(nu, dtype=np.int64))

    def velocity(self, state: HandState) -> np.ndarray:
        """Motor velocity (nu,) [rad/s] of the law at ``state`` (stopped motors 0, re-projection applied)."""
        s = self.settings
        desired = s.gain * (self.closing_motors - state.motors)
        free = ~state.stopped
        velocity = np.where(free, desired, 0.0)
        if s.reprojection and state.stopped.any() and free.any():
            S_free = self.components[:, free]
            missing = self.components @ desired - S_free @ desired[free]
            gram = S_free @ S_free.T + s.reprojection_damping**2 * np.eye(len(S_free))
            velocity[free] += S_free.T @ np.linalg.solve(gram, missing)
        fastest = np.max(np.abs(velocity))
        return velocity * min(1.0, s.max_speed / fastest) if fastest > 0 else velocity

    def step(self, state: HandState, efforts: object, dt: float) -> HandState:
        """Advance by ``dt`` [s] given the motors' measured ``efforts`` (nu,) [N m] (signed; |tau| is compared)."""
        efforts = _vector("efforts", efforts, len(self.mean))
        over = np.where(np.abs(efforts) >= self.thresholds, state.over + 1, 0)
        stopped = state.stopped | (over >= self.settings.stop_checks)
        current = HandState(state.motors, stopped, over)
        motors = np.clip(state.motors + check_positive("dt", dt) * self.velocity(current), self.lower, self.upper)
        gripped = np.clip(state.motors + self.settings.grip_margin * self.closing_direction, self.lower, self.upper)
        newly = stopped & ~state.stopped
        return HandState(np.where(newly, gripped, np.where(stopped, state.motors, motors)), stopped, over)

    def done(self, state: HandState, tolerance: float = 1e-3) -> bool:
        """Every motor stopped or within ``tolerance`` [rad] of its closing target."""
        return bool(np.all(state.stopped | (np.abs(self.closing_motors - state.motors) <= tolerance)))


def _vector(name: str, value: object, n: int) -> np.ndarray:
    array, single = as_batch(name, value, (n,))
    if not single:
        raise InvalidParameterError(f"The {name!r} parameter must be an array of shape ({n},). "
                                    f"Got shape {np.shape(value)} instead.")
    return array[0]
