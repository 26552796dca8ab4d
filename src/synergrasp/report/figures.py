"""Paper 2's figures (matplotlib, PNG): synergies, BIC curves, hand positions, the graspable-space projection,
synthesis paths, and grids of grasp renders.

Every ``*_figure`` function takes data (fitted models, arrays, grasp sets, a hand and an object), draws nothing it
has to compute beyond calling the library, and returns a :class:`matplotlib.figure.Figure` (no pyplot state);
:func:`save_figure` writes it atomically. A figure of ``figsize`` (w, h) [in] saved at ``dpi`` is a PNG of
``(round(w * dpi), round(h * dpi))`` pixels.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from synergrasp.atomic import atomic_path
from synergrasp.errors import InvalidParameterError
from synergrasp.grasp.record import GraspSet
from synergrasp.graspable.projection import AXES, PositionProjection
from synergrasp.graspable.synthesis_run import INIT_JOINTS_COLUMN
from synergrasp.graspable.space import GraspableSpace
from synergrasp.sim.render import GraspRenderer
from synergrasp.synergy import SynergyBasis

DPI = 100
PAPER_LAMBDAS = (-1.0, 0.0, 1.0)  # paper 2, Fig. 2: lambda from -1 to +1 [rad along a unit synergy]
_LOG_LIKELIHOOD_RANGE = 20.0  # the projection's colour scale spans this many nats below its maximum
_GRASPABLE_COLOUR = "#d62728"
_CENTRE_COLOUR = "#ffd21f"


def save_figure(figure: Figure, path: str | Path, dpi: int = DPI) -> Path:
    """Write ``figure`` as a PNG at ``dpi``, atomically (no half-written file); return the path."""
    path = Path(path)
    with atomic_path(path) as temporary:
        figure.savefig(temporary, format="png", dpi=dpi)
    return path


# --------------------------------------------------------------------------------------------------- renders
def _image_grid(images: Sequence[Sequence[np.ndarray]], titles: Sequence[Sequence[str]], suptitle: str,
                row_labels: Sequence[str] = (), cell_inches: float = 2.4) -> Figure:
    """A figure of RGB images (rows x columns), each with a title, no axes."""
    rows, columns = len(images), max(len(row) for row in images)
    height, width = images[0][0].shape[:2]
    figure = Figure(figsize=(cell_inches * columns, cell_inches * rows * height / width + 0.6), layout="constrained")
    figure.suptitle(suptitle)
    axes = figure.subplots(rows, columns, squeeze=False)
    for r in range(rows):
        for c in range(columns):
            ax = axes[r][c]
            ax.set_xticks([])
            ax.set_yticks([])
            for spine in ax.spines.values():
                spine.set_visible(False)
            if c < len(images[r]):
                ax.imshow(images[r][c])
                ax.set_title(titles[r][c], fontsize=9)
            if c == 0 and r < len(row_labels):
                ax.set_ylabel(row_labels[r])
    return figure


def synergy_joints(synergies: SynergyBasis, lambdas: Sequence[float] = PAPER_LAMBDAS,
                   n_synergies: int = 3) -> np.ndarray:
    """Postures ``q_mean + lambda e_j`` (n_synergies, n_lambdas, nj) [rad] of paper 2's Fig. 2."""
    count = min(n_synergies, synergies.components_.shape[0])
    steps = np.asarray(lambdas, dtype=np.float64)
    return synergies.mean_ + steps[None, :, None] * synergies.components_[:count, None, :]


def synergy_figure(hand, synergies: SynergyBasis, *, lambdas: Sequence[float] = PAPER_LAMBDAS,
                   n_synergies: int = 3, image_size: tuple[int, int] = (320, 240), azimuth: float = 135.0,
                   elevation: float = -25.0) -> Figure:
    """Paper 2's Fig. 2: the hand alone at ``q_mean + lambda e_j`` (rows j = 1..n_synergies, columns lambda).

    Postures outside the joint limits are clipped to them for the render (the title says so).
    image_size: (width, height) [px] of each render.
    """
    postures = synergy_joints(synergies, lambdas, n_synergies)
    images, titles = [], []
    with GraspRenderer(hand, None, width=image_size[0], height=image_size[1], azimuth=azimuth,
                       elevation=elevation) as renderer:
        for j, row in enumerate(postures):
            images.append([])
            titles.append([])
            for step, q in zip(lambdas, row):
                clipped = np.clip(q, hand.joint_lower, hand.joint_upper)
                images[-1].append(renderer.render(clipped))
                note = " (clipped)" if np.any(clipped != q) else ""
                titles[-1].append(f"synergy {j + 1}, \u03bb = {step:+g}{note}")
    return _image_grid(images, titles, "Hand synergies: q_mean + \u03bb e_j")


