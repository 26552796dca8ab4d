"""Glue between grasp sets, fitted grasp models, model files' data and the paper-2 tables (no file access here).

* :func:`learn_grasp_model`: a fitted :class:`SynergyGraspModel` or :class:`GMRGraspModel` from the *feasible* rows
  of a :class:`~synergrasp.grasp.record.GraspSet`.
* :func:`model_to_data` / :func:`model_from_data`: a fitted model to and from :class:`~synergrasp.io.ModelData`, what
  :func:`synergrasp.io.write_model` and :func:`synergrasp.io.read_model` store.
* :func:`synthesize_grasps`: paper 2's protocol (starts uniform in a ball around the object centre, the palm facing
  it), batched synthesis, the exact checks of every final grasp, as a :class:`GraspSet` ready for the grasp file.
* :func:`synthesis_table` / :func:`generation_table`: the evaluation tables of a synthesized or a generated grasp set.
* :func:`position_projection`: the graspable space projected on two hand-position axes (paper 2, Figs. 4b and 6): its
  exact marginal :func:`position_marginal_log_likelihood` on a grid.

The object centre of the protocol is the centre of the object's bounding box (the sphere of start points "englobes
the object"); the palm point and approach axis come from the hand's palm site at ``q = 0``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from synergrasp._validation import as_batch, check_choice, check_int, check_positive
from synergrasp.errors import FileFormatError, InvalidParameterError
from synergrasp.grasp.contacts import Tolerances, evaluate_grasps
from synergrasp.grasp.record import GraspSet
from synergrasp.graspable.features import (
    POSITION_COLUMNS,
    joint_feature_names,
    pose_features,
    synergy_feature_names,
)
from synergrasp.graspable.model import (
    GMR_METHOD,
    METHODS,
    SYNERGY_METHOD,
    GMRGraspModel,
    SynergyGraspModel,
    model_from_arrays,
)
from synergrasp.graspable.protocol import PAPER_START_RADIUS, initial_poses, synthesis_metrics
from synergrasp.graspable.space import CRITERIA, SEARCHES, GraspableSpace, training_threshold
from synergrasp.graspable.synthesis import AscentOptions, SynthesisResult
from synergrasp.io.model import GMMArrays, ModelData, PCAArrays
from synergrasp.progress import ProgressCallback
from synergrasp.robots.kinematics import site_poses
from synergrasp.robots.model import RobotModel
from synergrasp.synergy import SynergyBasis

GraspModel = SynergyGraspModel | GMRGraspModel

PAPER_SYNERGIES = 3  # paper 2 keeps three synergies for the Barrett hand
PAPER_TRIALS = 100  # paper 2, section V
DEFAULT_COMPONENT_RANGE = (1, 30)
CHECK_CHUNK = 64  # grasps per call of the exact checks (progress granularity)

# Attributes of a synthesized grasp file that the evaluation reads back.
CENTER_POSITIONS_ATTR = "gmm_center_positions_m"  # (3K,) the (K, 3) [m] position part of the GMM centres, row-major
TIME_PER_TRIAL_ATTR = "time_per_trial_ms"
SYNTHESIS_COLUMNS = ("log_likelihood", "reached", "iterations", "init_position", "init_rotation")
FALLBACK_COLUMN = "fallback_iterations"
INIT_JOINTS_COLUMN = "init_joints"
PATH_COLUMN = "path_position"
_TOLERANCE_PREFIX = "tolerance_"


# ----------------------------------------------------------------------------------------------------- learning
def learn_grasp_model(
    grasps: GraspSet,
    *,
    method: str = SYNERGY_METHOD,
    n_synergies: int = PAPER_SYNERGIES,
    n_components: int | str = "auto",
    criterion: str = "standard",
    component_range: tuple[int, int] = DEFAULT_COMPONENT_RANGE,
    search: str = "grid",
    random_state: int | None = 0,
    workers: int | None = None,
    progress: ProgressCallback | None = None,
) -> GraspModel:
    """Fit paper 2's model (``method="synergy"``) or the GMM + GMR baseline (``"gmr"``) to the feasible grasps.

    grasps: the grasp set; only rows with ``feasible`` True are used (hand poses in the object frame).
    n_synergies: synergies kept (synergy method only). n_components: ``"auto"`` (BIC over ``component_range``,
    inclusive) or a fixed K. criterion: ``"standard"`` or ``"paper"`` BIC (both curves are computed).
    workers: processes of the BIC sweep (None: all cores). progress: ``progress(done, total)`` after each mixture of
    the BIC sweep.
    Raises :class:`InvalidParameterError` when no row is feasible.
    """
    check_choice("method", method, METHODS)
    check_choice("criterion", criterion, CRITERIA)
    check_choice("search", search, SEARCHES)
    feasible = grasps.select(grasps.feasible)
    if len(feasible) == 0:
        raise InvalidParameterError(
            f"The grasp set must have feasible rows to learn from. Got 0 of {len(grasps)} rows feasible instead."
        )
    space = GraspableSpace(n_components=n_components, component_range=tuple(component_range), criterion=criterion,
                           search=search, random_state=random_state, workers=workers)
    if method == SYNERGY_METHOD:
        synergies = SynergyBasis(n_synergies=check_int("n_synergies", n_synergies, minimum=1))
        return SynergyGraspModel(synergies=synergies, space=space).fit(
            feasible.position, feasible.rotation, feasible.joints, progress=progress)
    return GMRGraspModel(space=space).fit(feasible.position, feasible.rotation, feasible.joints,
                                          joint_names=grasps.joint_names, progress=progress)


@dataclass(frozen=True)
class LearnSummary:
    """What a fitted model reports: K and which criterion chose it, both criteria's picks, the synergies' variance.

    n_components_by_criterion is empty for a fixed K; explained_variance_ratio (ns,) [-] is empty for ``"gmr"``.
    """

    method: str
    n_components: int
    criterion: str
    n_components_by_criterion: dict[str, int]
    explained_variance_ratio: tuple[float, ...]
    threshold: float

    def as_dict(self) -> dict[str, Any]:
        """The summary as plain data, with the cumulative explained variance."""
        data = dataclasses.asdict(self)
        data["explained_variance_cumulative"] = float(sum(self.explained_variance_ratio))
        return data


def learn_summary(model: GraspModel) -> LearnSummary:
    """The :class:`LearnSummary` of a fitted model."""
    space = model.space_
    swept = hasattr(space, "bic_n_components_") and len(space.bic_n_components_) > 1
    ratio = tuple(float(v) for v in model.synergies_.explained_variance_ratio_) if model.method == SYNERGY_METHOD \
        else ()
    return LearnSummary(
        method=model.method,
        n_components=int(space.n_components_),
        criterion=f"{space.criterion} BIC" if swept else "fixed",
        n_components_by_criterion=dict(space.n_components_by_criterion_) if swept else {},
        explained_variance_ratio=ratio,
        threshold=float(space.threshold_),
    )


# ----------------------------------------------------------------------------------------------- model file data
def model_to_data(
    model: GraspModel,
    *,
    hand: str,
    object: str,
    joint_names: Sequence[str],
    attrs: Mapping[str, Any] | None = None,
) -> ModelData:
    """The model file's content of a fitted model: groups ``pca`` (synergy method), ``gmm``, ``bic``; datasets
    ``threshold``, ``feature_offset``, ``feature_scale``, ``feature_names``, ``joint_names``; attributes ``method``,
    ``hand``, ``object``, ``n_components``, ``bic_criterion`` and ``attrs``."""
    arrays = model.to_arrays()
    groups: dict[str, dict[str, np.ndarray]] = {}
    stored_attrs: dict[str, Any] = {"n_components": int(model.space_.n_components_)}
    if "bic" in arrays:
        bic = dict(arrays["bic"])
        stored_attrs["bic_criterion"] = str(bic.pop("criterion"))
        groups["bic"] = bic
    return ModelData(
        method=model.method,
        hand=hand,
        object=object,
        feature_names=tuple(str(name) for name in arrays["feature_names"]),
        gmm=GMMArrays(**arrays["gmm"]),
        joint_names=tuple(joint_names),
        pca=PCAArrays(**arrays["pca"]) if "pca" in arrays else None,
        threshold=float(arrays["threshold"]),
        feature_offset=arrays["feature_offset"],
        feature_scale=arrays["feature_scale"],
        groups=groups,
        attrs={**stored_attrs, **dict(attrs or {})},
    )


def model_from_data(data: ModelData) -> GraspModel:
    """Rebuild the fitted model a model file holds (inverse of :func:`model_to_data`).

    Raises :class:`FileFormatError` when the data lack what the method needs.
    """
    if data.threshold is None:
        raise FileFormatError("the model has no 'threshold'")
    arrays: dict[str, Any] = {
        "method": data.method,
        "gmm": {name: getattr(data.gmm, name) for name in ("weights", "means", "covariances")},
        "threshold": data.threshold,
        "feature_names": data.feature_names,
    }
    for name in ("feature_offset", "feature_scale"):
        if getattr(data, name) is not None:
            arrays[name] = getattr(data, name)
    if data.pca is not None:
        arrays["pca"] = {name: getattr(data.pca, name) for name in PCAArrays.__dataclass_fields__}
    if "bic" in data.groups:
        bic = data.groups["bic"]
        missing = [name for name in ("n_components", "standard", "paper") if name not in bic]
        if missing:
            raise FileFormatError(f"the model's 'bic' group lacks {', '.join(missing)}")
        arrays["bic"] = {**bic, "criterion": str(data.attrs.get("bic_criterion", "standard"))}
    model = model_from_arrays(arrays)
    if data.joint_names and model.method == SYNERGY_METHOD and model.synergies_.n_joints_ != len(data.joint_names):
        raise FileFormatError(f"the model's synergies have {model.synergies_.n_joints_} joints but it names "
                              f"{len(data.joint_names)}")
    return model


# ---------------------------------------------------------------------------------------------------- synthesis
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
            values[field.name] = kind(attrs[key])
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
    options: AscentOptions = AscentOptions(),
    projection_radius: float = 0.0,
    record_path: bool = False,
    tolerances: Tolerances | None = None,
    on_checked: Callable[[int], None] | None = None,
    refine: bool = False,
    refine_options: Mapping[str, Any] | None = None,
) -> SynthesisRun:
    """Paper 2's synthesis protocol on ``model`` for ``hand`` and the object ``obj``, exact checks included.

    n_trials start poses: palm points uniform in the ball of ``radius`` [m] around :func:`object_center`, the palm
    facing the centre, a uniform roll (seed ``seed``). Synergy models ascend the likelihood with ``options``; the
    baseline projects with ``projection_radius``. Every final grasp gets the exact checks (:func:`evaluate_grasps`,
    ``tolerances``) in chunks of :data:`CHECK_CHUNK`, ``on_checked(n)`` called after each.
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
    count = check_int("n_trials", n_trials, minimum=1)
    ball_radius = check_positive("radius", radius)
    seed = check_int("seed", seed, minimum=0)
    tolerances = tolerances or Tolerances()
    if model.method == SYNERGY_METHOD and model.synergies_.n_joints_ != hand.nj:
        raise InvalidParameterError(
            f"The model must have the hand's {hand.nj} joints. Got a model of {model.synergies_.n_joints_} joints.")
    approach_axis, palm_offset = palm_frame(hand)
    centre = object_center(obj)
    init_position, init_rotation = initial_poses(count, approach_axis, palm_offset, ball_radius, centre, seed)

    start = time.perf_counter()
    if model.method == SYNERGY_METHOD:
        result = model.synthesize(init_position, init_rotation, center=centre, options=options,
                                  record_path=record_path)
    else:
        result = model.synthesize(init_position, init_rotation, projection_radius=projection_radius,
                                  record_path=record_path)
    elapsed = time.perf_counter() - start
    if result.joints.shape[1] != hand.nj:
        raise InvalidParameterError(
            f"The model must have the hand's {hand.nj} joints. Got a model of {result.joints.shape[1]} joints.")

    checks = []
    for first in range(0, count, CHECK_CHUNK):
        rows = slice(first, first + CHECK_CHUNK)
        checks.append(evaluate_grasps(hand, obj, result.position[rows], result.rotation[rows], result.joints[rows],
                                      tolerances))
        if on_checked is not None:
            on_checked(len(result.position[rows]))

    def joined(name: str) -> np.ndarray:
        return np.concatenate([getattr(check, name) for check in checks])

    extra = {FALLBACK_COLUMN: result.fallback_iterations, INIT_JOINTS_COLUMN: _start_joints(model, result)}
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
    if model.method == SYNERGY_METHOD:
        attrs.update({f"ascent_{name}": value for name, value in dataclasses.asdict(options).items()})
    else:
        attrs["projection_radius"] = float(projection_radius)
    grasps = GraspSet(
        hand=hand_name,
        object=object_name,
        joint_names=hand.joint_names,
        position=result.position,
        rotation=result.rotation,
        joints=result.joints,
        feasible=joined("feasible"),
        epsilon=joined("epsilon"),
        volume=joined("volume"),
        penetration=joined("penetration"),
        contacts=joined("contacts"),
        synergies=result.synergies,
        init_position=result.init_position,
        init_rotation=result.init_rotation,
        iterations=result.iterations,
        log_likelihood=result.log_likelihood,
        reached=result.reached,
        extra=extra,
        attrs=attrs,
    )
    run = SynthesisRun(result=result, grasps=grasps, time_per_trial_ms=attrs[TIME_PER_TRIAL_ATTR])
    return refine_run(run, hand, obj, tolerances=tolerances, **dict(refine_options or {})) if refine else run


