"""Batched projected Levenberg-Marquardt over all trials at once.

Every iteration builds the (batch, n, n) normal equations ``(J^T J + lambda (diag(J^T J) + delta I)) x = -J^T r`` of
the still-active trials and solves them in one ``np.linalg.solve`` call; each trial then accepts its step if its cost
went down (``lambda *= LAMBDA_DOWN``) or rejects it (``lambda *= LAMBDA_UP``). A trial stops when its cost falls below
``cost_tolerance`` or its damping exceeds ``LAMBDA_MAX`` (no step helps any more); stopped trials leave the batch.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from synergrasp.generate.problem import (
    GraspProblem,
    Linearization,
    initial_witness,
    linearize,
    linearize_distances,
    retract,
)

LAMBDA_START = 1e-2
LAMBDA_DOWN = 0.3
LAMBDA_UP = 5.0
LAMBDA_MAX = 1e6
MAX_MOTION = 3e-3
"""[m] the most any hand point may move in one step."""
DAMPING_FLOOR = 1e-6  # delta: keeps the damping positive for variables no residual sees
DEFAULT_ITERATIONS = 30
PENETRATION_SCHEDULE = (1.0, 10.0, 100.0)
"""Penalty continuation: the non-penetration weight is multiplied by these factors in equal thirds of the run."""
DEFAULT_COST_TOLERANCE = 1e-9  # [m^2]: about 0.03 mm of residual


@dataclass(frozen=True, eq=False)
class Solution:
    """Where each trial ended.

    Attributes:
        position: (batch, 3) [m], rotation: (batch, 3, 3), actuated: (batch, na) [rad].
        cost: (batch,) final cost (half the squared weighted residual norm, last stage weights).
        iterations: (batch,) int iterations each trial ran.
    """

    position: np.ndarray
    rotation: np.ndarray
    actuated: np.ndarray
    cost: np.ndarray
    iterations: np.ndarray


def _put(target: Linearization, index: np.ndarray, source: Linearization, mask: np.ndarray) -> None:
    rows = index[mask]
    target.residual[rows] = source.residual[mask]
    target.jacobian[rows] = source.jacobian[mask]
    target.witness[rows] = source.witness[mask]
    target.penetration_sd[rows] = source.penetration_sd[mask]


def _step(lin: Linearization, active: np.ndarray, lam: np.ndarray, motion_scale: np.ndarray) -> np.ndarray:
    """(k, n) damped Gauss-Newton steps of the ``active`` trials, shortened so that no hand point moves more than
    ``MAX_MOTION`` (the witness points follow the geometry continuously and no link jumps through a thin part)."""
    J = lin.jacobian[active]
    A = np.swapaxes(J, 1, 2) @ J
    g = (lin.residual[active][:, None, :] @ J)[:, 0]
    diagonal = np.einsum("bii->bi", A)
    damping = lam[active, None] * (diagonal + DAMPING_FLOOR)
    A[:, np.arange(A.shape[1]), np.arange(A.shape[1])] += damping
    step = -np.linalg.solve(A, g[..., None])[..., 0]
    motion = np.abs(step) @ motion_scale
    return step * np.minimum(1.0, MAX_MOTION / np.maximum(motion, 1e-300))[:, None]


def solve(
    problem: GraspProblem,
    position: np.ndarray,
    rotation: np.ndarray,
    actuated: np.ndarray,
    *,
    iterations: int = DEFAULT_ITERATIONS,
    cost_tolerance: float = DEFAULT_COST_TOLERANCE,
    witness: np.ndarray | None = None,
    contacting: np.ndarray | None = None,
    on_iteration: Callable[[int, int], None] | None = None,
) -> Solution:
    """Run the batched projected Levenberg-Marquardt from the start configurations.

    Args:
        position: (batch, 3) [m], rotation (batch, 3, 3), actuated (batch, na) [rad]: the starts.
        iterations: the most iterations any trial runs.
        cost_tolerance: a trial whose cost is below this is done.
        witness: (batch, G, 3) [m] the geoms' witness points in their frames (default: from surface samples).
        contacting: (batch, G) bool geoms pulled onto the surface (default: :meth:`GraspProblem.contact_set` at the
            start).
        on_iteration: called as ``on_iteration(iteration, active_trials)`` after every iteration.

    Returns:
        :class:`Solution`.
    """
    position = np.array(position, dtype=np.float64)
    rotation = np.array(rotation, dtype=np.float64)
    actuated = np.array(actuated, dtype=np.float64)
    batch = len(position)
    if witness is None:
        witness = initial_witness(problem, position, rotation, actuated)
    if contacting is None:
        contacting = problem.contact_set(linearize_distances(problem, position, rotation, actuated, witness))
    ran = np.zeros(batch, dtype=np.int64)
    cost = np.zeros(batch)
    stage_length = max(1, iterations // len(PENETRATION_SCHEDULE))
    done = 0
    for factor in PENETRATION_SCHEDULE:
        staged = replace(problem, weights=replace(problem.weights, penetration=problem.weights.penetration * factor))
        lin = linearize(staged, position, rotation, actuated, witness, contacting)
        cost = lin.cost
        lam = np.full(batch, LAMBDA_START)
        for _ in range(stage_length):
            active = np.flatnonzero((cost > cost_tolerance) & (lam < LAMBDA_MAX))
            if active.size == 0:
                break
            h, R, a = retract(staged, position[active], rotation[active], actuated[active], _step(lin, active, lam, problem.motion_scale))
            candidate = linearize(staged, h, R, a, lin.witness[active], contacting[active])
            accept = candidate.cost < cost[active]
            rows = active[accept]
            position[rows], rotation[rows], actuated[rows] = h[accept], R[accept], a[accept]
            cost[rows] = candidate.cost[accept]
            _put(lin, active, candidate, accept)
            rejected = active[~accept]
            if rejected.size:
                # The candidate's witness points (geom frames, valid at any pose) may reveal a deeper point of a geom
                # at the current pose too: re-evaluate there so the stored cost stays the true one.
                fresh = linearize(
                    staged,
                    position[rejected],
                    rotation[rejected],
                    actuated[rejected],
                    candidate.witness[~accept],
                    contacting[rejected],
                )
                _put(lin, rejected, fresh, np.ones(rejected.size, dtype=bool))
                cost[rejected] = fresh.cost
            lam[active] = np.maximum(np.where(accept, lam[active] * LAMBDA_DOWN, lam[active] * LAMBDA_UP), 1e-9)
            ran[active] += 1
            done += 1
            if on_iteration is not None:
                on_iteration(done, int(active.size))
        witness = lin.witness
    return Solution(position=position, rotation=rotation, actuated=actuated, cost=cost, iterations=ran)
