"""Learning a grasp model from a grasp set: paper 2's synergy model or the GMM + GMR baseline, and what the fitted
model reports (:class:`LearnSummary`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from synergrasp._validation import check_choice, check_int
from synergrasp.errors import InvalidParameterError
from synergrasp.grasp.record import INTERRUPTED_ATTR, TESTED_COLUMN, GraspSet
from synergrasp.graspable.model import METHODS, SYNERGY_METHOD, GMRGraspModel, GraspModel, SynergyGraspModel
from synergrasp.graspable.paper import DEFAULT_COMPONENT_RANGE, PAPER_SYNERGIES, TRAINING_ROWS
from synergrasp.graspable.space import CRITERIA, SEARCHES, GraspableSpace
from synergrasp.progress import ProgressCallback
from synergrasp.synergy import SynergyBasis


def training_rows(grasps: GraspSet, rows: str = "feasible") -> GraspSet:
    """The rows of ``grasps`` a model learns from (:data:`TRAINING_ROWS`); InvalidParameterError when there are none,
    or for ``"held"`` when the set has no physics verdicts."""
    check_choice("rows", rows, TRAINING_ROWS)
    if rows == "held" and grasps.success is None:
        raise InvalidParameterError("The grasp set must have physics verdicts (run synergrasp validate) to learn from "
                                    "its held rows. Got a set without a 'success' column instead.")
    if rows == "held" and grasps.attrs.get(INTERRUPTED_ATTR):
        tested = int(np.count_nonzero(grasps.extra.get(TESTED_COLUMN, np.zeros(0, dtype=bool))))
        raise InvalidParameterError(f"The grasp set's physics verdicts are those of an interrupted validation ({tested} "
                                    f"of {len(grasps)} grasps tested): run synergrasp validate on it again to test "
                                    "the rest before learning from its held rows.")
    mask = {"feasible": grasps.feasible, "held": grasps.success}.get(rows, slice(None))
    chosen = grasps.select(mask)
    if len(chosen) == 0:
        raise InvalidParameterError(f"The grasp set must have {rows} rows to learn from. Got 0 of {len(grasps)} "
                                    "instead.")
    return chosen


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
    rows: str = "feasible",
    synergy_basis: SynergyBasis | None = None,
) -> GraspModel:
    """Fit paper 2's model (``method="synergy"``) or the GMM + GMR baseline (``"gmr"``) to the feasible grasps.

    grasps: the grasp set (hand poses in the object frame); only its ``rows`` are used (:func:`training_rows`:
    ``"feasible"`` by our exact checks, the default; ``"held"`` in its last physics test; ``"all"``).
    n_synergies: synergies kept (synergy method only). n_components: ``"auto"`` (BIC over ``component_range``,
    inclusive) or a fixed K. criterion: ``"standard"`` or ``"paper"`` BIC (both curves are computed).
    workers: processes of the BIC sweep (None: all cores). progress: ``progress(done, total)`` after each mixture of
    the BIC sweep. synergy_basis: a fitted basis to keep as it is (one over many objects' grasps of the hand,
    :func:`synergrasp.pipeline.dataset.build_dataset`) instead of fitting one to these grasps (``n_synergies`` does
    not apply).
    Raises :class:`InvalidParameterError` when there are no such rows.
    """
    check_choice("method", method, METHODS)
    check_choice("criterion", criterion, CRITERIA)
    check_choice("search", search, SEARCHES)
    training = training_rows(grasps, rows)
    space = GraspableSpace(n_components=n_components, component_range=tuple(component_range), criterion=criterion,
                           search=search, random_state=random_state, workers=workers)
    if method == SYNERGY_METHOD:
        if synergy_basis is None:
            synergies = SynergyBasis(n_synergies=check_int("n_synergies", n_synergies, minimum=1))
        else:
            synergies = synergy_basis
        return SynergyGraspModel(synergies=synergies, space=space, prefit_synergies=synergy_basis is not None).fit(
            training.position, training.rotation, training.joints, progress=progress)
    return GMRGraspModel(space=space).fit(training.position, training.rotation, training.joints,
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
    return LearnSummary(
        method=model.method,
        n_components=int(space.n_components_),
        criterion=f"{space.criterion} BIC" if swept else "fixed",
        n_components_by_criterion=dict(space.n_components_by_criterion_) if swept else {},
        explained_variance_ratio=model.explained_variance_ratio_,
        threshold=float(space.threshold_),
    )
