"""Grasp dataset generation (paper 2, section II): trials -> approach and close -> polish -> exact checks -> rows.

The object's signed distance is cached once on a grid (:mod:`synergrasp.generate.sdf_grid`) for the loops; the exact
checks use the exact object. The trials are split into chunks of ``CHUNK_SIZE`` that run in ``workers`` processes
(fork: the hand, the object and the grid are inherited, not pickled). In each chunk, batched over its trials: the
open hand approaches and closes (:mod:`synergrasp.generate.closing`) and is checked by
:func:`synergrasp.grasp.contacts.evaluate_grasps`; trials that fail are re-tried ``restarts`` times from starts rolled
about the approach line; those still failing get a short Levenberg-Marquardt polish (:mod:`synergrasp.generate.solver`),
kept where it passes more of the checks. Its rows go to the ``checkpoint`` callback as soon as it finishes. On Ctrl-C the pending chunks are cancelled and the rows of the
finished ones are returned (``attrs["interrupted"] = True``).
"""

from __future__ import annotations

import math
import multiprocessing
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed

import numpy as np

from synergrasp._validation import check_int, check_workers
from synergrasp.generate.closing import approach, approach_direction, close
from synergrasp.generate.problem import GraspProblem, Weights
from synergrasp.generate.sdf_grid import GridSignedDistance
from synergrasp.generate.solver import DEFAULT_ITERATIONS, solve
from synergrasp.generate.trials import DEFAULT_ORIENTATIONS, DEFAULT_POSITIONS, Trials, make_trials
from synergrasp.grasp.contacts import GraspEvaluation, SignedDistanceObject, Tolerances, evaluate_grasps
from synergrasp.grasp.record import GraspSet
from synergrasp.robots.model import RobotModel, load_robot
from synergrasp.spatial import matrix_exp

CHUNK_SIZE = 160
"""Trials per work unit: large enough to vectorize well, small enough for a responsive progress bar."""
DEFAULT_RESTARTS = 7
"""Extra approach-and-close attempts of a trial that is not feasible, each rolled by ``RESTART_ROLL`` more."""
RESTART_ROLL = math.pi / 4.0
"""[rad] roll about the approach line between attempts."""

_STATE: dict[str, object] = {}  # what forked workers inherit: the problem and the trials


def _resolve_object(obj: object) -> tuple[SignedDistanceObject, str]:
    if isinstance(obj, str):
        from synergrasp import objects

        return objects.get_object(obj), obj
    return obj, str(getattr(obj, "name", type(obj).__name__))


def _rotated_starts(hand: RobotModel, start: Trials, angle: float) -> Trials:
    """The starts rolled by ``angle`` [rad] about their approach lines (through the aim points)."""
    direction = approach_direction(hand, start.rotation)
    turn = matrix_exp(direction * angle)
    position = start.aim + np.einsum("bij,bj->bi", turn, start.position - start.aim)
    return Trials(position, np.einsum("bij,bjk->bik", turn, start.rotation), start.actuated, start.aim)


def _better(new: GraspEvaluation, old: GraspEvaluation) -> np.ndarray:
    """(B,) bool: ``new`` passes more of the exact checks than ``old`` (feasible first, then epsilon)."""
    return (new.feasible & ~old.feasible) | ((new.feasible == old.feasible) & (new.epsilon > old.epsilon))


