"""Refinement of synthesized preshapes into precise grasps (paper 2: "potential preshapes that will lead to stable
grasps"), batched over the grasps.

A synthesized grasp is a preshape: its pose and posture come from the graspable space, not from contact. Refinement
keeps its posture's non-closing part (the spread coordinates, :class:`~synergrasp.generate.closing.Fingers`) and,
unless its retries need a roll (step 3), its hand orientation, and redoes the generator's approach and close from
there:

1. *Open*: every closing coordinate goes to the open hand's value (:func:`~synergrasp.generate.trials.open_hand`).
2. *Back off* along the approach axis until the open hand is at least ``clearance`` from the object (no point of its
   collision geometry inside). Surface samples of the hand at ``SAMPLE_SPACING`` are measured against the object's
   signed distance; every step moves back by ``clearance - min sd``, the least move that could clear them (the signed
   distance is 1-Lipschitz), so the hand ends as close to the preshape as the clearance allows.
3. *Approach* until contact and *close* the fingers (:func:`~synergrasp.generate.closing.approach`,
   :func:`~synergrasp.generate.closing.close`, on a cached signed distance of the object). Grasps that fail the
   exact checks are tried again, the orientation and spread kept: on approach lines shifted across the approach
   axis by ``lateral_shifts``, then stopping ``standoffs`` back from the first contact (fingertips instead of palm);
   so are feasible grasps of small epsilon (below ``target_epsilon``: they often fail in physics). Those still
   failing or weak are then tried *rolled* by each of ``rolls`` about the approach axis through the palm (the one
   departure from the synthesized orientation; the approach direction is kept), on the preshape's line at each
   standoff. The best attempt is kept (feasible first, then epsilon); its roll is returned (``roll``).
4. A short Levenberg-Marquardt polish (:func:`~synergrasp.generate.solver.solve`) of the grasps that fail the exact
   checks, kept where it passes more of them (as the generator does).
5. The exact checks (:func:`~synergrasp.grasp.contacts.evaluate_grasps`) on the exact object.

How far each refined grasp is from its preshape is returned (root translation [m], rotation angle [rad], back-off,
roll [rad]).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from synergrasp._validation import as_grasp_batch, check_int, check_positive
from synergrasp.errors import InvalidParameterError
from synergrasp.generate.closing import open_hand_approach, close, hand_fingers
from synergrasp.generate.problem import GraspProblem
from synergrasp.generate.sdf_grid import GridSignedDistance
from synergrasp.generate.search import DEFAULT_CLEARANCE, BestGrasps, approach_clear
from synergrasp.generate.solver import DEFAULT_ITERATIONS
from synergrasp.grasp.contacts import GraspEvaluation, SignedDistanceObject, Tolerances, evaluate_grasps
from synergrasp.grasp.record import GraspSet
from synergrasp.parallel import run_tasks
from synergrasp.progress import ProgressCallback
from synergrasp.robots.hand_closing import open_hand
from synergrasp.robots.kinematics import site_poses
from synergrasp.robots.model import RobotModel
from synergrasp.sim.dexgraspbench import benchmark_postures
from synergrasp.spatial import matrix_exp, rotation_angle

DEFAULT_LATERAL_SHIFTS = (0.01, 0.02)
"""[m] shifts of the retried approach lines across the approach axis."""
DEFAULT_STANDOFFS = (0.01, 0.02, 0.03)
"""[m] standoffs from the first contact tried, in turn, for grasps still failing the exact checks."""
DEFAULT_ROLLS = (np.pi / 12, -np.pi / 12, np.pi / 6, -np.pi / 6)
"""[rad] rolls about the approach axis tried, in turn, for grasps still failing or weak after the unrolled attempts."""
REFINE_CHUNK = 50
"""Preshapes per task of :func:`refine_grasps`, whatever the worker count (a batch this size vectorizes well; its
result is the same in any process)."""
DEFAULT_TARGET_EPSILON = 0.07
"""Epsilon (Ferrari-Canny Q1) up to which the attempts go on: in MuJoCo (:mod:`synergrasp.sim.validate`), feasible
generated grasps of the spray flask with epsilon >= 0.067 (their top quarter) held in 95 % of the cases, the others
in about 70 %."""
PRESHAPE_COLUMNS = ("preshape_position", "preshape_rotation", "preshape_joints")
"""Extra columns of a refined grasp set: the synthesized pose (N, 3) [m], (N, 3, 3) and posture (N, nj) [rad]."""
REFINE_COLUMNS = ("refine_translation", "refine_rotation", "refine_back_off", "refine_roll")
"""Extra columns of a refined grasp set: the distances of :class:`RefinedGrasps` (N,) [m], [rad], [m] and the roll
(N,) [rad]."""


@dataclass(frozen=True, eq=False)
class RefinedGrasps:
    """Refined grasps (N of them) and how far they are from their preshapes.

    Attributes:
        position: (N, 3) [m] refined ``p_object_root``.
        rotation: (N, 3, 3) refined ``R_object_root``.
        joints: (N, nj) [rad] refined joints.
        feasible, epsilon, volume, penetration [m], contacts: (N,) the exact checks of the refined grasps.
        translation: (N,) [m] distance between the refined and the preshape root positions.
        rotation_angle: (N,) [rad] angle between the refined and the preshape root orientations (non-zero only
            where a rolled attempt was kept or the polish ran).
        back_off: (N,) [m] how far the open hand was backed off along the approach axis before approaching.
        roll: (N,) [rad] roll about the approach axis of the kept attempt (0: the synthesized orientation).
        polished: (N,) bool, the polish's result was kept.
    """

    position: np.ndarray
    rotation: np.ndarray
    joints: np.ndarray
    feasible: np.ndarray
    epsilon: np.ndarray
    volume: np.ndarray
    penetration: np.ndarray
    contacts: np.ndarray
    translation: np.ndarray
    rotation_angle: np.ndarray
    back_off: np.ndarray
    roll: np.ndarray
    polished: np.ndarray

    def __len__(self) -> int:
        return len(self.position)

    def summary(self) -> dict[str, float]:
        """Mean and maximum of the distances to the preshapes, and the feasible fraction."""
        if not len(self):
            return {"feasible_fraction": float("nan")}
        return {
            "feasible_fraction": float(np.mean(self.feasible)),
            "translation_mean_m": float(self.translation.mean()),
            "translation_max_m": float(self.translation.max()),
            "rotation_mean_rad": float(self.rotation_angle.mean()),
            "rotation_max_rad": float(self.rotation_angle.max()),
            "back_off_mean_m": float(self.back_off.mean()),
            "rolled_fraction": float(np.mean(self.roll != 0.0)),
        }




def _attempts(lateral_shifts: tuple[float, ...], standoffs: tuple[float, ...], rolls: tuple[float, ...] = ()
              ) -> np.ndarray:
    """(A, 4) the attempts in order: the roll [rad] about the approach axis, (shift u, shift v) [m] of the approach
    line across the approach axis and the standoff [m] back from the first contact. Unrolled first: for each
    standoff (0 first), the preshape's line then, for each lateral shift, the 4 lines shifted by it along +-u and
    +-v; then for each roll, the preshape's line at each standoff (0 first)."""
    sides = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    lines = np.concatenate([np.zeros((1, 2)), *[shift * sides for shift in lateral_shifts]])
    unrolled = [[0.0, *line, standoff] for standoff in (0.0, *standoffs) for line in lines]
    rolled = [[roll, 0.0, 0.0, standoff] for roll in rolls for standoff in (0.0, *standoffs)]
    return np.array(unrolled + rolled).reshape(-1, 4)


