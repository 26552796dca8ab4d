"""Paper 2's synthesis protocol as a run: start poses around the object (:func:`initial_poses`), a grasp model's
batched synthesis, the exact checks of every final grasp, and the grasp set that the grasp file stores; the
synthesis result read back from such a set.

The object centre of the protocol is the centre of the object's bounding box (the sphere of start points "englobes
the object"); the palm point and approach axis come from the hand's palm site at ``q = 0``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from synergrasp._validation import attribute_numbers, check_fits_in_memory, check_int, check_positive
from synergrasp.errors import FileFormatError, InvalidParameterError
from synergrasp.grasp.contacts import Tolerances, evaluate_grasps
from synergrasp.grasp.record import GraspSet
from synergrasp.graspable.features import joint_feature_names, pose_features, synergy_feature_names
from synergrasp.graspable.model import GraspModel
from synergrasp.graspable.paper import PAPER_START_RADIUS, PAPER_TRIALS
from synergrasp.graspable.protocol import initial_poses
from synergrasp.graspable.synthesis import SynthesisOptions, SynthesisResult
from synergrasp.robots.kinematics import site_poses
from synergrasp.robots.model import RobotModel
from synergrasp.sim.dexgraspbench import benchmark_postures

CHECK_CHUNK = 64  # grasps per call of the exact checks (progress granularity)
TRIAL_BYTES = 16384
"""[bytes] held per synthesis trial, over-estimated (start pose, ascent state, its path when recorded, the grasp
row): what bounds a run's trial count to the machine's memory before anything is allocated."""

# Attributes of a synthesized grasp file that the evaluation reads back.
CENTER_POSITIONS_ATTR = "gmm_center_positions_m"  # (3K,) the (K, 3) [m] position part of the GMM centres, row-major
TIME_PER_TRIAL_ATTR = "time_per_trial_ms"
SYNTHESIS_COLUMNS = ("log_likelihood", "reached", "iterations", "init_position", "init_rotation")
FALLBACK_COLUMN = "fallback_iterations"
INIT_JOINTS_COLUMN = "init_joints"
PATH_COLUMN = "path_position"
_TOLERANCE_PREFIX = "tolerance_"


def palm_frame(hand: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    """The hand's approach axis (3,) [-] and palm point (3,) [m] in its root body's frame, at ``q = 0``."""
    if hand.palm_site is None or hand.approach_axis is None:
        raise InvalidParameterError(f"The hand must have a palm site and approach axis. Got {hand.name!r} without.")
    pose = site_poses(hand, np.zeros((1, hand.nj)), [hand.palm_site])
    rotation = pose.rotation[0, 0]
    return rotation @ np.asarray(hand.approach_axis, dtype=np.float64), pose.position[0, 0].copy()


def object_center(obj: Any) -> np.ndarray:
    """(3,) [m] the centre of the object's bounding box, object frame: the protocol's centre."""
    return np.asarray(obj.aabb.center, dtype=np.float64)


def tolerances_from_attrs(attrs: Mapping[str, Any]) -> Tolerances:
    """The :class:`Tolerances` a grasp file's attributes name (``tolerance_*``, from :meth:`Tolerances.attrs`);
    missing ones take their defaults."""
    defaults = Tolerances()
    values = {}
    for field in dataclasses.fields(Tolerances):
        key = _TOLERANCE_PREFIX + field.name
        if key in attrs:
            kind = int if isinstance(getattr(defaults, field.name), int) else float
            values[field.name] = kind(attribute_numbers(key, attrs[key], kind))
    return Tolerances(**values)


@dataclass(frozen=True, eq=False)
class SynthesisRun:
    """A synthesis batch: the raw result, the grasp set for the grasp file, and the timing.

    time_per_trial_ms: [ms] wall time of the batched synthesis over the number of trials (exact checks excluded).
    """

    result: SynthesisResult
    grasps: GraspSet
    time_per_trial_ms: float
    refined: Any = None
    """:class:`synergrasp.generate.refine.RefinedGrasps` when the run was refined, else None."""


def synthesize_grasps(
    model: GraspModel,
    hand: RobotModel,
    obj: Any,
    *,
    hand_name: str,
    object_name: str,
    n_trials: int = PAPER_TRIALS,
    radius: float = PAPER_START_RADIUS,
    seed: int = 0,
    options: SynthesisOptions = SynthesisOptions(),
    record_path: bool = False,
    tolerances: Tolerances | None = None,
    on_checked: Callable[[int], None] | None = None,
    refine: bool = False,
    refine_options: Mapping[str, Any] | None = None,
) -> SynthesisRun:
    """Paper 2's synthesis protocol on ``model`` for ``hand`` and the object ``obj``, exact checks included.

    n_trials start poses: palm points uniform in the ball of ``radius`` [m] around :func:`object_center`, the palm
    facing the centre, a uniform roll (seed ``seed``). The model synthesizes with ``options`` (the synergy model's
    ascent, the baseline's projection). Every final grasp gets the exact checks (:func:`exact_checks`,
    ``tolerances``), ``on_checked(n)`` called after each chunk.
    The grasp set has the required columns, ``log_likelihood``, ``reached``, ``iterations``, ``init_position``,
    ``init_rotation``, ``synergies`` (synergy method), extra columns ``fallback_iterations``, ``init_joints``
    (start posture, (N, nj) [rad]) and with ``record_path`` ``path_position`` (N, T + 1, 3) [m]; its attrs hold
    the tolerances, the protocol, the timing and the GMM centres' positions (for the evaluation table).
    With ``refine`` every synthesized preshape is refined into a grasp in contact
    (:func:`synergrasp.generate.refine.refine_grasp_set`): the required columns are the refined grasps', the
    preshapes are kept in the extra columns ``preshape_position``, ``preshape_rotation``, ``preshape_joints``, the
    synthesis columns stay the preshapes'. ``refine_options`` are passed on to
    :func:`synergrasp.generate.refine.refine_grasps` (e.g. ``target_epsilon``).
    """
    count = check_fits_in_memory("n_trials", check_int("n_trials", n_trials, minimum=1), TRIAL_BYTES)
    ball_radius = check_positive("radius", radius)
    seed = check_int("seed", seed, minimum=0)
    tolerances = tolerances or Tolerances()
    if model.n_joints_ != hand.nj:
        raise InvalidParameterError(
            f"The model must have the hand's {hand.nj} joints. Got a model of {model.n_joints_} joints.")
    approach_axis, palm_offset = palm_frame(hand)
    centre = object_center(obj)
    init_position, init_rotation = initial_poses(count, approach_axis, palm_offset, ball_radius, centre, seed)

    start = time.perf_counter()
    result = model.synthesize(init_position, init_rotation, center=centre, options=options, record_path=record_path)
    elapsed = time.perf_counter() - start
    checks = exact_checks(hand, obj, result.position, result.rotation, result.joints, tolerances, on_checked)
    extra = {FALLBACK_COLUMN: result.fallback_iterations, INIT_JOINTS_COLUMN: model.start_joints(result)}
    if result.path is not None:
        extra[PATH_COLUMN] = result.path_position
    attrs: dict[str, Any] = {
        **tolerances.attrs(),
        "friction": tolerances.friction,
        "cone_edges": tolerances.cone_edges,
        "method": model.method,
        "trials": count,
        "radius_m": ball_radius,
        "seed": seed,
        "center_m": centre,
        "threshold": float(model.space_.threshold_),
        "n_components": int(model.space_.n_components_),
        CENTER_POSITIONS_ATTR: model.component_positions().reshape(-1),
        TIME_PER_TRIAL_ATTR: 1e3 * elapsed / count,
        "synthesis_time_s": elapsed,
    }
    attrs.update(model.synthesis_attrs(options))
    grasps = benchmark_postures(hand, GraspSet(
        hand=hand_name,
        object=object_name,
        joint_names=hand.joint_names,
        position=result.position,
        rotation=result.rotation,
        joints=result.joints,
        **checks,
        synergies=result.synergies,
        init_position=result.init_position,
        init_rotation=result.init_rotation,
        iterations=result.iterations,
        log_likelihood=result.log_likelihood,
        reached=result.reached,
        extra=extra,
        attrs=attrs,
    ))
    run = SynthesisRun(result=result, grasps=grasps, time_per_trial_ms=attrs[TIME_PER_TRIAL_ATTR])
    return refine_run(run, hand, obj, tolerances=tolerances, **dict(refine_options or {})) if refine else run


def refine_run(run: SynthesisRun, hand: RobotModel, obj: Any, **options: Any) -> SynthesisRun:
    """``run`` with its synthesized preshapes refined into grasps in contact
    (:func:`synergrasp.generate.refine.refine_grasp_set`; ``options`` go to
    :func:`synergrasp.generate.refine.refine_grasps`, e.g. ``target_epsilon``, ``tolerances``, ``progress``)."""
    from synergrasp.generate.refine import refine_grasp_set  # the generator is not needed otherwise

    grasps, refined = refine_grasp_set(run.grasps, hand, obj, **options)
    return dataclasses.replace(run, grasps=grasps, refined=refined)


def exact_checks(hand: RobotModel, obj: Any, position: np.ndarray, rotation: np.ndarray, joints: np.ndarray,
                 tolerances: Tolerances, on_checked: Callable[[int], None] | None = None) -> dict[str, np.ndarray]:
    """The exact-check columns (``feasible``, ``epsilon``, ``volume``, ``penetration``, ``contacts``) of grasps
    (position (N, 3) [m], rotation (N, 3, 3), joints (N, nj) [rad]) by :func:`evaluate_grasps` in chunks of
    :data:`CHECK_CHUNK`, ``on_checked(n)`` after each."""
    checks = []
    for first in range(0, len(position), CHECK_CHUNK):
        rows = slice(first, first + CHECK_CHUNK)
        checks.append(evaluate_grasps(hand, obj, position[rows], rotation[rows], joints[rows], tolerances))
        if on_checked is not None:
            on_checked(len(position[rows]))
    return {name: np.concatenate([getattr(check, name) for check in checks])
            for name in ("feasible", "epsilon", "volume", "penetration", "contacts")}


def is_synthesized(grasps: GraspSet) -> bool:
    """Whether a grasp set comes from synthesis (it has a ``log_likelihood`` column)."""
    return grasps.log_likelihood is not None


def synthesis_result_from_grasps(grasps: GraspSet) -> SynthesisResult:
    """The :class:`SynthesisResult` a synthesized grasp set stores (features rebuilt from pose and posture).

    For a refined set the result is that of the synthesized preshapes (columns ``preshape_*``), not of the grasps
    they were refined into, so the paper's metrics measure the synthesis itself.
    Raises :class:`FileFormatError` when a synthesis column is missing.
    """
    missing = [name for name in SYNTHESIS_COLUMNS if getattr(grasps, name) is None]
    if missing:
        raise FileFormatError(f"a synthesized grasp set needs the columns {', '.join(missing)}")
    position = grasps.extra.get("preshape_position", grasps.position)
    rotation = grasps.extra.get("preshape_rotation", grasps.rotation)
    joints = grasps.extra.get("preshape_joints", grasps.joints)
    if grasps.synergies is not None:
        posture, names = grasps.synergies, synergy_feature_names(grasps.synergies.shape[1])
    else:
        posture, names = joints, joint_feature_names(grasps.joint_names)
    return SynthesisResult(
        position=position,
        rotation=rotation,
        joints=joints,
        synergies=grasps.synergies,
        log_likelihood=grasps.log_likelihood,
        reached=grasps.reached,
        iterations=grasps.iterations,
        fallback_iterations=np.asarray(grasps.extra.get(FALLBACK_COLUMN, np.zeros(len(grasps), dtype=np.int64))),
        init_position=grasps.init_position,
        init_rotation=grasps.init_rotation,
        features=np.concatenate([pose_features(position, rotation), posture], axis=1),
        feature_names=names,
        path=None,
    )