def _solve_chunk(index: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    problem: GraspProblem = _STATE["problem"]  # type: ignore[assignment]
    exact: SignedDistanceObject = _STATE["exact"]  # type: ignore[assignment]
    trials: Trials = _STATE["trials"]  # type: ignore[assignment]
    iterations: int = _STATE["iterations"]  # type: ignore[assignment]
    restarts: int = _STATE["restarts"]  # type: ignore[assignment]
    hand = problem.hand
    start = trials.subset(index)

    def check(h: np.ndarray, R: np.ndarray, a: np.ndarray) -> GraspEvaluation:
        return evaluate_grasps(hand, exact, h, R, hand.joints_from_actuated(a), problem.tolerances)

    # Approach and close, and again from rolled starts for the trials that are not feasible yet.
    pending = np.arange(len(index))
    best = None
    for attempt in range(1 + restarts):
        tried = _rotated_starts(hand, start.subset(pending), attempt * RESTART_ROLL) if attempt else start
        position, witness = approach(problem, tried)
        actuated, witness = close(problem, position, tried.rotation, tried.actuated, witness)
        checks = check(position, tried.rotation, actuated)
        state = {"position": position, "rotation": tried.rotation, "actuated": actuated, "witness": witness,
                 "init_position": tried.position, "init_rotation": tried.rotation, "checks": checks}
        if best is None:
            best = state
        else:
            keep = _better(checks, _subset_checks(best["checks"], pending))
            _assign(best, pending[keep], state, keep)
        pending = np.flatnonzero(~best["checks"].feasible)
        if pending.size == 0:
            break
    # A short Levenberg-Marquardt polish of the closed grasps that are still not feasible; kept where it helps.
    ran = np.zeros(len(index), dtype=np.int64)
    if pending.size and iterations > 0:
        solution = solve(
            problem,
            best["position"][pending],
            best["rotation"][pending],
            best["actuated"][pending],
            iterations=iterations,
            witness=best["witness"][pending],
        )
        checks = check(solution.position, solution.rotation, solution.actuated)
        keep = _better(checks, _subset_checks(best["checks"], pending))
        polished = {"position": solution.position, "rotation": solution.rotation, "actuated": solution.actuated,
                    "checks": checks}
        _assign(best, pending[keep], polished, keep)
        ran[pending] = solution.iterations
    final: GraspEvaluation = best["checks"]
    return index, {
        "position": best["position"],
        "rotation": best["rotation"],
        "joints": hand.joints_from_actuated(best["actuated"]),
        "feasible": final.feasible,
        "epsilon": final.epsilon,
        "volume": final.volume,
        "penetration": final.penetration,
        "contacts": final.contacts,
        "init_position": best["init_position"],
        "init_rotation": best["init_rotation"],
        "iterations": ran,
    }


_CHECK_FIELDS = ("feasible", "contacts", "site_contacts", "penetration", "epsilon", "volume", "contact_mask",
                 "contact_points", "contact_normals", "geom_distance")


def _subset_checks(checks: GraspEvaluation, rows: np.ndarray) -> GraspEvaluation:
    return GraspEvaluation(**{name: getattr(checks, name)[rows] for name in _CHECK_FIELDS})


def _assign(best: dict, rows: np.ndarray, source: dict, mask: np.ndarray) -> None:
    """Write the ``mask`` rows of ``source`` into ``best`` at ``rows`` (arrays and the checks)."""
    for key, value in source.items():
        if key == "checks":
            for name in _CHECK_FIELDS:
                getattr(best["checks"], name)[rows] = getattr(value, name)[mask]
        else:
            best[key][rows] = value[mask]


def _rows(hand: RobotModel, hand_name: str, object_name: str, columns: dict[str, np.ndarray], attrs: dict) -> GraspSet:
    return GraspSet(hand=hand_name, object=object_name, joint_names=hand.joint_names, attrs=attrs, **columns)


def generate_grasps(
    hand: RobotModel | str,
    obj: SignedDistanceObject | str,
    *,
    positions: int = DEFAULT_POSITIONS,
    orientations: int = DEFAULT_ORIENTATIONS,
    seed: int = 0,
    workers: int | None = None,
    iterations: int = DEFAULT_ITERATIONS,
    restarts: int = DEFAULT_RESTARTS,
    tolerances: Tolerances | None = None,
    weights: Weights | None = None,
    progress: Callable[[int, int], None] | None = None,
    checkpoint: Callable[[GraspSet], None] | None = None,
    hand_name: str | None = None,
    object_name: str | None = None,
) -> GraspSet:
    """Generate a grasp dataset: ``positions x orientations`` optimization trials, each checked exactly.

    Args:
        hand: a :class:`RobotModel`, a built-in hand name or an MJCF path.
        obj: an object with a signed distance (a :class:`synergrasp.objects.base.GraspObject`) or a built-in name.
        positions: start positions (aim points along the object's principal axis).
        orientations: start orientations (Euler-angle grid, see :mod:`synergrasp.generate.trials`).
        seed: jitter of the start poses.
        workers: processes (default: all cores); 1 runs in this process.
        iterations: Levenberg-Marquardt polish iterations per trial (at most; 0: no polish).
        restarts: extra approach-and-close attempts, rolled about the approach line, of trials not yet feasible.
        tolerances: the exact checks' thresholds (default :class:`Tolerances`()).
        weights: residual weights of the problem (default :class:`Weights`()).
        progress: called as ``progress(trials_done, trials_total)`` after every chunk.
        checkpoint: called with the rows (:class:`GraspSet`) of every finished chunk, in completion order.
        hand_name, object_name: names for the file attributes (default: as given / the object's type).

    Returns:
        :class:`GraspSet` with one row per finished trial in trial order (position-major), every row (feasible or
        not) with its exact-check values; attrs hold the tolerances, the seed, the grid and ``interrupted``.
    """
    positions = check_int("positions", positions, minimum=1)
    orientations = check_int("orientations", orientations, minimum=1)
    seed = check_int("seed", seed, minimum=0)
    iterations = check_int("iterations", iterations, minimum=0)
    restarts = check_int("restarts", restarts, minimum=0)
    workers = check_workers(workers)
    model = hand if isinstance(hand, RobotModel) else load_robot(hand)
    hand_label = hand_name or (hand if isinstance(hand, str) else model.name)
    target, object_label = _resolve_object(obj)
    object_label = object_name or object_label
    tolerances = tolerances or Tolerances()
    cached = GridSignedDistance.build(target)  # the loops run on the cached signed distance, the checks on the exact
    problem = GraspProblem(model, cached, weights=weights or Weights(), tolerances=tolerances)
    trials = make_trials(model, cached, positions, orientations, seed)
    total = len(trials)
    attrs = {
        **tolerances.attrs(),
        "friction": tolerances.friction,
        "cone_edges": tolerances.cone_edges,
        "wrench_space": "L1",
        "seed": seed,
        "positions": positions,
        "orientations": orientations,
        "iterations_max": iterations,
        "restarts": restarts,
        "generator": "synergrasp.generate (approach, close, batched Levenberg-Marquardt polish)",
    }
    _STATE.update(problem=problem, exact=target, trials=trials, iterations=iterations, restarts=restarts)
    chunks = [np.arange(s, min(s + CHUNK_SIZE, total)) for s in range(0, total, CHUNK_SIZE)]
    finished: list[tuple[np.ndarray, dict[str, np.ndarray]]] = []
    done = 0
    interrupted = False

    def collect(result: tuple[np.ndarray, dict[str, np.ndarray]]) -> None:
        nonlocal done
        finished.append(result)
        done += len(result[0])
        if checkpoint is not None:
            checkpoint(_rows(model, hand_label, object_label, result[1], attrs))
        if progress is not None:
            progress(done, total)

    try:
        if workers == 1 or len(chunks) == 1:
            for chunk in chunks:
                collect(_solve_chunk(chunk))
        else:
            context = multiprocessing.get_context("fork")
            with ProcessPoolExecutor(max_workers=min(workers, len(chunks)), mp_context=context) as pool:
                futures = [pool.submit(_solve_chunk, chunk) for chunk in chunks]
                try:
                    for future in as_completed(futures):
                        collect(future.result())
                except KeyboardInterrupt:
                    for future in futures:
                        future.cancel()
                    raise
    except KeyboardInterrupt:
        interrupted = True
    finally:
        _STATE.clear()
    attrs["interrupted"] = interrupted
    attrs["trials"] = total
    if not finished:
        empty = {key: value[:0] for key, value in _solve_chunk_empty(model).items()}
        return _rows(model, hand_label, object_label, empty, attrs)
    finished.sort(key=lambda item: int(item[0][0]))
    columns = {key: np.concatenate([c[key] for _, c in finished]) for key in finished[0][1]}
    return _rows(model, hand_label, object_label, columns, attrs)


def _solve_chunk_empty(hand: RobotModel) -> dict[str, np.ndarray]:
    return {
        "position": np.zeros((0, 3)),
        "rotation": np.zeros((0, 3, 3)),
        "joints": np.zeros((0, hand.nj)),
        "feasible": np.zeros(0, dtype=bool),
        "epsilon": np.zeros(0),
        "volume": np.zeros(0),
        "penetration": np.zeros(0),
        "contacts": np.zeros(0, dtype=np.int64),
        "init_position": np.zeros((0, 3)),
        "init_rotation": np.zeros((0, 3, 3)),
        "iterations": np.zeros(0, dtype=np.int64),
    }
