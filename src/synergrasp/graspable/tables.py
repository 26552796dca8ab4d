"""The evaluation tables of a grasp set: paper 2's synthesis table, the generation table, the exact-check fractions,
and the exact checks done again."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from synergrasp._validation import attribute_numbers
from synergrasp.errors import FileFormatError
from synergrasp.grasp.record import GraspSet
from synergrasp.graspable.model import GMR_METHOD, SYNERGY_METHOD
from synergrasp.graspable.protocol import synthesis_metrics
from synergrasp.graspable.synthesis_run import (CENTER_POSITIONS_ATTR, TIME_PER_TRIAL_ATTR, exact_checks,
                                                is_synthesized, synthesis_result_from_grasps, tolerances_from_attrs)
from synergrasp.robots.model import RobotModel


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
    centres = attribute_numbers(CENTER_POSITIONS_ATTR, grasps.attrs[CENTER_POSITIONS_ATTR])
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
        "time_per_trial_ms": None if time_per_trial is None else float(attribute_numbers(TIME_PER_TRIAL_ATTR,
                                                                                          time_per_trial)),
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
    if len(grasps) == 0:
        return grasps
    columns = exact_checks(hand, obj, grasps.position, grasps.rotation, grasps.joints,
                           tolerances_from_attrs(grasps.attrs), on_checked)
    return dataclasses.replace(grasps, **columns)
