"""Paper 1's figures (matplotlib): figure 3, the MSE of each network of the ensembles and of their average, and the
errors of the human-to-robot mapping.

Every ``*_figure`` function takes computed results and returns a :class:`matplotlib.figure.Figure` (no pyplot
state); write it with :func:`synergrasp.report.figures.save_figure`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from synergrasp.ensemble import PAPER_RATIO, NetworkEvaluation

_NETWORK_COLOUR = "#1f77b4"
_ENSEMBLE_COLOUR = "#d62728"


def network_mse_figure(evaluation: NetworkEvaluation, figsize: tuple[float, float] = (10.0, 4.0)) -> Figure:
    """Paper 1, fig. 3: each network's held-out MSE (bars, log scale) and the averaged output's MSE (line), for the
    hand (left) and the arm (right); the dotted line is 1/10 of the best network (paper 1's claimed margin)."""
    figure = Figure(figsize=figsize, layout="constrained")
    axes = figure.subplots(1, 2)
    for ax, part in zip(axes, ("hand", "arm")):
        individual = np.asarray(getattr(evaluation, f"mse_individual_{part}"))
        ensemble = float(getattr(evaluation, f"mse_ensemble_{part}"))
        index = np.arange(1, len(individual) + 1)
        ax.bar(index, individual, color=_NETWORK_COLOUR, label="single networks")
        ax.axhline(ensemble, color=_ENSEMBLE_COLOUR, linewidth=2, label="averaged output")
        ax.axhline(individual.min() / PAPER_RATIO, color="k", linestyle=":", linewidth=1,
                   label=f"best network / {PAPER_RATIO:g}")
        ax.set_yscale("log")
        ax.set_xlabel("network")
        ax.set_ylabel("MSE on held-out objects")
        ratio = individual.min() / ensemble
        ax.set_title(f"{part}: best network / average = {ratio:.2g}")
        ax.legend(fontsize=8)
    figure.suptitle(f"Multiple neural networks: {evaluation.n_rows} held-out grasps of {len(evaluation.objects)} "
                    "objects never seen in training")
    return figure


_MAPPING_PANELS = (
    ("fingertips: mean distance to the human targets [mm]", 1000.0,
     (("motor CLIK", "fingertip_error"), ("synergy CLIK", "synergy_fingertip_error"))),
    ("arm: elbow against the human elbow [mm]", 1000.0,
     (("direct", "elbow_error_direct"), ("human-like", "elbow_error_human_like"))),
    ("arm: swivel angle error [deg]", float(np.rad2deg(1.0)),
     (("direct", "swivel_error_direct"), ("human-like", "swivel_error_human_like"))),
)
"""(title, scale from the column's unit to the shown one, ((label, robot grasp column), ...)) per panel."""


def mapping_error_figure(columns: Mapping[str, np.ndarray], figsize: tuple[float, float] = (10.0, 3.6)) -> Figure:
    """The human-to-robot mapping's errors per demonstration (box plots, points on top): the fingertip distance of
    the motor-space and the synergy-space CLIK, and the arm's elbow and swivel errors of the direct and the
    human-like mapping. ``columns``: a robot grasp database's columns (``RobotGrasps.columns``), per-row errors
    (N,) [m] or [rad]."""
    figure = Figure(figsize=figsize, layout="constrained")
    axes = figure.subplots(1, len(_MAPPING_PANELS))
    for ax, (title, scale, series) in zip(axes, _MAPPING_PANELS):
        values = [scale * np.asarray(columns[name], dtype=np.float64) for _, name in series]
        ax.boxplot(values, showfliers=False)
        for k, v in enumerate(values, start=1):
            jitter = np.linspace(-0.12, 0.12, len(v)) if len(v) > 1 else np.zeros(len(v))
            ax.plot(k + jitter, v, ".", color=_NETWORK_COLOUR, alpha=0.6, markersize=4)
        ax.set_xticks(range(1, len(series) + 1), [label for label, _ in series])
        ax.set_title(title, fontsize=9)
        ax.set_ylim(bottom=0.0)
    figure.suptitle(f"Mapping {len(values[0])} human demonstrations onto the SVH and the LWR")
    return figure
