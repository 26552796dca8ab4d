"""The whole mapping of a demonstration folder onto a robot hand and arm: the robot grasp database of paper 1.

:func:`map_demonstrations` reads the folder's demonstrations (``hand_demonstrations.h5`` and the MVNX files it names,
or a manifest pairing a real session's recordings: :mod:`synergrasp.demonstration.folder`, which refuses pairs whose
palms disagree), maps the fingertips onto the hand (motor CLIK), puts the robot palm where the human palm was (axes by the two hands' ``palm_axes``), turns the palm
of a sphere or cylinder grasp about the object's axis to its group's mean azimuth (:func:`canonical_azimuth`), places
each mapped grasp on its object (:mod:`synergrasp.mapping.placement`: the robot hand finds its own contact and the
grasp is tested in MuJoCo), computes the SVH motor synergies by PCA of the placed grasps that hold and the CLIK in
synergy space, fits the Cartesian arm synergies on the same grasps, and maps each reach onto the arm by both methods.
The result's columns and attrs are those of the robot grasp file (``docs/demonstrations.md``).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from synergrasp.demonstration.folder import read_demonstrations
from synergrasp.demonstration.human_arm import human_hand_model
from synergrasp.demonstration.mvnx import MvnxRecording
from synergrasp.errors import FileFormatError
from synergrasp.io.recording import HandRecording
from synergrasp.io.robot_grasps import RobotGrasps
from synergrasp.mapping.arm import ArmMapping, arm_geometry, human_motion, instrumented_arm, map_arm
from synergrasp.mapping.hand import (digit_reach, fingertip_clik, hand_geometry, palm_to_palm, scale_fingertips,
                                     synergy_clik)
from synergrasp.mapping.placement import place_grasps
from synergrasp.progress import ProgressCallback
from synergrasp.robots import RobotModel, load_robot, site_poses
from synergrasp.spatial import axis_angle_matrix, matrix_to_quat, quat_to_matrix
from synergrasp.synergy import SynergyBasis
from synergrasp.synergy.arm import CartesianSynergies

HAND_SYNERGIES = 3


SYMMETRIC_FAMILIES = ("sphere", "cylinder")
"""Object families symmetric about their z axis: a grasp turned about it is the same grasp."""


def _azimuth(rotation: np.ndarray) -> np.ndarray:
    """(N,) [rad] the azimuth about the object's z axis of palm orientations (N, 3, 3): that of the approach (palm
    z) axis, or of the distal (palm x) axis where the approach is within 60 deg of vertical."""
    approach, distal = rotation[:, :, 2], rotation[:, :, 0]
    axis = np.where((np.hypot(approach[:, 0], approach[:, 1]) > 0.5)[:, None], approach, distal)
    return np.arctan2(axis[:, 1], axis[:, 0])


def canonical_azimuth(family: tuple[str, ...], grasp_type: tuple[str, ...], position: np.ndarray,
                      rotation: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Palm poses ``T_object_palm`` (N, 3) [m], (N, 3, 3) of sphere and cylinder grasps turned about the object's z
    axis to the circular mean azimuth of their (family, grasp type) group; other rows unchanged.

    The object is the same after the turn, so the grasp is too; the turn removes the variation that comes from where
    each subject stood, which the two arm synergies would otherwise have to carry."""
    position, rotation = position.copy(), rotation.copy()
    azimuth = _azimuth(rotation)
    for key in {k for k in zip(family, grasp_type) if k[0] in SYMMETRIC_FAMILIES}:
        rows = np.flatnonzero([(f, t) == key for f, t in zip(family, grasp_type)])
        mean = np.arctan2(np.sin(azimuth[rows]).mean(), np.cos(azimuth[rows]).mean())
        turn = axis_angle_matrix(np.array([0.0, 0.0, 1.0]), mean - azimuth[rows])
        position[rows] = np.einsum("bij,bj->bi", turn, position[rows])
        rotation[rows] = turn @ rotation[rows]
    return position, rotation


def _map_arms(arms: tuple[MvnxRecording, ...], recording: HandRecording, robot_hand: RobotModel,
              robot_arm: RobotModel, R_robot_human: np.ndarray) -> tuple[ArmMapping, ArmMapping, np.ndarray]:
    """Both arm mappings of every demonstration's MVNX reach (:func:`synergrasp.mapping.arm.map_arm`)."""
    palm_site = site_poses(robot_hand, np.zeros(robot_hand.nj), [robot_hand.palm_site])
    geometry = arm_geometry(robot_arm, (palm_site.position[0], palm_site.rotation[0]))  # hand base = flange frame
    motion = human_motion(list(arms), recording.hand_length, R_robot_human, geometry)
    return map_arm(robot_arm, motion, geometry)


