"""The grasp search that generation, refinement and placement share: back off, approach, close, check, keep the
better, polish.

* :func:`back_off` moves open hands back along their approach axes until they are clear of the object, and
  :func:`approach_clear` then approaches them until the first contact (refinement and placement start from poses
  that may be inside the object; generation's trials start outside and approach directly).
* :class:`BestGrasps` holds the best attempt of each grasp so far: an attempt replaces it where it passes more of the
  exact checks (:func:`better`: feasible first, then the larger epsilon); :meth:`BestGrasps.pending` says which
  grasps still need one, :meth:`BestGrasps.polish` runs the Levenberg-Marquardt polish on those that are still not
  feasible and keeps it where it helps. Placement keeps its own rule (the first candidate that holds in physics).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from synergrasp.generate.closing import approach, open_hand_approach
from synergrasp.generate.problem import GraspProblem
from synergrasp.generate.solver import solve
from synergrasp.generate.trials import Trials
from synergrasp.grasp.contacts import (GraspEvaluation, SignedDistanceObject, hand_surface_points,
                                       points_in_object_frame)
from synergrasp.robots.kinematics import body_poses
from synergrasp.robots.model import RobotModel

DEFAULT_CLEARANCE = 5e-3
"""[m] distance from the object the open hand is backed off to before it approaches."""
SAMPLE_SPACING = 2e-3
"""[m] spacing of the hand's surface samples in the back-off (a covering radius below the clearance)."""
BACK_OFF_ITERATIONS = 60
CHECK_COLUMNS = ("feasible", "epsilon", "volume", "penetration", "contacts")
"""The exact checks' columns a search keeps of each grasp (those of the grasp file)."""


def back_off(hand: RobotModel, obj: SignedDistanceObject, position: np.ndarray, rotation: np.ndarray,
             actuated: np.ndarray, clearance: float = DEFAULT_CLEARANCE, spacing: float = SAMPLE_SPACING
             ) -> tuple[np.ndarray, np.ndarray]:
    """Move hands back along their approach axes until every surface sample is ``clearance`` from the object.

    Args:
        position: (B, 3) [m], rotation (B, 3, 3): root poses ``T_object_root``; actuated (B, na) [rad] (held).
        clearance: [m] the least signed distance of the hand's surface samples at the end.
        spacing: [m] spacing of the surface samples (a point of the hand may be up to about half of it closer).

    Returns:
        the backed-off positions (B, 3) [m] and the distance moved (B,) [m] (0 where already clear).
    """
    samples = hand_surface_points(hand, spacing)
    poses = body_poses(hand, hand.joints_from_actuated(actuated))
    body_position = np.einsum("bij,bnj->bni", rotation, poses.position)
    body_rotation = np.einsum("bij,bnjk->bnik", rotation, poses.rotation)
    offsets = points_in_object_frame(body_position, body_rotation, samples.body, samples.local)
    direction = open_hand_approach(hand, rotation)
    moved = np.zeros(len(position))
    # A sample's signed distance falls by at most the distance moved since it was last measured (1-Lipschitz), so a
    # sample whose last value less that move is >= clearance can be neither short of the clearance nor the smallest
    # of a hand that is: only the others are measured again. Every step is then the same as measuring every sample
    # every time, at a fraction of the cost (most samples are far from the object most of the time).
    known = obj.signed_distance(offsets + position[:, None, :])  # (B, P) [m] each sample's last measured value
    known_at = np.zeros_like(known)  # (B, P) [m] the back-off at that measurement
    smallest = known.min(axis=1)
    active = np.ones(len(position), dtype=bool)
    for iteration in range(BACK_OFF_ITERATIONS):
        rows = np.flatnonzero(active)
        if rows.size == 0:
            break
        if iteration > 0:
            candidate = known[rows] - (moved[rows, None] - known_at[rows]) < clearance
            row, sample = np.nonzero(candidate)  # row-major: grouped by row
            hands = rows[row]
            points = offsets[hands, sample] + (position[hands] - moved[hands, None] * direction[hands])
            sd = obj.signed_distance(points)
            known[hands, sample], known_at[hands, sample] = sd, moved[hands]
            counts = np.count_nonzero(candidate, axis=1)
            some = counts > 0
            smallest[rows] = np.inf  # no sample can be short of the clearance: done
            if sd.size:
                first = np.concatenate([[0], np.cumsum(counts)[:-1]])[some]
                smallest[rows[some]] = np.minimum.reduceat(sd, first)
        short = clearance - smallest[rows]
        active[rows] = short > 0
        moved[rows] += np.maximum(short, 0.0)
    return position - moved[:, None] * direction, moved