def _approach_line(problem: GraspProblem, cached: SignedDistanceObject, position: np.ndarray, rotation: np.ndarray,
                   opened: np.ndarray, aim: np.ndarray, direction: np.ndarray, pivot: np.ndarray, across: np.ndarray,
                   rows: np.ndarray, key: tuple[float, float, float], clearance: float) -> dict[str, np.ndarray]:
    """The ``rows``' hands on approach line ``key`` = (roll [rad], shift u [m], shift v [m]) (see :func:`_attempts`):
    turned, backed off and approached until touching. Returns the rotations, back-off distances [m], stopped root
    positions [m] and witness points of the rows, and ``index`` (N,): each row's place among them (-1: not computed).
    """
    roll, shift_u, shift_v = key
    turn = matrix_exp(direction[rows] * roll)  # (B, 3, 3), the identity for roll 0
    turned = np.einsum("bij,bjk->bik", turn, rotation[rows])
    root = pivot[rows] + np.einsum("bij,bj->bi", turn, position[rows] - pivot[rows])
    line = root + shift_u * across[rows, 0] + shift_v * across[rows, 1]
    stopped, witness, backed = approach_clear(problem, cached, line, turned, opened[rows], aim[rows], clearance)
    index = np.full(len(position), -1)
    index[rows] = np.arange(rows.size)
    return {"rotation": turned, "back_off": backed, "position": stopped, "witness": witness, "index": index}


