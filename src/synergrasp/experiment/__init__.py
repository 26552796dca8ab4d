"""Paper 1's reach-to-grasp experiment in MuJoCo: the LWR 4+ with the SVH at a table, the planner from the networks'
output to the palm's path and the hand target, one reach-to-grasp (reach, approach, close, lift, hold), and the
10-grasp experiment with and without the synergy-space hand correction.

* :mod:`~synergrasp.experiment.scene`: :func:`table_scene`.
* :mod:`~synergrasp.experiment.planner`: :func:`plan_grasp`, :func:`lift_trajectory`.
* :mod:`~synergrasp.experiment.reach`: :func:`reach_to_grasp`, :func:`run_reach`, :class:`ReachSimulation`.
* :mod:`~synergrasp.experiment.paper1`: :data:`PAPER1_GRASPS`, :func:`run_experiment`.
"""

from synergrasp.experiment.paper1 import (PAPER1_GRASPS, ExperimentGrasp, ExperimentResult, run_experiment,
                                          seen_in_training, training_objects)
from synergrasp.experiment.planner import GraspPlan, PlanSettings, lift_trajectory, plan_grasp
from synergrasp.experiment.reach import (OBJECT_XY, ROBOT, ReachOptions, ReachResult, ReachSimulation,
                                         reach_scene, reach_to_grasp, run_reach)
from synergrasp.experiment.scene import TableScene, rest_height, table_scene

__all__ = [
    "OBJECT_XY", "PAPER1_GRASPS", "ROBOT", "ExperimentGrasp", "ExperimentResult", "GraspPlan",
    "PlanSettings", "ReachOptions", "ReachResult", "ReachSimulation", "TableScene", "lift_trajectory", "plan_grasp",
    "reach_scene", "reach_to_grasp", "rest_height", "run_experiment", "run_reach", "seen_in_training",
    "table_scene", "training_objects",
]