def map_demonstrations(directory: str | Path, hand: str = "schunk_svh", arm: str = "kuka_lwr4", *,
                       workers: int | None = None, progress: ProgressCallback | None = None) -> RobotGrasps:
    """Map every demonstration of ``directory`` onto ``hand`` (SVH) and ``arm`` (7-joint LWR-like arm); ``workers``
    processes place the grasps on their objects (None: all cores), ``progress(done, total)`` after each placement."""
    directory = Path(directory)
    demonstrations = read_demonstrations(directory)
    recording = demonstrations.hand
    robot_hand, robot_arm = load_robot(hand), instrumented_arm(load_robot(arm))
    if robot_arm.nj != 7:
        raise FileFormatError(f"arm {arm!r} has {robot_arm.nj} joints; the mapping needs a 7-joint arm")
    n = len(recording)
    robot_geometry = hand_geometry(robot_hand)
    humans = {float(hl): human_hand_model(float(hl)) for hl in np.unique(recording.hand_length)}
    R_robot_human = palm_to_palm(robot_hand, next(iter(humans.values())))  # one sidecar for every hand length
    # hand: human fingertips into the human palm frame, scaled, solved on the robot
    R_palm = quat_to_matrix(recording.palm_quaternion)
    tips_palm = np.einsum("bji,bkj->bki", R_palm, recording.fingertips - recording.palm_position[:, None])
    targets = np.empty((n, 5, 3))
    for hl, human in humans.items():
        rows = recording.hand_length == hl
        targets[rows] = scale_fingertips(tips_palm[rows], hand_geometry(human), robot_geometry, R_robot_human)
    reach_distance, _ = digit_reach(robot_hand, targets)
    motors_fit = fingertip_clik(robot_hand, targets)
    order = robot_hand.actuator_coordinates
    # the robot palm in the object frame, turned to its group's azimuth, then the grasp placed on the object
    mapped_R = R_palm @ R_robot_human.T
    mapped_p, mapped_R = canonical_azimuth(recording.object_family, recording.grasp_type, recording.palm_position,
                                           mapped_R)
    # The arm mapping does not depend on the placement: it runs in a thread of this process while the placement's
    # worker processes run (this process only waits for them).
    with ThreadPoolExecutor(max_workers=1) as thread:
        arm_mapping = thread.submit(_map_arms, demonstrations.arms, recording, robot_hand, robot_arm, R_robot_human)
        placed = place_grasps(hand, recording.object_spec, mapped_p, mapped_R, motors_fit.actuated,
                              groups=tuple(f"{f}/{t}" for f, t in zip(recording.object_family, recording.grasp_type)),
                              workers=workers, progress=progress)
        direct, human_like, reachable = arm_mapping.result()
    held = placed.held
    if np.count_nonzero(held) < HAND_SYNERGIES + 1:
        raise FileFormatError(f"{directory}: only {np.count_nonzero(held)} of {n} mapped grasps hold in physics; "
                              f"the synergies need at least {HAND_SYNERGIES + 1}")
    motors = placed.actuated[:, order]
    hand_basis = SynergyBasis(HAND_SYNERGIES).fit(motors[held])
    coefficients = hand_basis.transform(motors)
    synergy_coefficients, synergy_fit = synergy_clik(robot_hand, hand_basis, targets)
    palm_q = matrix_to_quat(placed.palm_rotation)
    arm_basis = CartesianSynergies().fit(placed.palm_position[held], palm_q[held])
    alpha = arm_basis.transform(placed.palm_position, palm_q)
    p_err, o_err = arm_basis.reconstruction_error(placed.palm_position, palm_q)
    columns = {
        "object_spec": recording.object_spec, "object_family": recording.object_family,
        "object_dimensions": recording.object_dimensions, "grasp_type": recording.grasp_type,
        "grasp_type_bit": np.array([t != "power" for t in recording.grasp_type], dtype=np.int64),
        "subject": recording.subject,
        "hand_joints": placed.joints, "hand_motors": motors, "hand_synergies": coefficients,
        "mapped_hand_joints": motors_fit.joints, "mapped_hand_motors": motors_fit.actuated[:, order],
        "hand_synergy_joints": synergy_fit.joints, "synergy_clik_coefficients": synergy_coefficients,
        "fingertip_targets": targets, "fingertip_error": motors_fit.error, "fingertip_max_error": motors_fit.max_error,
        "fingertip_distance": motors_fit.distance, "fingertip_reach_distance": reach_distance,
        "synergy_fingertip_distance": synergy_fit.distance,
        "synergy_fingertip_error": synergy_fit.error, "synergy_fingertip_max_error": synergy_fit.max_error,
        "palm_position": placed.palm_position, "palm_quaternion": palm_q, "arm_synergies": alpha,
        "mapped_palm_position": mapped_p, "mapped_palm_quaternion": matrix_to_quat(mapped_R),
        "physics_hold": held.astype(np.int64), "placement_shift": placed.shift, "placement_move": placed.move,
        "placement_epsilon": placed.epsilon, "placement_tried": placed.tried,
        "arm_synergy_position_error": p_err, "arm_synergy_orientation_error": o_err,
        "arm_target_reachable": reachable.astype(np.int64),
    }
    for label, result in (("direct", direct), ("human_like", human_like)):
        columns[f"arm_joints_{label}"] = result.joints
        for measure in ("palm_position_error", "palm_orientation_error", "elbow_error", "swivel_error",
                        "elbow_flexion_error"):
            columns[f"{measure}_{label}"] = getattr(result, measure)
    attrs = {
        "hand": hand, "arm": arm, "hand_joint_names": list(robot_hand.joint_names),
        "hand_motor_names": list(robot_hand.actuator_names), "arm_joint_names": list(robot_arm.joint_names),
        "fingertip_names": list(robot_hand.fingertip_sites), "object_dimension_names": ["diameter", "height", "length"],
        **{f"hand_synergy_{k}": v for k, v in hand_basis.to_arrays().items()},
        **{f"arm_synergy_{k}": v for k, v in arm_basis.to_arrays().items()},
    }
    return RobotGrasps(columns, attrs)