def refine_grasps(
    hand: RobotModel,
    obj: SignedDistanceObject,
    position: object,
    rotation: object,
    joints: object,
    *,
    clearance: float = DEFAULT_CLEARANCE,
    lateral_shifts: tuple[float, ...] = DEFAULT_LATERAL_SHIFTS,
    standoffs: tuple[float, ...] = DEFAULT_STANDOFFS,
    target_epsilon: float = DEFAULT_TARGET_EPSILON,
    rolls: tuple[float, ...] = DEFAULT_ROLLS,
    iterations: int = DEFAULT_ITERATIONS,
    tolerances: Tolerances | None = None,
    cached: SignedDistanceObject | None = None,
    workers: int | None = None,
    progress: ProgressCallback | None = None,
) -> RefinedGrasps:
    """Refine preshapes into grasps in contact (see the module docstring), batched over chunks of
    :data:`REFINE_CHUNK` preshapes spread over ``workers`` processes (:func:`synergrasp.parallel.run_tasks`).

    Args:
        hand: the hand.
        obj: the exact object (the exact checks use its signed distance).
        position: (N, 3) [m] preshape ``p_object_root``; rotation (N, 3, 3) ``R_object_root``.
        joints: (N, nj) [rad] preshape joints (only the spread coordinates are kept).
        clearance: [m] back-off clearance of the open hand.
        lateral_shifts: [m] grasps that fail the exact checks on the preshape's approach line are tried again on
            lines shifted by each of these across the approach axis (4 lines each), the orientation kept; ():
            the preshape's line only.
        standoffs: [m] then, the hand stops this far back from its first contact before closing (a fingertip
            grasp instead of a palm one), on each line in turn; (): only the first contact.
        target_epsilon: a grasp is tried again (above) until it is feasible with at least this epsilon; the best
            attempt is kept (feasible first, then the largest epsilon). 0: stop at the first feasible attempt.
        rolls: [rad] then, grasps still below it are tried rolled by each of these about the approach axis through
            the palm (the approach direction kept), on the preshape's line at each standoff; (): no roll, the
            synthesized orientation is kept.
        iterations: polish iterations of the grasps that fail the exact checks (0: no polish).
        tolerances: the exact checks' thresholds (default :class:`Tolerances`()).
        cached: a cached signed distance of ``obj`` for the back-off, approach and close loops (default: built here,
            :class:`GridSignedDistance`, a few seconds for a composite object).
        workers: processes (None: all cores; 1: here); the result does not depend on it.
        progress: called as ``progress(done, N)`` with the preshapes refined so far (after each chunk).
    """
    position, rotation, joints = as_grasp_batch(position, rotation, joints, hand.nj)
    check_positive("clearance", clearance)
    for shift in lateral_shifts:
        check_positive("lateral_shifts", shift)
    check_positive("target_epsilon", target_epsilon, allow_zero=True)
    for standoff in standoffs:
        check_positive("standoffs", standoff)
    for roll in rolls:
        if not (np.isfinite(roll) and roll != 0.0):
            raise InvalidParameterError(f"Every one of 'rolls' must be a finite non-zero angle [rad]. Got {roll!r}.")
    iterations = check_int("iterations", iterations, minimum=0)
    options = {"clearance": clearance, "lateral_shifts": tuple(lateral_shifts), "standoffs": tuple(standoffs),
               "target_epsilon": target_epsilon, "rolls": tuple(rolls), "iterations": iterations,
               "tolerances": tolerances or Tolerances()}
    cached = cached if cached is not None or len(position) == 0 else GridSignedDistance.build(obj)
    bounds = [(low, min(low + REFINE_CHUNK, len(position))) for low in range(0, len(position), REFINE_CHUNK)]
    refined = 0

    def count(index: int, part: RefinedGrasps) -> None:
        nonlocal refined
        refined += len(part)
        if progress is not None:
            progress(refined, len(position))

    parts = run_tasks(_refine_chunk, [(position[low:high], rotation[low:high], joints[low:high])
                                      for low, high in bounds],
                      workers=workers, setup_args=(hand, obj, cached, options), on_result=count)
    if not parts:
        return _refine_batch(hand, obj, cached, position, rotation, joints, **options)
    return RefinedGrasps(**{f.name: np.concatenate([getattr(part, f.name) for part in parts])
                            for f in dataclasses.fields(RefinedGrasps)})


