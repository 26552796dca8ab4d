"""Grasp synthesis by likelihood ascent in the graspable space (paper 2, section IV, eqs. 3-4), batched over trials.

Step rule (a deliberate departure from the paper's ``x += 0.01 dp/dx``):

* The ascent follows the gradient of the *log*-likelihood in the space's *model coordinates* (standardized features),
  with a *normalized* step of length ``radius`` (a per-trial trust radius, at most ``AscentOptions.step``).
  The paper's fixed 0.01 times the gradient of the *likelihood* depends on the density's absolute scale: with 12-D
  features in metres and unit vectors the likelihood spans many orders of magnitude (dp/dx is ``p`` times the
  log-gradient; on the synthetic 12-D model of :mod:`.toy` the training points alone span ``ln p`` from -17 to
  +14.5, a factor 10^13 in ``p``), so no single factor moves a trial both far from the data and near it. A normalized step in
  standardized units is free of that scale, moves a bounded distance per iteration (so a trial stops close to where
  it crosses the threshold, the paper's point that final grasps stay near their start), and the log form does not
  underflow.
* Backtracking keeps the ascent monotone: a candidate that does not raise ``ln p`` is rejected and that trial's
  radius halves; an accepted one doubles it again, up to ``step``. A trial whose radius falls below
  ``min_step_ratio * step`` has stalled at a local maximum below the threshold and stops (not reached).
* The rotation stays a rotation: the step's rotation part is first projected onto the tangent space of the rotations
  (an angular velocity ``w``, so ``(do1, do2) = (w x o1, w x o2)``; without it, the part of the gradient that points
  off the constraint, toward a component's shrunken mean of unit vectors, would eat the normalized step), and after
  every step ``o1, o2`` are re-orthonormalized by Gram-Schmidt (``o3 = o1 x o2``); the candidate is evaluated
  *after* that retraction.
* The paper's fallback: while the likelihood gradient ``|dp/dx| = p |d ln p/dx|`` (model coordinates) is below
  ``min_gradient_ratio * exp(threshold)``, the hand position moves ``fallback_step`` metres straight toward the object
  centre (orientation and posture kept). One addition: a fallback move that does not raise ``ln p`` is not taken
  and ends that trial's fallback for good; the hand has then passed the graspable shell around the object, and the
  paper's rule alone would push it on into the object.
* A trial stops as soon as ``ln p >= threshold`` (reached) or after ``max_iterations`` steps. Every trial advances
  together; each iteration evaluates the mixture once, on the trials still running.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synergrasp._validation import check_int, check_positive
from synergrasp.graspable.features import POSITION_COLUMNS, orthonormal_rotation
from synergrasp.graspable.space import GraspableSpace


@dataclass(frozen=True)
class AscentOptions:
    """Settings of the likelihood ascent (see the module docstring for the rule they parametrize).

    step: largest step, in model coordinates (standard deviations with standard scaling); 0.25 is at most 2.4 cm of
        hand position or 6-8 degrees of rotation on the synthetic set (0.5 needed more iterations, by backtracking).
    max_iterations: steps after which a trial that has not reached the threshold stops.
    min_gradient_ratio: fallback while ``|dp/dx| < min_gradient_ratio * exp(threshold)``.
    fallback_step: [m] fallback move of the hand position toward the object centre per iteration; a tenth of
        the paper's 0.4 m start radius: the fallback is the coarse approach, the ascent does the fine part
        (measured on a synthetic 12-D, K = 19 model: 0.02 m takes 25 % more iterations for the same final grasps).
    min_step_ratio: a trial whose trust radius falls below ``min_step_ratio * step`` has stalled and stops.
    """

    step: float = 0.25
    max_iterations: int = 200
    min_gradient_ratio: float = 1e-3
    fallback_step: float = 0.04
    min_step_ratio: float = 1e-3

    def __post_init__(self) -> None:
        check_positive("step", self.step)
        check_int("max_iterations", self.max_iterations, minimum=0)
        check_positive("min_gradient_ratio", self.min_gradient_ratio, allow_zero=True)
        check_positive("fallback_step", self.fallback_step)
        check_positive("min_step_ratio", self.min_step_ratio)


@dataclass(frozen=True)
class SynthesisOptions:
    """How a grasp model turns start poses into grasps: each model reads its own part.

    ascent: the synergy model's likelihood ascent. projection_radius: the GMR baseline's query projection,
        a Mahalanobis radius (pose marginal, model coordinates); 0 = the nearest centre.
    """

    ascent: AscentOptions = AscentOptions()
    projection_radius: float = 0.0

    def __post_init__(self) -> None:
        check_positive("projection_radius", self.projection_radius, allow_zero=True)


@dataclass(frozen=True, eq=False)
class SynthesisResult:
    """Final grasps of a batch of synthesis trials (all in the object frame).

    position: (trials, 3) [m] hand root body origin; rotation: (trials, 3, 3) ``R_object_hand``.
    joints: (trials, nj) [rad] finger joints (inverse PCA of the synergies, or GMR for the baseline).
    synergies: (trials, ns) [rad] synergy coefficients, or None for the joint-space baseline.
    log_likelihood: (trials,) natural-log likelihood of the final features in model coordinates.
    reached: (trials,) bool, ``log_likelihood >= threshold``.
    iterations: (trials,) int, steps taken (the baseline: 1, its projection and regression).
    fallback_iterations: (trials,) int, how many of those were the move-toward-the-centre fallback.
    init_position: (trials, 3) [m], init_rotation: (trials, 3, 3) the start poses.
    features: (trials, D) final features x (unscaled), columns named by ``feature_names``.
    path: (trials, T + 1, D) features after each iteration (start first; a finished trial repeats its final row),
    or None when not requested.
    """

    position: np.ndarray
    rotation: np.ndarray
    joints: np.ndarray
    synergies: np.ndarray | None
    log_likelihood: np.ndarray
    reached: np.ndarray
    iterations: np.ndarray
    fallback_iterations: np.ndarray
    init_position: np.ndarray
    init_rotation: np.ndarray
    features: np.ndarray
    feature_names: tuple[str, ...]
    path: np.ndarray | None = None

    @property
    def trials(self) -> int:
        """Number of trials."""
        return len(self.position)

    @property
    def path_position(self) -> np.ndarray | None:
        """(trials, T + 1, 3) [m] hand positions along each trial's path, or None."""
        return None if self.path is None else self.path[:, :, POSITION_COLUMNS]