def grasp_grid_figure(hand, obj, grasps: GraspSet, indices: Sequence[int], *, columns: int = 4,
                      initial: bool = False, image_size: tuple[int, int] = (320, 240), azimuth: float = 135.0,
                      elevation: float = -25.0, title: str | None = None) -> Figure:
    """Renders (hand + object) of the grasps ``indices`` of ``grasps``, ``columns`` per row.

    initial: paper 2's Fig. 5 layout: for each row of grasps, first the start poses (``init_position``,
    ``init_rotation`` and the ``init_joints`` column, else the final joints), then the final grasps.
    """
    chosen = [int(i) for i in indices]
    if initial and (grasps.init_position is None or grasps.init_rotation is None):
        raise InvalidParameterError("initial=True needs the init_position and init_rotation columns")
    start_joints = grasps.extra.get(INIT_JOINTS_COLUMN, grasps.joints)

    images, titles, labels = [], [], []
    with GraspRenderer(hand, obj, width=image_size[0], height=image_size[1], azimuth=azimuth,
                       elevation=elevation) as renderer:
        for first in range(0, len(chosen), columns):
            group = chosen[first : first + columns]
            if initial:
                images.append([renderer.render(start_joints[i], grasps.init_position[i], grasps.init_rotation[i])
                               for i in group])
                titles.append([f"#{i} start" for i in group])
                labels.append("start")
            images.append([renderer.render(grasps.joints[i], grasps.position[i], grasps.rotation[i]) for i in group])
            titles.append([_grasp_title(grasps, i) for i in group])
            labels.append("final" if initial else "")
    return _image_grid(images, titles, title or f"Grasps of {grasps.hand} on {grasps.object}",
                       row_labels=labels if initial else ())


def _grasp_title(grasps: GraspSet, index: int) -> str:
    verdict = "feasible" if grasps.feasible[index] else "infeasible"
    if grasps.reached is not None:
        verdict += ", reached" if grasps.reached[index] else ", not reached"
    return f"#{index} {verdict}, \u03b5 = {grasps.epsilon[index]:.3f}"


# ------------------------------------------------------------------------------------------------------ plots
def bic_figure(space: GraspableSpace, figsize: tuple[float, float] = (8.0, 3.6)) -> Figure:
    """Paper 2's Fig. 3: both BIC curves against K (left: standard, right: the paper's), each criterion's minimum
    marked, and the K the model chose (its criterion) as a star and a dashed line."""
    if not hasattr(space, "bic_n_components_"):
        raise InvalidParameterError("the graspable space has no BIC curves (it was fitted with a fixed K)")
    figure = Figure(figsize=figsize, layout="constrained")
    figure.suptitle(f"Number of Gaussians by BIC: K = {space.n_components_} ({space.criterion} criterion)")
    counts = space.bic_n_components_
    curves = (("standard", space.bic_standard_, "BIC = -2 ln L + p ln n (p free parameters)"),
              ("paper", space.bic_paper_, "BIC = -2 ln L + K ln n (paper 2)"))
    for ax, (name, values, label) in zip(figure.subplots(1, 2), curves):
        ax.plot(counts, values, "o-", color="#1f77b4", markersize=3, label=label)
        best = space.n_components_by_criterion_[name]
        ax.plot([best], [values[counts == best][0]], "v", color="#2ca02c", markersize=9,
                label=f"minimum: K = {best}")
        if name == space.criterion:
            ax.axvline(space.n_components_, color=_GRASPABLE_COLOUR, linestyle="--", linewidth=1)
            ax.plot([space.n_components_], [values[counts == space.n_components_][0]], "*",
                    color=_GRASPABLE_COLOUR, markersize=13, label=f"chosen: K = {space.n_components_}")
        ax.set_xlabel("number of Gaussian components K")
        ax.set_ylabel("BIC [-]")
        ax.set_title(f"{name} BIC")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return figure


def _equal_3d(ax, points: np.ndarray) -> None:
    low, high = points.min(axis=0), points.max(axis=0)
    ax.set_box_aspect(np.maximum(high - low, 1e-6))


def grasp_positions_figure(position: np.ndarray, surface_points: np.ndarray | None = None, *,
                           figsize: tuple[float, float] = (5.5, 5.5), title: str | None = None) -> Figure:
    """Paper 2's Fig. 4a: hand positions (N, 3) [m] (red) around the object's surface points (M, 3) [m] (grey),
    object frame, equal aspect."""
    import mpl_toolkits.mplot3d  # noqa: F401  (registers the 3-D projection)

    positions = np.asarray(position, dtype=np.float64).reshape(-1, 3)
    figure = Figure(figsize=figsize, layout="constrained")
    ax = figure.add_subplot(projection="3d")
    everything = positions
    if surface_points is not None:
        surface = np.asarray(surface_points, dtype=np.float64).reshape(-1, 3)
        ax.scatter(*surface.T, s=2, color="0.55", alpha=0.5, label="object surface")
        everything = np.concatenate([positions, surface])
    ax.scatter(*positions.T, s=4, color=_GRASPABLE_COLOUR, alpha=0.7, label=f"hand positions ({len(positions)})")
    _equal_3d(ax, everything)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title(title or "Hand positions of the feasible grasps (object frame)")
    ax.legend(fontsize=8, loc="upper left")
    return figure