def refine_run(run: SynthesisRun, hand: RobotModel, obj: Any, **options: Any) -> SynthesisRun:
    """``run`` with its synthesized preshapes refined into grasps in contact
    (:func:`synergrasp.generate.refine.refine_grasp_set`; ``options`` go to
    :func:`synergrasp.generate.refine.refine_grasps`, e.g. ``target_epsilon``, ``tolerances``, ``progress``)."""
    from synergrasp.generate.refine import refine_grasp_set  # the generator is not needed otherwise

    grasps, refined = refine_grasp_set(run.grasps, hand, obj, **options)
    return dataclasses.replace(run, grasps=grasps, refined=refined)


def _start_joints(model: GraspModel, result: SynthesisResult) -> np.ndarray:
    """(trials, nj) [rad] the start postures: the mean posture (synergy method), or the first path row's joints,
    else the final joints (the baseline keeps no start posture of its own)."""
    if model.method == SYNERGY_METHOD:
        return np.repeat(model.synergies_.mean_[None], result.trials, axis=0)
    if result.path is not None:
        return result.path[:, 0, 9:].copy()
    return result.joints.copy()


# --------------------------------------------------------------------------------------------------- evaluation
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


def exact_check_fractions(grasps: GraspSet, hand: RobotModel) -> dict[str, float]:
    """Fractions of rows passing each exact check, with the tolerances of ``grasps.attrs``: ``feasible_fraction``,
    ``penetration_ok_fraction``, ``contacts_ok_fraction``, ``epsilon_positive_fraction``."""
    tolerances = tolerances_from_attrs(grasps.attrs)
    count = max(len(grasps), 1)
    passed = {
        "feasible_fraction": grasps.feasible,
        "penetration_ok_fraction": grasps.penetration <= tolerances.penetration,
        "contacts_ok_fraction": grasps.contacts >= tolerances.contacts_required(hand),
        "epsilon_positive_fraction": grasps.epsilon > 0,
    }
    return {name: int(np.count_nonzero(mask)) / count for name, mask in passed.items()}


