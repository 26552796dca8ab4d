"""Contact-aware placement of mapped robot grasps on the demonstrated object (the robot's own version of a human grasp).

The fingertip CLIK (:mod:`synergrasp.mapping.hand`) copies the human's finger posture and the palm goes where the
human's was; on a hand of other proportions that grasp does not hold. On the SVH the thumb's base stands 2.5 cm out
of the palm plane and the fingers flex less than a human's: a cylinder in a human power grasp sits against the
palm, where the SVH's thumb base is, and the CLIK posture closes the fingers through it. Placement keeps what the
demonstration says (the palm orientation, the grasp type, the posture motors) and lets the robot hand find the
contact itself, as the generator does (:mod:`synergrasp.generate.closing`):

1. *Candidates* per grasp: the palm moved proximally along its distal axis by each of ``shifts`` (the object then
   sits nearer the finger bases, or the fingertips) and toward its ulnar side by each of ``radial_shifts`` (the
   object nearer the thumb), and the thumb opposition at each of ``oppositions`` (fractions of its range); the
   other posture motor (finger spread) is the CLIK value.
2. Each candidate opens its closing motors, backs off until the hand is clear of the object, approaches along its
   approach axis until the first contact and closes each finger until it touches (batched over the candidates).
3. In order of preference (the smallest palm move, then the opposition nearest the CLIK one), candidates that do not
   start inside the object are executed in MuJoCo (:class:`synergrasp.sim.validate.GraspTester`: force-limited
   closing from the candidate's posture; with ``table``, the object stands free on a table, which stops fingers
   closing below it, and the test is a 10 cm lift, as in paper 1's experiment; else the object is held while the
   hand closes to the grasp, then squeezed free, and the test is the 6-direction gravity test), up to the first that
   holds.
4. The kept grasp is that one, with the hand posture MuJoCo closed it to; when none holds, the candidate of largest
   Ferrari-Canny epsilon with its geometric closing (``held`` False).
5. Over a batch with groups (:func:`place_grasps`, e.g. family and grasp type), grasps that held with another
   candidate than their group's most frequent one run that one in physics: similar objects get similar grasps.

Frames: palm poses are ``T_object_palm`` (the hand's palm site), the object's frame z up.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from synergrasp.generate.closing import close
from synergrasp.generate.problem import GraspProblem
from synergrasp.generate.sdf_grid import GridSignedDistance
from synergrasp.generate.search import DEFAULT_CLEARANCE, approach_clear
from synergrasp.grasp.contacts import evaluate_grasps, grasp_penetration
from synergrasp.objects import GraspObject, parse_spec
from synergrasp.parallel import run_tasks
from synergrasp.progress import ProgressCallback
from synergrasp.robots import RobotModel, load_robot, site_poses
from synergrasp.robots.hand_closing import open_hand, opposition
from synergrasp.sim.options import ValidationOptions
from synergrasp.sim.validate import GraspTester

DEFAULT_SHIFTS = (0.0, 0.015, 0.03, 0.045)
"""[m] proximal moves of the palm along its distal axis tried for each grasp."""
DEFAULT_RADIAL_SHIFTS = (0.0, 0.02)
"""[m] moves of the palm toward its ulnar side tried for each grasp (the object toward the thumb)."""
DEFAULT_OPPOSITIONS = (0.0, 0.5, 1.0)
"""Thumb opposition values tried, as fractions of its range (the one nearest the CLIK value first)."""
BACK_OFF_SPACING = 0.006
"""[m] surface sample spacing of the back-off (the approach that follows closes what it leaves)."""


@dataclass(frozen=True)
class Placement:
    """Placed grasps (N of them).

    Attributes:
        palm_position: (N, 3) [m], palm_rotation: (N, 3, 3): ``T_object_palm`` of the kept grasp.
        actuated: (N, na) [rad] its actuated coordinates (the model's ``actuated_names`` order); joints: (N, nj).
        held: (N,) bool, it held in the physics test; epsilon: (N,) its Ferrari-Canny epsilon.
        shift: (N, 2) [m] its palm move (proximal, ulnar).
        move: (N,) [m] distance between the kept palm position and the demonstrated one.
        tried: (N,) int, how many candidates were run in physics (in order of preference, up to the first that held).
    """

    palm_position: np.ndarray
    palm_rotation: np.ndarray
    actuated: np.ndarray
    joints: np.ndarray
    held: np.ndarray
    epsilon: np.ndarray
    shift: np.ndarray
    move: np.ndarray
    tried: np.ndarray

    def __len__(self) -> int:
        return len(self.held)


def _palm_in_root(hand: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    palm = site_poses(hand, hand.joints_from_actuated(open_hand(hand)), [hand.palm_site])
    return palm.position[0], palm.rotation[0]


@dataclass(frozen=True)
class _Candidates:
    """The candidates of one grasp (C of them, in order of preference) after the geometric approach and closing.

    ``choice``: (proximal shift, ulnar shift, opposition choice) of each; ``shift``: (C, 2) [m]; ``position``:
    (C, 3) [m], ``rotation``: (C, 3, 3) the stopped ``T_object_root``; ``closed``: (C, na) [rad] the geometric
    closing; ``penetration``: (C,) [m] by the exact checks; ``palm_in_root``: the palm site at the open hand.
    """

    choice: list[tuple[float, float, int]]
    shift: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    closed: np.ndarray
    penetration: np.ndarray
    palm_in_root: tuple[np.ndarray, np.ndarray]


def _candidates(hand: RobotModel, obj: GraspObject, cached: GridSignedDistance, palm_position: np.ndarray,
                palm_rotation: np.ndarray, actuated: np.ndarray, shifts: tuple[float, ...],
                radial_shifts: tuple[float, ...], oppositions: tuple[float, ...]) -> _Candidates:
    """Steps 1 and 2 of the module docstring, batched over the candidates."""
    problem = GraspProblem(hand, cached)
    posture = [hand.actuator_coordinate(a) for a in hand.posture_actuators]
    opposed = opposition(hand)
    thumb = None if opposed is None else opposed.coordinate
    start = open_hand(hand).copy()
    start[posture] = actuated[posture]
    mapped = float(actuated[thumb]) if thumb is not None else 0.0
    if thumb is None:
        choices = [0.0]
    else:
        low, high = hand.actuated_lower[thumb], hand.actuated_upper[thumb]
        choices = [low + f * (high - low) for f in oppositions]
    # candidates (proximal shift, ulnar shift, opposition choice) in order of preference: nearest the demonstration
    # first
    grid = sorted(((s, u, k) for s in shifts for u in radial_shifts for k in range(len(choices))),
                  key=lambda c: (np.hypot(c[0], c[1]), abs(choices[c[2]] - mapped)))
    count = len(grid)
    opened = np.repeat(start[None], count, axis=0)
    if thumb is not None:
        opened[:, thumb] = [choices[k] for *_, k in grid]
    shift = np.array([c[:2] for c in grid])
    p_root_palm, R_root_palm = _palm_in_root(hand)
    R_palm = np.repeat(np.asarray(palm_rotation, dtype=np.float64)[None], count, axis=0)
    p_palm = (np.asarray(palm_position, dtype=np.float64) - shift[:, 0, None] * R_palm[:, :, 0]
              + shift[:, 1, None] * R_palm[:, :, 1])
    rotation = R_palm @ R_root_palm.T
    position = p_palm - rotation @ p_root_palm
    aim = np.broadcast_to(np.asarray(obj.center_of_mass, dtype=np.float64), (count, 3))
    stopped, witness, _ = approach_clear(problem, cached, position, rotation, opened, aim, DEFAULT_CLEARANCE,
                                         BACK_OFF_SPACING)
    closed, _ = close(problem, stopped, rotation, opened, witness)
    penetration = grasp_penetration(hand, obj, stopped, rotation, hand.joints_from_actuated(closed))
    return _Candidates(grid, shift, stopped, rotation, closed, penetration, (p_root_palm, R_root_palm))


def _run_candidates(hand: RobotModel, obj: GraspObject, candidates: _Candidates, palm_position: np.ndarray,
                    table: bool, only: int | None = None) -> dict[str, object]:
    """Steps 3 and 4 of the module docstring: the placed row (the fields of one :class:`Placement` row and
    ``choice``); ``only``: run that candidate alone in physics."""
    c = candidates
    options = ValidationOptions()
    if table:  # the object stands free on the table, as in the experiment: a push during the closing moves it
        options = replace(options, execution=replace(options.execution, hold_object=False))
    tester = GraspTester(hand, obj, options, table=table)
    best, held, joints, tried = None, False, None, 0
    runs = np.flatnonzero(c.penetration <= tester.options.max_start_penetration)
    for k in runs if only is None else np.intersect1d(runs, [only]):
        q = hand.joints_from_actuated(c.closed[k])
        if tester.start_penetration(c.position[k], c.rotation[k], q) > tester.options.max_start_penetration:
            continue
        execution = tester.execute(c.position[k], c.rotation[k], q)
        tried += 1
        if tester.lift_test()[0] if table else tester.gravity_test()[0].all():
            best, held, joints = int(k), True, execution.joints
            break
    # the exact checks (their epsilon) of the kept candidate, or of all of them to choose one when none held
    rows = [best] if best is not None else list(range(len(c.choice)))
    epsilon = evaluate_grasps(hand, obj, c.position[rows], c.rotation[rows],
                              hand.joints_from_actuated(c.closed[rows])).epsilon
    if best is None:
        best = int(np.argmax(epsilon))
        joints = hand.joints_from_actuated(c.closed[best])
    p_root_palm, R_root_palm = c.palm_in_root
    palm = c.position[best] + c.rotation[best] @ p_root_palm
    return {"palm_position": palm, "palm_rotation": c.rotation[best] @ R_root_palm,
            "actuated": hand.actuated_from_joints(joints), "joints": joints, "held": held,
            "epsilon": float(epsilon[rows.index(best)]), "shift": c.shift[best],
            "move": float(np.linalg.norm(palm - palm_position)), "tried": tried, "choice": c.choice[best]}


def place_grasp(hand: RobotModel, spec: str, palm_position: np.ndarray, palm_rotation: np.ndarray,
                actuated: np.ndarray, *, shifts: tuple[float, ...] = DEFAULT_SHIFTS,
                radial_shifts: tuple[float, ...] = DEFAULT_RADIAL_SHIFTS,
                oppositions: tuple[float, ...] = DEFAULT_OPPOSITIONS, table: bool = True) -> dict[str, object]:
    """Place one grasp (see the module docstring) of object ``spec``.

    Args:
        palm_position: (3,) [m], palm_rotation: (3, 3): the mapped ``T_object_palm``.
        actuated: (na,) [rad] the mapped (CLIK) actuated coordinates.
        table: the object stands on a table (at its lowest point): the physics test is a lift from it.

    Returns:
        the fields of one :class:`Placement` row, by name, and ``choice``, the kept candidate.
    """
    return _place_row(hand, spec, palm_position, palm_rotation, actuated, table,
                      (shifts, radial_shifts, oppositions))[0]


@lru_cache(maxsize=16)
def _object_and_grid(spec: str) -> tuple[GraspObject, GridSignedDistance]:
    """The object of ``spec`` and its cached signed distance, built once per process for the grasps of one object
    (demonstrations repeat objects)."""
    obj = parse_spec(spec)
    return obj, GridSignedDistance.build(obj)


def _place_row(hand: RobotModel, spec: str, palm_position: np.ndarray, palm_rotation: np.ndarray,
               actuated: np.ndarray, table: bool,
               grid: tuple[tuple[float, ...], ...] = (DEFAULT_SHIFTS, DEFAULT_RADIAL_SHIFTS, DEFAULT_OPPOSITIONS)
               ) -> tuple[dict[str, object], _Candidates]:
    """:func:`place_grasp`'s row, and its candidates (for a second run of one of them)."""
    obj, cached = _object_and_grid(spec)
    candidates = _candidates(hand, obj, cached, palm_position, palm_rotation, actuated, *grid)
    return _run_candidates(hand, obj, candidates, palm_position, table), candidates


def _run_one(hand: RobotModel, spec: str, candidates: _Candidates, palm_position: np.ndarray, table: bool,
             only: int) -> dict[str, object]:
    return _run_candidates(hand, parse_spec(spec), candidates, palm_position, table, only)


def place_grasps(hand_name: str, specs: tuple[str, ...], palm_position: np.ndarray, palm_rotation: np.ndarray,
                 actuated: np.ndarray, *, groups: tuple[str, ...] | None = None, table: bool = True,
                 workers: int | None = None, progress: ProgressCallback | None = None) -> Placement:
    """Place N mapped grasps (:func:`place_grasp`), over ``workers`` processes (None: all cores).

    With ``groups`` (N,) (e.g. family and grasp type), a second pass makes each group consistent: a grasp that held
    with another candidate than its group's most frequent kept one (same palm move, same opposition choice) runs
    that candidate (as the first pass closed it) in physics, and keeps it if it holds. Similar objects then get
    similar robot grasps, which the synergies and the networks can learn; the first pass alone keeps, per grasp,
    the candidate nearest the demonstration.

    Args:
        hand_name: built-in hand (or MJCF path) the grasps are of.
        specs: (N,) object specs; palm_position: (N, 3) [m]; palm_rotation: (N, 3, 3); actuated: (N, na) [rad].
        progress: ``progress(done, total)`` after each placement run (the second pass adds to the total).
    """
    tasks = [(s, p, R, a, table) for s, p, R, a in zip(specs, palm_position, palm_rotation, actuated)]
    total, done = len(tasks), 0

    def count(index: int, row: object) -> None:
        nonlocal done
        done += 1
        if progress is not None:
            progress(done, total)

    def run(function, batch: list[tuple]) -> list:
        return run_tasks(function, batch, workers=workers, setup=load_robot, setup_args=(hand_name,),
                         on_result=count)

    rows, candidates = (list(column) for column in zip(*run(_place_row, tasks))) if tasks else ([], [])
    if groups is not None:
        modal = {}
        for group in set(groups):
            kept = [row["choice"] for row, g in zip(rows, groups) if g == group and row["held"]]
            if kept:
                modal[group] = Counter(kept).most_common(1)[0][0]
        again = [i for i, (row, g) in enumerate(zip(rows, groups)) if row["held"] and g in modal
                 and row["choice"] != modal[g]]
        total += len(again)
        retried = run(_run_one, [(specs[i], candidates[i], palm_position[i], table,
                                  candidates[i].choice.index(modal[groups[i]])) for i in again])
        for i, row in zip(again, retried):
            if row["held"]:
                rows[i] = row
    return Placement(**{name: np.array([row[name] for row in rows]) for name in Placement.__dataclass_fields__})


__all__ = ["DEFAULT_OPPOSITIONS", "DEFAULT_SHIFTS", "Placement", "place_grasp", "place_grasps"]