def approach_clear(problem: GraspProblem, cached: SignedDistanceObject, position: np.ndarray, rotation: np.ndarray,
                   opened: np.ndarray, aim: np.ndarray, clearance: float = DEFAULT_CLEARANCE,
                   spacing: float = SAMPLE_SPACING) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Open hands (root poses (B, 3) [m], (B, 3, 3), actuated (B, na) [rad]) backed off until ``clearance`` from
    the object (:func:`back_off` on ``cached``), then approached toward ``aim`` (B, 3) [m] until the first contact.

    Returns the stopped root positions (B, 3) [m], the geoms' witness points (B, G, 3) and the back-off (B,) [m].
    """
    start, backed = back_off(problem.hand, cached, position, rotation, opened, clearance, spacing)
    stopped, witness = approach(problem, Trials(start, rotation, opened, aim))
    return stopped, witness, backed


def better(new: GraspEvaluation, feasible: np.ndarray, epsilon: np.ndarray) -> np.ndarray:
    """(B,) bool: ``new`` passes more of the exact checks than grasps with ``feasible`` (B,) and ``epsilon`` (B,):
    feasible first, then the larger epsilon."""
    return (new.feasible & ~feasible) | ((new.feasible == feasible) & (new.epsilon > epsilon))


@dataclass(eq=False)
class BestGrasps:
    """The best attempt so far of each of N grasps: root pose ``position`` (N, 3) [m], ``rotation`` (N, 3, 3),
    ``actuated`` (N, na) [rad], the geoms' ``witness`` points (N, G, 3), its exact ``checks`` (:data:`CHECK_COLUMNS`,
    (N,) each) and ``extra`` per-grasp arrays that go with an attempt (its start pose, its back-off, its roll).
    The arrays are updated in place."""

    position: np.ndarray
    rotation: np.ndarray
    actuated: np.ndarray
    witness: np.ndarray
    checks: dict[str, np.ndarray]
    extra: dict[str, np.ndarray] = field(default_factory=dict)

    @classmethod
    def of(cls, position: np.ndarray, rotation: np.ndarray, actuated: np.ndarray, witness: np.ndarray,
           checks: GraspEvaluation, **extra: np.ndarray) -> BestGrasps:
        """The first attempt of every grasp, as the best so far."""
        return cls(position, rotation, actuated, witness, {name: getattr(checks, name) for name in CHECK_COLUMNS},
                   dict(extra))

    def __len__(self) -> int:
        return len(self.position)

    def pending(self, target_epsilon: float = 0.0) -> np.ndarray:
        """Indices of the grasps not yet feasible with an epsilon of at least ``target_epsilon``."""
        return np.flatnonzero(~(self.checks["feasible"] & (self.checks["epsilon"] >= target_epsilon)))

    def offer(self, rows: np.ndarray, checks: GraspEvaluation, position: np.ndarray, rotation: np.ndarray,
              actuated: np.ndarray, witness: np.ndarray | None = None, **extra: np.ndarray) -> np.ndarray:
        """Attempts of grasps ``rows`` (B,) (poses, actuated, their ``checks``; ``witness`` None keeps the old
        points; ``extra`` arrays (B, ...)); each replaces its grasp's best where it is :func:`better`. Returns the
        (B,) bool mask of those kept."""
        keep = better(checks, self.checks["feasible"][rows], self.checks["epsilon"][rows])
        target = rows[keep]
        self.position[target], self.rotation[target], self.actuated[target] = position[keep], rotation[keep], \
            actuated[keep]
        if witness is not None:
            self.witness[target] = witness[keep]
        for name in CHECK_COLUMNS:
            self.checks[name][target] = getattr(checks, name)[keep]
        for name, values in extra.items():
            self.extra[name][target] = values[keep]
        return keep

    def polish(self, problem: GraspProblem, check: Callable[[np.ndarray, np.ndarray, np.ndarray], GraspEvaluation],
               iterations: int) -> tuple[np.ndarray, np.ndarray]:
        """A Levenberg-Marquardt polish (:func:`~synergrasp.generate.solver.solve`, at most ``iterations``) of the
        grasps that are not feasible, from their best attempt; ``check(position, rotation, actuated)`` gives the
        exact checks of its result, kept where it is better. Returns the iterations each grasp ran (N,) and the
        (N,) bool mask of the polished grasps kept."""
        ran, kept = np.zeros(len(self), dtype=np.int64), np.zeros(len(self), dtype=bool)
        pending = np.flatnonzero(~self.checks["feasible"])
        if pending.size == 0 or iterations == 0:
            return ran, kept
        solution = solve(problem, self.position[pending], self.rotation[pending], self.actuated[pending],
                         iterations=iterations, witness=self.witness[pending])
        keep = self.offer(pending, check(solution.position, solution.rotation, solution.actuated),
                          solution.position, solution.rotation, solution.actuated)
        ran[pending] = solution.iterations
        kept[pending[keep]] = True
        return ran, kept