def _refine_chunk(shared: tuple[RobotModel, SignedDistanceObject, SignedDistanceObject | None, dict[str, Any]],
                  position: np.ndarray, rotation: np.ndarray, joints: np.ndarray) -> RefinedGrasps:
    hand, obj, cached, options = shared
    return _refine_batch(hand, obj, cached, position, rotation, joints, **options)


def _refine_batch(hand: RobotModel, obj: SignedDistanceObject, cached: SignedDistanceObject | None,
                  position: np.ndarray, rotation: np.ndarray, joints: np.ndarray, *, clearance: float,
                  lateral_shifts: tuple[float, ...], standoffs: tuple[float, ...], target_epsilon: float,
                  rolls: tuple[float, ...], iterations: int, tolerances: Tolerances) -> RefinedGrasps:
    """:func:`refine_grasps` of one batch, checked arguments, in this process."""
    count = len(position)
    fingers = hand_fingers(hand)
    opened = hand.clip_actuated(hand.actuated_from_joints(joints))
    opened[:, fingers.coordinate] = open_hand(hand)[fingers.coordinate]
    if count == 0:
        empty = np.zeros(0)
        return RefinedGrasps(position, rotation, joints, np.zeros(0, bool), empty, empty, empty,
                             np.zeros(0, np.int64), empty, empty, empty, empty, np.zeros(0, bool))

    problem = GraspProblem(hand, cached, tolerances=tolerances)
    aim = np.broadcast_to(np.asarray(obj.center_of_mass, dtype=np.float64), (count, 3))
    direction = open_hand_approach(hand, rotation)
    # two unit vectors across the approach axis (object frame), for the shifted approach lines
    helper = np.eye(3)[np.argmin(np.abs(direction), axis=1)]
    across_u = np.cross(direction, helper)
    across_u /= np.linalg.norm(across_u, axis=1, keepdims=True)
    across = np.stack([across_u, np.cross(direction, across_u)], axis=1)  # (N, 2, 3)
    # the rolls turn about the approach axis through the (open hand's) palm, so the approach line stays
    q_open = hand.joints_from_actuated(open_hand(hand))
    p_root_palm = site_poses(hand, q_open, [hand.palm_site]).position[0] if hand.palm_site else np.zeros(3)
    pivot = position + rotation @ p_root_palm

    def check(h: np.ndarray, R: np.ndarray, a: np.ndarray) -> GraspEvaluation:
        return evaluate_grasps(hand, obj, h, R, hand.joints_from_actuated(a), tolerances)

    # nothing tried yet: the preshape with the open hand, worse than any attempt of finite epsilon
    best = BestGrasps(position.copy(), rotation.copy(), opened.copy(), np.zeros((count, len(problem.geoms), 3)),
                      {"feasible": np.zeros(count, dtype=bool), "epsilon": np.full(count, -np.inf),
                       "volume": np.zeros(count), "penetration": np.full(count, np.inf),
                       "contacts": np.zeros(count, dtype=np.int64)},
                      {"back_off": np.zeros(count), "roll": np.zeros(count)})
    attempts = _attempts(tuple(lateral_shifts), tuple(standoffs), tuple(rolls))
    # The back-off and the approach of an approach line do not depend on the standoff: each line's are computed
    # once, for the grasps pending when it is first tried (a superset of those pending at its later standoffs).
    lines: dict[tuple[float, float, float], dict[str, np.ndarray]] = {}
    for roll, shift_u, shift_v, standoff in attempts:
        rows = best.pending(target_epsilon)
        if rows.size == 0:
            break
        key = (roll, shift_u, shift_v)
        if key not in lines:
            lines[key] = _approach_line(problem, cached, position, rotation, opened, aim, direction, pivot, across,
                                        rows, key, clearance)
        known = lines[key]
        at = known["index"][rows]
        if np.any(at < 0):  # cannot happen: grasps only ever leave the pending set
            raise RuntimeError("refine_grasps: a pending grasp was not on its approach line's first attempt")
        turned, backed = known["rotation"][at], known["back_off"][at]
        stopped, witness = known["position"][at], known["witness"][at]
        if standoff > 0:
            stopped = stopped - standoff * direction[rows]
        closed, witness = close(problem, stopped, turned, opened[rows], witness)
        best.offer(rows, check(stopped, turned, closed), stopped, turned, closed, witness, back_off=backed,
                   roll=np.full(rows.size, roll))
    _, polished = best.polish(problem, check, iterations)
    return RefinedGrasps(
        position=best.position,
        rotation=best.rotation,
        joints=hand.joints_from_actuated(best.actuated),
        **best.checks,
        translation=np.linalg.norm(best.position - position, axis=1),
        rotation_angle=rotation_angle(best.rotation, rotation),
        back_off=best.extra["back_off"],
        roll=best.extra["roll"],
        polished=polished,
    )