@dataclass(frozen=True, eq=False)
class AscentTrace:
    """Raw outcome of :func:`ascend_likelihood` (features unscaled; see :class:`SynthesisResult`)."""

    features: np.ndarray
    log_likelihood: np.ndarray
    reached: np.ndarray
    iterations: np.ndarray
    fallback_iterations: np.ndarray
    path: np.ndarray | None


def ascend_likelihood(
    space: GraspableSpace,
    x_start: np.ndarray,
    center: np.ndarray,
    options: AscentOptions = AscentOptions(),
    record_path: bool = False,
) -> AscentTrace:
    """Batched likelihood ascent from features ``x_start`` (trials, D) of layout (o1, o2, h, posture).

    center: (3,) [m] the object centre the fallback moves toward. Returns the final features and per-trial
    counters; with ``record_path`` also every iteration's features.

    The loop keeps compact arrays of the trials still running (``index`` maps them to their rows) and writes a
    trial's state out only when it stops, so an iteration costs the same few dozen NumPy calls for 1 or 10,000 trials.
    """
    density = space.density_
    offset, scale = space.feature_offset_, space.feature_scale_
    threshold = space.threshold_
    if options.min_gradient_ratio > 0:
        fallback_log_gradient = threshold + np.log(options.min_gradient_ratio)
    else:
        fallback_log_gradient = -np.inf
    min_radius = options.min_step_ratio * options.step
    n_trials = len(x_start)

    x, rotation = _orthonormalized(np.array(x_start, dtype=np.float64))
    log_p, gradient = density.log_likelihood_and_gradient((x - offset) / scale)
    out_x, out_log_p = x.copy(), log_p.copy()
    out_iterations = np.zeros(n_trials, dtype=np.int64)
    out_fallbacks = np.zeros(n_trials, dtype=np.int64)
    path = [out_x.copy()] if record_path else None

    running = log_p < threshold
    index = np.flatnonzero(running)
    x, rotation, log_p, gradient = x[running], rotation[running], log_p[running], gradient[running]
    radius = np.full(len(index), options.step)
    iterations = np.zeros(len(index), dtype=np.int64)
    fallbacks = np.zeros(len(index), dtype=np.int64)
    may_fall_back = np.ones(len(index), dtype=bool)

    for _ in range(options.max_iterations):
        if index.size == 0:
            break
        direction = _tangent_direction(rotation, gradient * scale)
        direction_model = direction / scale
        model_norm = np.maximum(np.sqrt((direction_model * direction_model).sum(axis=1)), 1e-300)
        candidate = x + (radius / model_norm)[:, None] * direction

        fallback = np.zeros(len(index), dtype=bool)
        if may_fall_back.any():
            to_centre = center - x[:, POSITION_COLUMNS]
            centre_distance = np.sqrt((to_centre * to_centre).sum(axis=1))
            fallback = may_fall_back & (log_p + np.log(model_norm) < fallback_log_gradient) & (centre_distance > 0.0)
            if fallback.any():
                move = np.minimum(options.fallback_step, centre_distance[fallback]) / centre_distance[fallback]
                candidate[fallback] = x[fallback]
                candidate[fallback, POSITION_COLUMNS] += move[:, None] * to_centre[fallback]
        candidate, rotation_candidate = _orthonormalized(candidate)
        log_candidate, gradient_candidate = density.log_likelihood_and_gradient((candidate - offset) / scale)

        accept = log_candidate > log_p
        x = np.where(accept[:, None], candidate, x)
        rotation = np.where(accept[:, None, None], rotation_candidate, rotation)
        log_p = np.where(accept, log_candidate, log_p)
        gradient = np.where(accept[:, None], gradient_candidate, gradient)
        # A fallback move that no longer raises ln p has passed the graspable shell: end that trial's fallback.
        may_fall_back &= accept | ~fallback
        radius = np.where(fallback, radius, np.where(accept, np.minimum(2.0 * radius, options.step), 0.5 * radius))
        iterations += 1
        fallbacks += fallback

        stopped = (log_p >= threshold) | (radius < min_radius)
        if stopped.any():
            rows = index[stopped]
            out_x[rows], out_log_p[rows] = x[stopped], log_p[stopped]
            out_iterations[rows], out_fallbacks[rows] = iterations[stopped], fallbacks[stopped]
            keep = ~stopped
            index, x, rotation, log_p, gradient = index[keep], x[keep], rotation[keep], log_p[keep], gradient[keep]
            radius, iterations, fallbacks = radius[keep], iterations[keep], fallbacks[keep]
            may_fall_back = may_fall_back[keep]
        if record_path:
            current = out_x.copy()
            current[index] = x
            path.append(current)

    out_x[index], out_log_p[index] = x, log_p
    out_iterations[index], out_fallbacks[index] = iterations, fallbacks
    return AscentTrace(
        features=out_x,
        log_likelihood=out_log_p,
        reached=out_log_p >= threshold,
        iterations=out_iterations,
        fallback_iterations=out_fallbacks,
        path=None if path is None else np.stack(path, axis=1),
    )


