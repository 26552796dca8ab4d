"""From the networks' output to the reach-to-grasp plan: the palm pose in the world (eqs. 5-8, object frame to
world), the pre-grasp backed off along the approach axis, the three trajectory segments and the hand target.

Segments (each a straight line with angle-axis orientation, quintic time law, eqs. 9-12):

1. *reach*: from the palm's start pose to the pre-grasp, ``approach_distance`` behind the grasp along the palm's
   approach axis (so the open hand does not sweep through the object), the grasp orientation reached there;
2. *approach*: pre-grasp to grasp and on by ``overreach`` along the approach axis, orientation held (a guarded
   approach stops at the first contact: when the mapped grasp leaves the palm short of the object, the hand still
   reaches it);
3. *lift*: straight up by ``lift`` after the hand has closed.

Durations follow from peak Cartesian speeds (:func:`synergrasp.control.trajectory.quintic_duration`), never below
``min_duration``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from synergrasp._validation import as_batch, check_positive
from synergrasp.control.trajectory import PoseTrajectory, quintic_duration
from synergrasp.ensemble.grasp_networks import GraspPrediction
from synergrasp.spatial import quat_to_matrix, rotation_angle


@dataclass(frozen=True)
class PlanSettings:
    """Distances [m], speeds [m/s, rad/s] and durations [s] of a reach-to-grasp plan.

    Attributes:
        approach_distance: pre-grasp back-off along the approach axis.
        overreach: how far the approach path goes on past the grasp along the approach axis.
        reach_speed, turn_speed: peak palm speed and angular speed of the reach.
        approach_speed: peak palm speed of the approach.
        lift: lift height; lift_speed: its peak speed.
        min_duration: shortest segment.
    """

    approach_distance: float = 0.12
    overreach: float = 0.06
    reach_speed: float = 0.3
    turn_speed: float = 1.0
    approach_speed: float = 0.1
    lift: float = 0.10
    lift_speed: float = 0.12
    min_duration: float = 0.5

    def __post_init__(self) -> None:
        check_positive("approach_distance", self.approach_distance, allow_zero=True)
        check_positive("overreach", self.overreach, allow_zero=True)
        check_positive("lift", self.lift, allow_zero=True)
        for name in ("reach_speed", "turn_speed", "approach_speed", "lift_speed", "min_duration"):
            check_positive(name, getattr(self, name))


@dataclass(frozen=True)
class GraspPlan:
    """A planned reach-to-grasp, world frame.

    Attributes:
        palm_position: (3,) [m], palm_rotation: (3, 3): ``T_world_palm`` of the grasp (the networks' output).
        pregrasp_position: (3,) [m] the palm at the pre-grasp (same orientation); approach_end: (3,) [m] where the
            approach path ends, ``overreach`` past the grasp.
        approach: (3,) unit approach direction in the world.
        synergies: (ns,) the networks' hand synergy coefficients; motors: (nu,) [rad] their SVH motor target.
        reach, approach_path, lift: the three trajectory segments.
    """

    palm_position: np.ndarray
    palm_rotation: np.ndarray
    pregrasp_position: np.ndarray
    approach_end: np.ndarray
    approach: np.ndarray
    synergies: np.ndarray
    motors: np.ndarray
    reach: PoseTrajectory
    approach_path: PoseTrajectory
    lift: PoseTrajectory


def _duration(settings: PlanSettings, length: float, speed: float, angle: float = 0.0) -> float:
    return max(settings.min_duration, quintic_duration(length, speed), quintic_duration(angle, settings.turn_speed))


def plan_grasp(prediction: GraspPrediction, object_position: object, object_rotation: object,
               start_position: object, start_rotation: object, approach_axis: object,
               settings: PlanSettings | None = None) -> GraspPlan:
    """Plan the grasp ``prediction`` of an object at ``T_world_object`` from the palm's start pose.

    Args:
        prediction: the networks' grasp (palm pose in the object frame, hand synergies and motors).
        object_position: (3,) [m], object_rotation: (3, 3): ``T_world_object``.
        start_position: (3,) [m], start_rotation: (3, 3): ``T_world_palm`` where the reach starts.
        approach_axis: (3,) the approach direction in the palm frame (the hand's sidecar ``approach_axis``).
        settings: distances and speeds (default :class:`PlanSettings`()).
    """
    settings = settings or PlanSettings()
    p_o, _ = as_batch("object_position", object_position, (3,))
    R_o, _ = as_batch("object_rotation", object_rotation, (3, 3))
    p_s, _ = as_batch("start_position", start_position, (3,))
    R_s, _ = as_batch("start_rotation", start_rotation, (3, 3))
    axis, _ = as_batch("approach_axis", approach_axis, (3,))
    palm_rotation = R_o[0] @ quat_to_matrix(prediction.palm_quaternion)
    palm_position = p_o[0] + R_o[0] @ prediction.palm_position
    approach = palm_rotation @ (axis[0] / np.linalg.norm(axis[0]))
    pregrasp = palm_position - settings.approach_distance * approach
    reach_duration = _duration(settings, float(np.linalg.norm(pregrasp - p_s[0])), settings.reach_speed,
                               float(rotation_angle(R_s[0], palm_rotation)))
    reach = PoseTrajectory.between(p_s[0], R_s[0], pregrasp, palm_rotation, reach_duration)
    approach_end = palm_position + settings.overreach * approach
    approach_path = PoseTrajectory.between(pregrasp, palm_rotation, approach_end, palm_rotation,
                                           _duration(settings, settings.approach_distance + settings.overreach,
                                                     settings.approach_speed))
    return GraspPlan(palm_position, palm_rotation, pregrasp, approach_end, approach, np.array(prediction.hand_synergies),
                     np.array(prediction.motors), reach, approach_path,
                     lift_trajectory(palm_position, palm_rotation, settings))


def lift_trajectory(position: object, rotation: object, settings: PlanSettings | None = None) -> PoseTrajectory:
    """The lift from the palm pose ``T_world_palm`` (position (3,) [m], rotation (3, 3)): up by ``settings.lift``
    along world +z, orientation held."""
    settings = settings or PlanSettings()
    p, _ = as_batch("position", position, (3,))
    return PoseTrajectory.between(p[0], rotation, p[0] + np.array([0.0, 0.0, settings.lift]), rotation,
                                  _duration(settings, settings.lift, settings.lift_speed))