def synthesis_table(grasps: GraspSet, hand: RobotModel) -> dict[str, Any]:
    """Paper 2's table of a synthesized grasp set: trials, reached, iterations_mean/min/max, time_per_trial_ms,
    kinematically_feasible (joints within ``hand``'s limits), distance_init_final_m and
    distance_init_nearest_center_m (each ``{"mean", "std"}`` [m]), and the exact-check fractions."""
    if CENTER_POSITIONS_ATTR not in grasps.attrs:
        raise FileFormatError(f"a synthesized grasp set needs the attribute {CENTER_POSITIONS_ATTR!r}")
    centres = np.asarray(grasps.attrs[CENTER_POSITIONS_ATTR], dtype=np.float64)
    if centres.ndim != 1 or centres.size == 0 or centres.size % 3:
        raise FileFormatError(f"attribute {CENTER_POSITIONS_ATTR!r} must hold 3 K values, got {centres.size}")
    metrics = synthesis_metrics(synthesis_result_from_grasps(grasps), centres.reshape(-1, 3), hand.joint_lower,
                                hand.joint_upper)
    time_per_trial = grasps.attrs.get(TIME_PER_TRIAL_ATTR)
    return {
        "kind": "synthesis",
        "method": str(grasps.attrs.get("method", SYNERGY_METHOD if grasps.synergies is not None else GMR_METHOD)),
        "trials": metrics.trials,
        "reached": metrics.reached,
        "iterations_mean": metrics.iterations_mean,
        "iterations_min": metrics.iterations_min,
        "iterations_max": metrics.iterations_max,
        "time_per_trial_ms": None if time_per_trial is None else float(time_per_trial),
        "kinematically_feasible": metrics.kinematically_feasible,
        "distance_init_final_m": {"mean": metrics.distance_init_final_m_mean,
                                  "std": metrics.distance_init_final_m_std},
        "distance_init_nearest_center_m": {"mean": metrics.distance_init_nearest_center_m_mean,
                                           "std": metrics.distance_init_nearest_center_m_std},
        **exact_check_fractions(grasps, hand),
    }