def _tangent_direction(rotation: np.ndarray, displacement: np.ndarray) -> np.ndarray:
    """``displacement`` (batch, D) with its rotation part projected onto the tangent space of the rotations.

    ``rotation`` (batch, 3, 3) has columns (o1, o2, o3). The rotation part ``(d1, d2)`` becomes
    ``(w x o1, w x o2)`` for the angular velocity ``w`` that fits it best in least squares; in the hand frame
    ``w = (d2.o3, -d1.o3, (d1.o2 - d2.o1) / 2)``, so ``w x o1 = (d1.o3) o3 + c o2`` and ``w x o2 = (d2.o3) o3 - c o1``
    with ``c = (d1.o2 - d2.o1) / 2``. With one shared scale on the six rotation columns this projection is the
    steepest ascent direction on the constraint manifold.
    """
    n = len(displacement)
    # coefficients[i, j] = d_i . o_j; keep the o3 column and the skew part of the (o1, o2) block.
    coefficients = displacement[:, :6].reshape(n, 2, 3) @ rotation
    block = coefficients[:, :, :2]
    coefficients[:, :, :2] = 0.5 * (block - block.transpose(0, 2, 1))
    projected = displacement.copy()
    projected[:, :6] = (coefficients @ rotation.transpose(0, 2, 1)).reshape(n, 6)
    return projected


def _orthonormalized(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Features x (batch, D) with o1, o2 replaced by their Gram-Schmidt orthonormalization, and the rotations."""
    rotation = orthonormal_rotation(x[:, 0:3], x[:, 3:6])
    x[:, 0:6] = rotation[:, :, :2].transpose(0, 2, 1).reshape(len(x), 6)
    return x, rotation
