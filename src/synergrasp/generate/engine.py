"""Grasp dataset generation (paper 2, section II): trials -> approach and close -> polish -> exact checks -> rows.

The object's signed distance is cached once on a grid (:mod:`synergrasp.generate.sdf_grid`) for the loops; the exact
checks use the exact object. The trials are split into chunks of ``CHUNK_SIZE`` that run in ``workers`` processes
(:func:`synergrasp.parallel.run_tasks`: the hand, the object and the grid are set up once per process). In each chunk,
batched over its trials, the search of :mod:`synergrasp.generate.search`: the open hand approaches and closes
(:mod:`synergrasp.generate.closing`) and is checked by :func:`synergrasp.grasp.contacts.evaluate_grasps`; trials that
fail are re-tried ``restarts`` times from starts rolled about the approach line, the better attempt kept; those still
failing get a short Levenberg-Marquardt polish (:mod:`synergrasp.generate.solver`), kept where it passes more of the
checks. A chunk's rows go to the ``checkpoint`` callback as soon as it finishes. On Ctrl-C the pending chunks are
cancelled and the rows of the finished ones are returned (``attrs["interrupted"] = True``). Every row carries its
trial's number (the extra column ``trial``), so a run given the rows an interrupted one kept (``resume``) solves only
the chunks those rows do not cover.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence

import numpy as np

from synergrasp._validation import check_fits_in_memory, check_int, check_workers
from synergrasp.digest import code_version
from synergrasp.errors import InvalidParameterError
from synergrasp.generate.closing import approach, open_hand_approach, close
from synergrasp.generate.problem import GraspProblem, Weights
from synergrasp.generate.sdf_grid import GridSignedDistance
from synergrasp.generate.search import BestGrasps
from synergrasp.generate.solver import DEFAULT_ITERATIONS
from synergrasp.generate.trials import DEFAULT_ORIENTATIONS, DEFAULT_POSITIONS, Trials, make_trials
from synergrasp.grasp.contacts import GraspEvaluation, SignedDistanceObject, Tolerances, evaluate_grasps
from synergrasp.grasp.record import GraspSet, differing_attrs
from synergrasp.parallel import run_tasks
from synergrasp.robots.model import RobotModel, load_robot
from synergrasp.sim.dexgraspbench import benchmark_postures
from synergrasp.spatial import matrix_exp

TRIAL_COLUMN = "trial"
"""The extra column holding each row's trial number (position-major, from 0)."""
TRIAL_BYTES = 4096
"""[bytes] held per trial of a run, over-estimated (start pose, result row, exact-check values): what bounds a
run's trial count to the machine's memory before anything is allocated."""
CHUNK_SIZE = 160
"""Trials per work unit: large enough to vectorize well, small enough for a responsive progress bar."""
DEFAULT_RESTARTS = 7
"""Extra approach-and-close attempts of a trial that is not feasible, each rolled by ``RESTART_ROLL`` more."""
RESTART_ROLL = math.pi / 4.0
"""[rad] roll about the approach line between attempts."""


def _resolve_object(obj: object) -> tuple[SignedDistanceObject, str]:
    if isinstance(obj, str):
        from synergrasp import objects

        return objects.get_object(obj), obj
    return obj, str(getattr(obj, "name", type(obj).__name__))


def _rotated_starts(hand: RobotModel, start: Trials, angle: float) -> Trials:
    """The starts rolled by ``angle`` [rad] about their approach lines (through the aim points)."""
    direction = open_hand_approach(hand, start.rotation)
    turn = matrix_exp(direction * angle)
    position = start.aim + np.einsum("bij,bj->bi", turn, start.position - start.aim)
    return Trials(position, np.einsum("bij,bjk->bik", turn, start.rotation), start.actuated, start.aim)