def _statistics(values: np.ndarray) -> dict[str, float | None]:
    if values.size == 0:
        return {"mean": None, "std": None, "min": None, "max": None}
    return {"mean": float(values.mean()), "std": float(values.std()), "min": float(values.min()),
            "max": float(values.max())}


def generation_table(grasps: GraspSet, hand: RobotModel) -> dict[str, Any]:
    """The table of a generated grasp set: trials, feasible (count and fraction), the exact-check fractions, and
    statistics (mean, std, min, max) of epsilon and volume over the feasible rows, of contacts and penetration [m]
    over every row."""
    feasible = grasps.feasible
    return {
        "kind": "generation",
        "trials": len(grasps),
        "feasible": int(np.count_nonzero(feasible)),
        **exact_check_fractions(grasps, hand),
        "epsilon_feasible": _statistics(grasps.epsilon[feasible]),
        "volume_feasible": _statistics(grasps.volume[feasible]),
        "contacts": _statistics(grasps.contacts.astype(np.float64)),
        "penetration_m": _statistics(grasps.penetration),
    }


def evaluation_table(grasps: GraspSet, hand: RobotModel) -> dict[str, Any]:
    """:func:`synthesis_table` for a synthesized grasp set, :func:`generation_table` otherwise."""
    return synthesis_table(grasps, hand) if is_synthesized(grasps) else generation_table(grasps, hand)


