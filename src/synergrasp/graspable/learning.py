"""Learning a grasp model from a grasp set: paper 2's synergy model or the GMM + GMR baseline, and what the fitted
model reports (:class:`LearnSummary`)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from synergrasp._validation import check_choice, check_int
from synergrasp.errors import InvalidParameterError
from synergrasp.grasp.record import GraspSet
from synergrasp.graspable.model import METHODS, SYNERGY_METHOD, GMRGraspModel, GraspModel, SynergyGraspModel
from synergrasp.graspable.paper import DEFAULT_COMPONENT_RANGE, PAPER_SYNERGIES
from synergrasp.graspable.space import CRITERIA, SEARCHES, GraspableSpace
from synergrasp.progress import ProgressCallback
from synergrasp.synergy import SynergyBasis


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
    return LearnSummary(
        method=model.method,
        n_components=int(space.n_components_),
        criterion=f"{space.criterion} BIC" if swept else "fixed",
        n_components_by_criterion=dict(space.n_components_by_criterion_) if swept else {},
        explained_variance_ratio=model.explained_variance_ratio_,
        threshold=float(space.threshold_),
    )
