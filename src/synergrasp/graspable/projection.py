"""The graspable space projected on two hand-position axes (paper 2, Figs. 4b and 6): its exact marginal on a grid."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synergrasp._validation import as_batch, check_int, check_positive
from synergrasp.errors import InvalidParameterError
from synergrasp.graspable.features import POSITION_COLUMNS
from synergrasp.graspable.model import GraspModel
from synergrasp.graspable.space import training_threshold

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