def _solve_chunk(state: tuple[GraspProblem, SignedDistanceObject, Trials, int, int], index: np.ndarray
                 ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The rows of trials ``index``: approach and close, again from rolled starts while not feasible, then the
    polish (:class:`~synergrasp.generate.search.BestGrasps`); ``state`` = (problem, exact object, every trial,
    polish iterations, restarts)."""
    problem, exact, trials, iterations, restarts = state
    hand = problem.hand
    start = trials.subset(index)

    def check(h: np.ndarray, R: np.ndarray, a: np.ndarray) -> GraspEvaluation:
        return evaluate_grasps(hand, exact, h, R, hand.joints_from_actuated(a), problem.tolerances)

    # Approach and close, and again from rolled starts for the trials that are not feasible yet.
    pending = np.arange(len(index))
    best: BestGrasps | None = None
    for attempt in range(1 + restarts):
        tried = _rotated_starts(hand, start.subset(pending), attempt * RESTART_ROLL) if attempt else start
        position, witness = approach(problem, tried)
        actuated, witness = close(problem, position, tried.rotation, tried.actuated, witness)
        checks = check(position, tried.rotation, actuated)
        if best is None:
            best = BestGrasps.of(position, tried.rotation, actuated, witness, checks, init_position=tried.position,
                                 init_rotation=tried.rotation)
        else:
            best.offer(pending, checks, position, tried.rotation, actuated, witness, init_position=tried.position,
                       init_rotation=tried.rotation)
        pending = best.pending()
        if pending.size == 0:
            break
    # A short Levenberg-Marquardt polish of the closed grasps that are still not feasible; kept where it helps.
    ran, _ = best.polish(problem, check, iterations)
    return index, {
        "position": best.position,
        "rotation": best.rotation,
        "joints": hand.joints_from_actuated(best.actuated),
        **best.checks,
        "init_position": best.extra["init_position"],
        "init_rotation": best.extra["init_rotation"],
        "iterations": ran,
        TRIAL_COLUMN: index,
    }


def _rows(hand: RobotModel, hand_name: str, object_name: str, columns: dict[str, np.ndarray], attrs: dict) -> GraspSet:
    """The rows of a grasp file, with the pregrasp and squeeze postures the benchmark protocol runs."""
    columns = dict(columns)
    trial = columns.pop(TRIAL_COLUMN)
    return benchmark_postures(hand, GraspSet(hand=hand_name, object=object_name, joint_names=hand.joint_names,
                                             attrs=attrs, extra={TRIAL_COLUMN: trial}, **columns))


def chunk_count(positions: int, orientations: int) -> int:
    """The number of chunks of :func:`generate_grasps`' ``positions x orientations`` trials."""
    return -(-positions * orientations // CHUNK_SIZE)


def _resumed_chunks(resume: GraspSet | None, chunks: list[np.ndarray], settings: dict
                    ) -> tuple[set[int], GraspSet | None]:
    """Which of ``chunks`` (their trial numbers) the rows ``resume`` cover whole, and those rows; ``resume`` must
    come from a run of the same ``settings`` (file attributes) and carry the ``trial`` column."""
    if resume is None or len(resume) == 0:
        return set(), None
    if TRIAL_COLUMN not in resume.extra:
        raise InvalidParameterError("The 'resume' rows must carry the 'trial' column of the run that made them.")
    differing = differing_attrs(resume, settings)
    if differing:
        raise InvalidParameterError(f"The 'resume' rows come from a run with other settings ({', '.join(differing)}).")
    trial = np.asarray(resume.extra[TRIAL_COLUMN])
    covered = {k for k, trials in enumerate(chunks) if np.isin(trials, trial).all()}
    if not covered:
        return set(), None
    return covered, resume.select(np.flatnonzero(np.isin(trial, np.concatenate([chunks[k] for k in covered]))))


def run_attrs(tolerances: Tolerances, *, seed: int, positions: int, orientations: int, iterations: int,
              restarts: int) -> dict[str, object]:
    """The attributes a run of :func:`generate_grasps` with these settings writes, which a run resumed from its
    rows must share."""
    return {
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
        "code_version": code_version(),
    }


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
    resume: GraspSet | None = None,
    chunks: Sequence[int] | None = None,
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
        resume: the rows an interrupted run of the same settings kept (read back from its file): the chunks they
            cover whole are not solved again, and they are part of the result (not given to ``checkpoint``).
        chunks: solve only these chunks (numbered from 0; chunk k holds trials ``k * CHUNK_SIZE`` up to the next
            chunk's, see :func:`chunk_count`) and leave the others out of the result, as a dataset's part tasks
            do; default all. A chunk's rows are the same whichever chunks are solved with it.

    Returns:
        :class:`GraspSet` with one row per finished trial in trial order (position-major), every row (feasible or
        not) with its exact-check values; attrs hold the tolerances, the seed, the grid and ``interrupted``.
    """
    positions = check_int("positions", positions, minimum=1)
    orientations = check_int("orientations", orientations, minimum=1)
    check_fits_in_memory("positions x orientations", positions * orientations, TRIAL_BYTES)
    seed = check_int("seed", seed, minimum=0)
    iterations = check_int("iterations", iterations, minimum=0)
    restarts = check_int("restarts", restarts, minimum=0)
    workers = check_workers(workers)
    model = (hand if isinstance(hand, RobotModel) else load_robot(hand)).require_hand()
    hand_label = hand_name or (hand if isinstance(hand, str) else model.name)
    target, object_label = _resolve_object(obj)
    object_label = object_name or object_label
    tolerances = tolerances or Tolerances()
    cached = GridSignedDistance.build(target)  # the loops run on the cached signed distance, the checks on the exact
    problem = GraspProblem(model, cached, weights=weights or Weights(), tolerances=tolerances)
    trials = make_trials(model, cached, positions, orientations, seed)
    total = len(trials)
    attrs = run_attrs(tolerances, seed=seed, positions=positions, orientations=orientations, iterations=iterations,
                      restarts=restarts)
    chunked = [np.arange(k * CHUNK_SIZE, min((k + 1) * CHUNK_SIZE, total))
               for k in range(chunk_count(positions, orientations))]
    wanted = set(range(len(chunked))) if chunks is None else {check_int("chunk", k, minimum=0,
                                                                         maximum=len(chunked) - 1) for k in chunks}
    covered, resumed = _resumed_chunks(resume, chunked, attrs)
    finished: list[tuple[np.ndarray, dict[str, np.ndarray]]] = []
    if resumed is not None:
        finished.append((np.sort(resumed.extra[TRIAL_COLUMN]), _columns(resumed, _solve_chunk_empty(model))))
    done = 0 if resumed is None else len(resumed)
    interrupted = False

    def collect(_: int, result: tuple[np.ndarray, dict[str, np.ndarray]]) -> None:
        nonlocal done
        finished.append(result)
        done += len(result[0])
        if checkpoint is not None:
            checkpoint(_rows(model, hand_label, object_label, result[1], attrs))
        if progress is not None:
            progress(done, total)

    try:
        todo = [(trials_of,) for k, trials_of in enumerate(chunked) if k in wanted and k not in covered]
        run_tasks(_solve_chunk, todo, workers=workers, setup_args=(problem, target, trials, iterations, restarts),
                  on_result=collect)
    except KeyboardInterrupt:
        interrupted = True
    attrs["interrupted"] = interrupted
    attrs["trials"] = total
    if not finished:
        empty = {key: value[:0] for key, value in _solve_chunk_empty(model).items()}
        return _rows(model, hand_label, object_label, empty, attrs)
    columns = {key: np.concatenate([c[key] for _, c in finished]) for key in finished[0][1]}
    order = np.argsort(columns[TRIAL_COLUMN], kind="stable")
    return _rows(model, hand_label, object_label, {key: value[order] for key, value in columns.items()}, attrs)


def _columns(rows: GraspSet, names: Iterable[str]) -> dict[str, np.ndarray]:
    """The columns ``names`` (those :func:`_solve_chunk` gives) of grasp file rows, sorted by trial."""
    rows = rows.select(np.argsort(rows.extra[TRIAL_COLUMN], kind="stable"))
    return {key: rows.extra[key] if key == TRIAL_COLUMN else getattr(rows, key) for key in names}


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
        TRIAL_COLUMN: np.zeros(0, dtype=np.int64),
    }