def _projection_axes(figure: Figure, projection: PositionProjection, object_points: np.ndarray | None,
                     show_graspable: bool = True):
    """One axes with the projection's log-likelihood, its graspable region, the centres and the object outline."""
    ax = figure.add_subplot()
    peak = float(projection.log_likelihood.max())
    image = ax.pcolormesh(projection.u, projection.v, projection.log_likelihood, shading="auto", cmap="Greys",
                          vmin=peak - _LOG_LIKELIHOOD_RANGE, vmax=peak, rasterized=True)
    figure.colorbar(image, ax=ax, label="marginal ln p (model coordinates)", shrink=0.8)
    if show_graspable and projection.level is not None and projection.level < peak:
        ax.contourf(projection.u, projection.v, projection.log_likelihood, levels=[projection.level, np.inf],
                    colors=[_GRASPABLE_COLOUR], alpha=0.45)
        ax.contour(projection.u, projection.v, projection.log_likelihood, levels=[projection.level],
                   colors=[_GRASPABLE_COLOUR], linewidths=1.0)
    if object_points is not None:
        columns = [AXES[a] for a in projection.axes]
        points = np.asarray(object_points, dtype=np.float64).reshape(-1, 3)[:, columns]
        ax.scatter(*points.T, s=1, color="#1f77b4", alpha=0.35, label="object")
    ax.scatter(*projection.centers.T, marker="*", s=140, color=_CENTRE_COLOUR, edgecolors="k", linewidths=0.6,
               label="Gaussian centres", zorder=5)
    ax.set_xlim(projection.u[0], projection.u[-1])
    ax.set_ylim(projection.v[0], projection.v[-1])
    ax.set_aspect("equal")
    ax.set_xlabel(f"hand position {projection.axes[0]} [m]")
    ax.set_ylabel(f"hand position {projection.axes[1]} [m]")
    return ax


def graspable_space_figure(projection: PositionProjection, object_points: np.ndarray | None = None, *,
                           figsize: tuple[float, float] = (6.4, 5.0)) -> Figure:
    """Paper 2's Fig. 4b: the graspable space projected on two hand-position axes (marginal log-likelihood; red:
    above the level that 99 % of the training positions reach), the Gaussian centres as stars, the object's
    surface points (M, 3) [m] projected for reference."""
    figure = Figure(figsize=figsize, layout="constrained")
    ax = _projection_axes(figure, projection, object_points)
    ax.set_title(f"Graspable space projected on hand position ({projection.axes[0]}, {projection.axes[1]})")
    ax.legend(fontsize=8, loc="upper right")
    return figure


def synthesis_paths_figure(projection: PositionProjection, path_position: np.ndarray,
                           reached: np.ndarray | None = None, object_points: np.ndarray | None = None, *,
                           figsize: tuple[float, float] = (6.4, 5.0)) -> Figure:
    """Paper 2's Fig. 6: synthesis paths (trials, T + 1, 3) [m] from start (circle) to final grasp (square, filled
    when ``reached`` (trials,) bool) over the graspable-space projection."""
    paths = np.asarray(path_position, dtype=np.float64)
    if paths.ndim != 3 or paths.shape[2] != 3:
        raise InvalidParameterError(f"path_position must have shape (trials, T + 1, 3), got {paths.shape}")
    reached = np.ones(len(paths), dtype=bool) if reached is None else np.asarray(reached, dtype=bool)
    columns = [AXES[a] for a in projection.axes]
    figure = Figure(figsize=figsize, layout="constrained")
    ax = _projection_axes(figure, projection, object_points)
    for path, ok in zip(paths[:, :, columns], reached):
        ax.plot(*path.T, color="#1f77b4", linewidth=0.9, alpha=0.8)
        ax.plot(*path[0], "o", color="#1f77b4", markersize=4)
        ax.plot(*path[-1], "s", markersize=5, markeredgecolor="k",
                color="#2ca02c" if ok else "none")
    # Keep every path in view: starts may lie outside the projection's grid (blank there).
    ends = np.concatenate([paths[:, :, columns].reshape(-1, 2), [[projection.u[0], projection.v[0]],
                                                                 [projection.u[-1], projection.v[-1]]]])
    margin = 0.03 * (ends.max(axis=0) - ends.min(axis=0))
    ax.set_xlim(ends[:, 0].min() - margin[0], ends[:, 0].max() + margin[0])
    ax.set_ylim(ends[:, 1].min() - margin[1], ends[:, 1].max() + margin[1])
    ax.plot([], [], "o-", color="#1f77b4", markersize=4, label="start and path")
    ax.plot([], [], "s", color="#2ca02c", markeredgecolor="k", label="final grasp (reached)")
    ax.set_title(f"Synthesis paths in hand position ({len(paths)} trials)")
    ax.legend(fontsize=8, loc="best", framealpha=0.8)
    return figure