def recheck_grasps(grasps: GraspSet, hand: RobotModel, obj: Any,
                   on_checked: Callable[[int], None] | None = None) -> GraspSet:
    """``grasps`` with the exact-check columns recomputed by :func:`evaluate_grasps` (tolerances from its attrs)."""
    tolerances = tolerances_from_attrs(grasps.attrs)
    checks = []
    for first in range(0, len(grasps), CHECK_CHUNK):
        rows = slice(first, first + CHECK_CHUNK)
        checks.append(evaluate_grasps(hand, obj, grasps.position[rows], grasps.rotation[rows], grasps.joints[rows],
                                      tolerances))
        if on_checked is not None:
            on_checked(len(grasps.position[rows]))
    if not checks:
        return grasps
    columns = {name: np.concatenate([getattr(c, name) for c in checks])
               for name in ("feasible", "epsilon", "volume", "penetration", "contacts")}
    return dataclasses.replace(grasps, **columns)


# --------------------------------------------------------------------------------- graspable-space projection
AXES = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True, eq=False)
class PositionProjection:
    """The graspable space's marginal over two hand-position axes, on a grid (object frame).

    axes: the two axis names, e.g. ("x", "z"). u: (nu,) [m], v: (nv,) [m] the grid's coordinates along them.
    log_likelihood: (nv, nu) natural-log marginal likelihood in model coordinates (rows follow v).
    centers: (K, 2) [m] the GMM centres' positions along the two axes.
    level: the log-likelihood above which lie (1 - quantile) of the training grasps' positions, or None: the
    projection of the graspable space (paper 2's red area).
    """

    axes: tuple[str, str]
    u: np.ndarray
    v: np.ndarray
    log_likelihood: np.ndarray
    centers: np.ndarray
    level: float | None