def refine_grasp_set(grasps: GraspSet, hand: RobotModel, obj: SignedDistanceObject, **options: Any
                     ) -> tuple[GraspSet, RefinedGrasps]:
    """Refine every row of a (synthesized) grasp set; the required columns become the refined grasps'.

    The preshape's pose and posture are kept as the extra columns :data:`PRESHAPE_COLUMNS`, the distances as
    :data:`REFINE_COLUMNS`; every other column (the synthesis ones: ``log_likelihood``, ``reached``,
    ``iterations``, ``init_*``, ``synergies``) stays the preshape's. ``attrs["refined"]`` is set and the distances'
    summary goes into ``refine_*`` attrs. The pregrasp and squeeze postures are made anew about the refined grasps
    (:func:`~synergrasp.sim.dexgraspbench.benchmark_postures`). ``options`` go to :func:`refine_grasps`.
    """
    if tuple(grasps.joint_names) != tuple(hand.joint_names):
        raise InvalidParameterError(
            f"The grasp set's joint names must be those of hand {hand.name!r} {hand.joint_names}. "
            f"Got {grasps.joint_names} instead."
        )
    refined = refine_grasps(hand, obj, grasps.position, grasps.rotation, grasps.joints, **options)
    extra = {
        **dict(grasps.extra),
        "preshape_position": grasps.position,
        "preshape_rotation": grasps.rotation,
        "preshape_joints": grasps.joints,
        "refine_translation": refined.translation,
        "refine_rotation": refined.rotation_angle,
        "refine_back_off": refined.back_off,
        "refine_roll": refined.roll,
    }
    attrs = {**grasps.attrs, "refined": True, **{f"refine_{k}": v for k, v in refined.summary().items()}}
    updated = benchmark_postures(hand, dataclasses.replace(
        grasps, position=refined.position, rotation=refined.rotation, joints=refined.joints,
        feasible=refined.feasible, epsilon=refined.epsilon, volume=refined.volume, penetration=refined.penetration,
        contacts=refined.contacts, success=None, extra=extra, attrs=attrs,
    ))
    return updated, refined
