"""Paper 1's experiment (section 4): 10 reach-to-grasps, 5 cylinders and 5 spheres, power and precision grasps, some
objects inside the training set and some never seen, each run with the synergy-space hand control and again closing
straight to the networks' target (no correction).

Whether an object was seen in training: the model file stores its training objects (files written before it did
not: then they come from the robot grasp database the model was trained on when it is given, else from the default
synthetic demonstration plan (:func:`synergrasp.demonstration.synthetic.demonstration_plan`, what
``synergrasp demonstrate`` records), less the model's held-out objects). Objects are compared by their network
inputs (sizes), not by spelling.

The runs are independent: ``run_experiment(..., workers=N)`` spreads them over N processes, each building its own
MuJoCo scene from the object spec (MuJoCo objects do not pickle). The records come in the input order and are those
of a run in one process to the last bit (tested).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from synergrasp._validation import check_int
from synergrasp.ensemble.grasp_networks import GraspNetworks, spec_features
from synergrasp.experiment.reach import ReachOptions, ReachResult, reach_scene, run_reach
from synergrasp.parallel import run_tasks
from synergrasp.progress import ProgressCallback

PAPER1_GRASPS: tuple[tuple[str, str], ...] = (
    ("cylinder:diameter=0.0561,height=0.225655", "power"),
    ("cylinder:diameter=0.0372,height=0.233194", "precision"),
    ("cylinder:diameter=0.05,height=0.2", "power"),
    ("cylinder:diameter=0.04,height=0.18", "precision"),
    ("cylinder:diameter=0.065,height=0.21", "power"),
    ("sphere:diameter=0.0615", "power"),
    ("sphere:diameter=0.0684", "precision"),
    ("sphere:diameter=0.05", "precision"),
    ("sphere:diameter=0.07", "power"),
    ("sphere:diameter=0.08", "precision"),
)
"""The 10 grasps: (object spec, grasp type). The first two of each family are objects of the default demonstration
plan (seen in training unless the model held them out); the others are sizes the plan does not hold."""

SIZE_TOLERANCE = 1e-5
"""[m] two objects are the same when their network size inputs agree to within this."""


@dataclass(frozen=True)
class ExperimentGrasp:
    """One grasp of the experiment.

    Attributes:
        object, grasp: spec and grasp type; seen_in_training: the object's sizes were among the training inputs.
        palm_error_m [m], palm_error_rad [rad]: the palm's pose error on arrival (run with correction).
        success: lifted and held with the synergy-space control; success_without_correction: closing straight to
        the networks' target. object_rise, object_rise_without_correction: the object's rise at the end [m].
    """

    object: str
    grasp: str
    seen_in_training: bool
    palm_error_m: float
    palm_error_rad: float
    success: bool
    success_without_correction: bool
    object_rise: float
    object_rise_without_correction: float


@dataclass(frozen=True)
class ExperimentResult:
    """The experiment's grasps and success rates (fractions in [0, 1])."""

    grasps: tuple[ExperimentGrasp, ...]

    @property
    def success_rate(self) -> float:
        return float(np.mean([g.success for g in self.grasps])) if self.grasps else float("nan")

    @property
    def success_rate_without_correction(self) -> float:
        return float(np.mean([g.success_without_correction for g in self.grasps])) if self.grasps else float("nan")

    def to_dict(self) -> dict:
        """The JSON form: ``success_rate``, ``success_rate_without_correction`` and ``grasps`` (list of records)."""
        return {"success_rate": self.success_rate,
                "success_rate_without_correction": self.success_rate_without_correction,
                "grasps": [asdict(g) for g in self.grasps]}


def training_objects(networks: GraspNetworks, database_specs: Sequence[str] | None = None) -> tuple[str, ...]:
    """The object specs the networks were trained on: those the model stores; for a model that stores none,
    ``database_specs`` (the robot grasp database's ``object_spec`` column; default: the default demonstration plan's
    objects) less the model's held-out objects."""
    if networks.training_objects:
        return tuple(sorted(set(networks.training_objects)))
    if database_specs is None:
        from synergrasp.demonstration.synthetic import demonstration_plan

        database_specs = [task.object_spec for task in demonstration_plan()]
    held = set(networks.held_out.object_spec)
    return tuple(sorted(set(database_specs) - held))


def seen_in_training(spec: str, training: Sequence[str]) -> bool:
    """Whether object ``spec``'s sizes (its network inputs without the grasp bit) match a training object's."""
    family = spec.partition(":")[0].strip()
    sizes = spec_features(spec, "power" if family != "box" else "lateral")[:3]
    return any(s.partition(":")[0].strip() == family
               and np.allclose(spec_features(s, "power" if family != "box" else "lateral")[:3], sizes,
                               atol=SIZE_TOLERANCE, rtol=0.0)
               for s in training)


def _run_one(shared: tuple[GraspNetworks, ReachOptions], spec: str, grasp_type: str, correction: bool,
             render: Path | None) -> ReachResult:
    """One reach-to-grasp in this process (its scene built here) with the ``shared`` networks and options, rendered
    at the end to ``render`` if given."""
    networks, options = shared
    return run_reach(reach_scene(spec, options), networks, spec, grasp_type, correction=correction, options=options,
                     render=render)


def run_experiment(networks: GraspNetworks, grasps: Sequence[tuple[str, str]] = PAPER1_GRASPS, *,
                   database_specs: Sequence[str] | None = None, options: ReachOptions | None = None,
                   progress: ProgressCallback | None = None, workers: int | None = None,
                   renders: Mapping[int, str | Path] | None = None) -> ExperimentResult:
    """Run every (spec, grasp type) of ``grasps`` with and without correction.

    Args:
        networks: the trained networks; database_specs: see :func:`training_objects`.
        options: how each reach runs (default :class:`ReachOptions`()).
        progress: called as ``progress(k, 2 * len(grasps))`` after each finished run.
        workers: processes the runs are spread over (None: all cores; 1 runs here).
        renders: grasp index -> PNG path: the final state of that grasp's run with correction (after the hold) is
            rendered there.
    """
    options = options or ReachOptions()
    renders = {check_int("renders", k, minimum=0, maximum=max(len(grasps) - 1, 0)): Path(v)
               for k, v in (renders or {}).items()}
    training = training_objects(networks, database_specs)
    runs = [(spec, grasp_type, correction, renders.get(k) if correction else None)
            for k, (spec, grasp_type) in enumerate(grasps) for correction in (True, False)]
    results = run_tasks(_run_one, runs, workers=workers, setup_args=(networks, options), progress=progress)
    return experiment_result(grasps, results, training)


class RunOutcome(Protocol):
    """What the experiment keeps of one reach (a :class:`~synergrasp.experiment.reach.ReachResult`, or the
    outcome of a reach over ROS)."""

    palm_error_m: float
    palm_error_rad: float
    success: bool
    object_rise: float


def experiment_result(grasps: Sequence[tuple[str, str]], runs: Sequence[RunOutcome],
                      training: Sequence[str]) -> ExperimentResult:
    """The experiment's records from its ``runs``: per grasp of ``grasps``, the run with correction then the run
    without; ``training``: the training objects' specs (:func:`training_objects`)."""
    records = []
    for k, (spec, grasp_type) in enumerate(grasps):
        with_correction, without = runs[2 * k], runs[2 * k + 1]
        records.append(ExperimentGrasp(spec, grasp_type, seen_in_training(spec, training),
                                       with_correction.palm_error_m, with_correction.palm_error_rad,
                                       with_correction.success, without.success, with_correction.object_rise,
                                       without.object_rise))
    return ExperimentResult(tuple(records))