def _position_marginal(model: GraspModel, axes: tuple[str, str]):
    """The mixture's marginal over two position axes, and those columns' offset and scale (model coordinates)."""
    if len(axes) != 2 or any(a not in AXES for a in axes) or axes[0] == axes[1]:
        raise InvalidParameterError(
            f"The 'axes' parameter must be two distinct of 'x', 'y', 'z'. Got {axes!r} instead.")
    space = model.space_
    columns = np.arange(9)[POSITION_COLUMNS][[AXES[a] for a in axes]]
    return space.density_.marginal(columns), space.feature_offset_[columns], space.feature_scale_[columns]


def position_marginal_log_likelihood(model: GraspModel, axes: tuple[str, str], points: np.ndarray) -> np.ndarray:
    """Natural-log marginal likelihood (N,) (model coordinates) of hand positions ``points`` (N, 2) [m] along
    ``axes`` (e.g. ("x", "z")), the other position axis and every other feature integrated out."""
    marginal, offset, scale = _position_marginal(model, axes)
    values, _ = as_batch("points", points, (2,))
    return marginal.log_likelihood((values - offset) / scale)


def position_projection(
    model: GraspModel,
    axes: tuple[str, str] = ("x", "z"),
    *,
    bounds: np.ndarray | None = None,
    resolution: int = 120,
    training_position: np.ndarray | None = None,
    quantile: float | None = None,
) -> PositionProjection:
    """:func:`position_marginal_log_likelihood` on a ``resolution`` x ``resolution`` grid.

    bounds: (2, 2) [m] ``[[u_min, u_max], [v_min, v_max]]``; default: the centres' range widened by 3 standard
    deviations of their position marginals. training_position: optional (N, 3) [m] training hand positions, whose
    marginal log-likelihoods' ``quantile`` (default: the model's threshold quantile) gives ``level``.
    """
    size = check_int("resolution", resolution, minimum=2)
    marginal, offset, scale = _position_marginal(model, tuple(axes))
    centers = marginal.means * scale + offset
    if bounds is None:
        spread = 3.0 * np.sqrt(np.diagonal(marginal.covariances, axis1=1, axis2=2)) * scale
        box = np.stack([(centers - spread).min(axis=0), (centers + spread).max(axis=0)], axis=1)
    else:
        box, _ = as_batch("bounds", bounds, (2,))
        if box.shape != (2, 2) or np.any(box[:, 1] <= box[:, 0]):
            raise InvalidParameterError(f"The 'bounds' parameter must be [[u_min, u_max], [v_min, v_max]] with "
                                        f"min < max. Got {box.tolist()} instead.")
    u, v = np.linspace(*box[0], size), np.linspace(*box[1], size)
    grid = np.stack(np.meshgrid(u, v), axis=-1).reshape(-1, 2)
    log_p = position_marginal_log_likelihood(model, axes, grid).reshape(size, size)
    level = None
    if training_position is not None:
        positions, _ = as_batch("training_position", training_position, (3,))
        fraction = model.space_.threshold_quantile if quantile is None else check_positive("quantile", quantile)
        projected = positions[:, [AXES[a] for a in axes]]
        level = training_threshold(position_marginal_log_likelihood(model, axes, projected), fraction)
    return PositionProjection(axes=tuple(axes), u=u, v=v, log_likelihood=log_p, centers=centers, level=level)
