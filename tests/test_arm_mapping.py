"""Known-answer test of the arm mapping (paper 1, eqs. 1-4): an MVNX recording of the robot arm itself.

The "human" is the KUKA LWR: its segment frames along a smooth joint trajectory are written as an MVNX recording
(T8 = the robot base turned by the sternum's rotation, RightUpperArm at the shoulder point with the joint-3 frame's
axes, RightForeArm at the elbow point, RightHand at the wrist point with the axes that make the retargeted palm the
robot's palm), with a sternum that turns and tilts during the reach and a trunk that moves. The retargeting scales
the human arm to the robot's segment lengths, so for this human it is the identity: the direct mapping must reach
the robot's own palm pose and the human-like mapping must recover the robot's joint angles.
"""

from dataclasses import dataclass

import numpy as np
import pytest
from _mvn_export import write_mvn_export

from synergrasp.demonstration.human_arm import palm_in_hand
from synergrasp.demonstration.mvnx import MvnxRecording, read_mvnx, write_mvnx
from synergrasp.mapping.arm import (SAMPLES, START_FRACTION, ArmGeometry, ArmMapping, HumanArmMotion,
                                    arm_geometry, corresponding_posture, human_motion, instrumented_arm, map_arm,
                                    swivel_angle)
from synergrasp.robots import RobotModel, load_robot, site_poses
from synergrasp.robots.human_hand import DEFAULT_HAND_LENGTH
from synergrasp.spatial import axis_angle_matrix, matrix_to_quat, rotation_about_z

FRAMES = 61
FRAME_RATE = 60.0  # [Hz]
TAU = np.linspace(0.0, 1.0, FRAMES)  # normalized time of each frame
SEGMENTS = ("Pelvis", "T8", "RightUpperArm", "RightForeArm", "RightHand")  # Pelvis: an extra segment to skip
PALM_IN_FLANGE = (np.array([0.01, -0.02, 0.11]), axis_angle_matrix(np.array([0.0, 0.6, 0.8]), 0.7))
"""An arbitrary hand mount: palm position [m] and axes in the flange frame."""
R_ROBOTPALM_HUMANPALM = axis_angle_matrix(np.array([1.0, 0.0, 0.0]), 0.4)
"""An arbitrary hand mapping rotation (human palm axes in the robot palm frame)."""
JOINT_TOLERANCE = 1e-7
"""[rad] and [m]. The chain-1 and direct solves stop at a task error of 1e-9, chain 2 when its steps fall below
1e-12 rad, which leaves the elbow flexion (pulled at NULL_GAIN T = 0.2 per step along a null-space direction that
may hold little of joint 4) within about 1e-9 rad. The smallest singular values of the chains' Jacobians along these
reaches are about 0.3 (0.1 for the whole arm), so joint errors are a few 1e-9 rad and points (under 1 m from the
base) a few 1e-9 m off. The swivel angle is a point's offset over the elbow's distance from the shoulder-wrist line
(about 0.1 m here): ten times the tolerance."""
REACHES = np.array([
    # [rad] start and end postures: elbow bent the human way (joint 4 > 0), away from the shoulder (joint 2 = 0) and
    # wrist (joint 6 = 0) singularities, on the shoulder branch of smaller joint norm (the one the mapping prefers)
    [[0.2, 0.5, -0.3, 0.9, 0.4, -0.6, 0.1], [0.6, 0.9, 0.2, 1.4, -0.2, -1.0, 0.5]],
    [[-0.3, 0.7, 0.4, 1.3, -0.5, 0.8, -0.2], [0.1, 0.4, -0.2, 0.7, 0.3, 1.1, 0.4]],
])


@dataclass(frozen=True)
class RobotArmFrames:
    """The robot's own joint trajectories (N, F, 7) [rad] and, in the base frame, its shoulder, elbow and wrist
    points (N, F, 3) [m], palm position (N, F, 3) [m] and axes (N, F, 3, 3), and the elbow frame's axes (the joint-3
    body's, (N, F, 3, 3))."""

    q: np.ndarray
    shoulder: np.ndarray
    elbow: np.ndarray
    wrist: np.ndarray
    palm: np.ndarray
    R_palm: np.ndarray
    R_elbow_frame: np.ndarray


def _robot_frames(arm, q: np.ndarray) -> RobotArmFrames:
    n, f, _ = q.shape
    poses = site_poses(arm, q.reshape(-1, 7), ["shoulder", "elbow", "elbow_frame", "wrist", arm.flange_site])
    p = poses.position.reshape(n, f, -1, 3)
    R = poses.rotation.reshape(n, f, -1, 3, 3)
    palm = p[:, :, 4] + np.einsum("nfij,j->nfi", R[:, :, 4], PALM_IN_FLANGE[0])
    return RobotArmFrames(q, p[:, :, 0], p[:, :, 1], p[:, :, 3], palm, R[:, :, 4] @ PALM_IN_FLANGE[1], R[:, :, 2])


def _recording(frames: RobotArmFrames, reach: int) -> MvnxRecording:
    """The MVNX recording of one reach: base-frame vectors v appear in the global frame as R_s R_z(alpha) v, with a
    sternum R_s that turns and tilts and a trunk that moves during the reach."""
    tilt = axis_angle_matrix(np.array([1.0, 0.0, 0.0]), 0.1 * TAU)
    R_s = np.array([rotation_about_z(0.4 * t - 0.1 + 0.2 * reach) for t in TAU]) @ tilt
    M = R_s @ rotation_about_z(np.pi)  # paper 1, eq. (1): alpha = pi aligns the MVN global frame with the base
    base_in_global = np.array([1.0, 2.0, 0.9]) + TAU[:, None] * np.array([0.05, 0.0, 0.02])
    pelvis, t8 = (np.broadcast_to(point, (FRAMES, 3)) for point in ([0.0, 0.0, 0.0], [0.0, 0.15, 0.45]))
    points = np.stack([pelvis, t8, frames.shoulder[reach], frames.elbow[reach], frames.wrist[reach]], axis=1)
    _, R_hand_humanpalm = palm_in_hand(DEFAULT_HAND_LENGTH)
    R_hand = frames.R_palm[reach] @ R_ROBOTPALM_HUMANPALM @ R_hand_humanpalm.T  # so that the mapped palm is R_palm
    upper_arm = M @ frames.R_elbow_frame[reach]
    axes = np.stack([M, R_s, upper_arm, upper_arm, M @ R_hand], axis=1)
    return MvnxRecording(segments=SEGMENTS, frame_rate=FRAME_RATE, time=np.arange(FRAMES) * 1000.0 / FRAME_RATE,
                         index=np.arange(FRAMES), orientation=matrix_to_quat(axes),
                         position=base_in_global[:, None] + np.einsum("fij,fsj->fsi", M, points), subject=f"lwr{reach}")


@dataclass(frozen=True)
class Mapped:
    """The recorded robot, its retargeted motion, and both mappings' results."""

    arm: RobotModel
    geometry: ArmGeometry
    frames: RobotArmFrames
    motion: HumanArmMotion
    direct: ArmMapping
    human_like: ArmMapping
    reachable: np.ndarray


@pytest.fixture(scope="module")
def mapped(tmp_path_factory) -> Mapped:
    arm = instrumented_arm(load_robot("kuka_lwr4"))
    s = TAU**3 * (10 - 15 * TAU + 6 * TAU**2)  # minimum jerk
    frames = _robot_frames(arm, REACHES[:, :1] + s[None, :, None] * (REACHES[:, 1:] - REACHES[:, :1]))
    folder = tmp_path_factory.mktemp("lwr_mvnx")
    recordings = []
    for k in range(len(REACHES)):
        write_mvnx(folder / f"reach{k}.mvnx", _recording(frames, k))
        recordings.append(read_mvnx(folder / f"reach{k}.mvnx"))
    geometry = arm_geometry(arm, PALM_IN_FLANGE)
    motion = human_motion(recordings, np.full(len(REACHES), DEFAULT_HAND_LENGTH), R_ROBOTPALM_HUMANPALM, geometry)
    direct, human_like, reachable = map_arm(arm, motion, geometry)
    return Mapped(arm, geometry, frames, motion, direct, human_like, reachable)


def _sampled_frames() -> np.ndarray:
    """The frames the mapping tracks: SAMPLES instants from START_FRACTION of the reach to its end, nearest frame."""
    return np.rint(np.linspace(START_FRACTION, 1.0, SAMPLES) * (FRAMES - 1)).astype(int)


def test_retargeted_motion_is_the_robots_own(mapped):
    """Eq. (1) cancels the sternum's turn and the trunk's motion; the robot-length retargeting is the identity."""
    f, m = mapped.frames, mapped.motion
    k = _sampled_frames()
    np.testing.assert_allclose(m.shoulder, f.shoulder[:, k], atol=1e-12)
    np.testing.assert_allclose(m.elbow, f.elbow[:, k], atol=1e-12)
    np.testing.assert_allclose(m.wrist, f.wrist[:, k], atol=1e-12)
    np.testing.assert_allclose(m.palm, f.palm[:, k], atol=1e-12)
    np.testing.assert_allclose(m.R_palm, f.R_palm[:, k], atol=1e-12)
    np.testing.assert_allclose(m.R_upper_arm, f.R_elbow_frame[:, k], atol=1e-12)
    # the human elbow flexion (angle between upper arm and forearm) is the LWR's joint 4
    np.testing.assert_allclose(m.elbow_flexion, f.q[:, k, 3], atol=1e-7)


def test_corresponding_posture_of_a_robot_posture_is_that_posture(mapped):
    """The initial solve of eqs. (2)-(4): chain 1 from the upper-arm and forearm directions, chain 2 from the palm
    axes with joint 4 at the flexion (null space); see JOINT_TOLERANCE."""
    q = corresponding_posture(mapped.arm, mapped.motion, mapped.geometry, 0)
    np.testing.assert_allclose(q, mapped.frames.q[:, _sampled_frames()[0]], atol=JOINT_TOLERANCE)


def test_corresponding_posture_batched_equals_one_reach_at_a_time(mapped):
    """Rows are independent: the seed search and the CLIK's per-row stopping do not mix reaches."""
    index = np.array([3, 0])
    batched = corresponding_posture(mapped.arm, mapped.motion, mapped.geometry, index)
    for row in range(len(REACHES)):
        one = HumanArmMotion(**{name: value[row:row + 1] for name, value in vars(mapped.motion).items()})
        alone = corresponding_posture(mapped.arm, one, mapped.geometry, index[row])
        np.testing.assert_allclose(batched[row], alone[0], atol=1e-12)


def test_direct_mapping_reaches_the_robots_palm_pose(mapped):
    assert mapped.reachable.all()
    q = mapped.direct.joints
    poses = site_poses(mapped.arm, q, [mapped.arm.flange_site])
    R_flange = poses.rotation[:, 0]
    palm = poses.position[:, 0] + R_flange @ PALM_IN_FLANGE[0]
    np.testing.assert_allclose(palm, mapped.frames.palm[:, -1], atol=1e-6)
    np.testing.assert_allclose(R_flange @ PALM_IN_FLANGE[1], mapped.frames.R_palm[:, -1], atol=1e-6)
    assert mapped.direct.palm_position_error.max() < 1e-6 and mapped.direct.palm_orientation_error.max() < 1e-6


def test_human_like_mapping_recovers_the_robots_joints_elbow_and_swivel(mapped):
    """Eqs. (2)-(4) from a corresponding start turn the robot exactly as the recorded robot turned, and the null
    space of chain 2 puts joint 4 at the human elbow flexion; see JOINT_TOLERANCE."""
    f, result = mapped.frames, mapped.human_like
    np.testing.assert_allclose(result.joints, f.q[:, -1], atol=JOINT_TOLERANCE)
    assert result.elbow_flexion_error.max() < JOINT_TOLERANCE  # the null-space objective is met
    poses = site_poses(mapped.arm, result.joints, ["shoulder", "elbow", "wrist"]).position
    np.testing.assert_allclose(poses[:, 1], f.elbow[:, -1], atol=JOINT_TOLERANCE)
    np.testing.assert_allclose(poses[:, 2], f.wrist[:, -1], atol=JOINT_TOLERANCE)
    assert result.elbow_error.max() < JOINT_TOLERANCE and result.palm_position_error.max() < JOINT_TOLERANCE
    swivel = swivel_angle(poses[:, 0], poses[:, 1], poses[:, 2])
    np.testing.assert_allclose(swivel, swivel_angle(f.shoulder[:, -1], f.elbow[:, -1], f.wrist[:, -1]),
                               atol=10 * JOINT_TOLERANCE)
    assert result.swivel_error.max() < 10 * JOINT_TOLERANCE


def test_recordings_exported_as_mvn_writes_them_map_to_the_same_motion(mapped, tmp_path):
    """The same reaches inside files shaped like real MVN exports (the full body, calibration frames of every type,
    gloves, joint angles; version 4 with the namespace and version 3 without) retarget to the same motion."""
    recordings = []
    for k in range(len(REACHES)):
        version, namespace = ("4", True) if k % 2 == 0 else ("3", False)
        path = write_mvn_export(tmp_path / f"reach{k}.mvnx", _recording(mapped.frames, k), version=version,
                                namespace=namespace)
        recordings.append(read_mvnx(path))
    motion = human_motion(recordings, np.full(len(REACHES), DEFAULT_HAND_LENGTH), R_ROBOTPALM_HUMANPALM,
                          mapped.geometry)
    for name in ("shoulder", "elbow", "wrist", "R_upper_arm", "R_palm", "palm", "elbow_flexion"):
        np.testing.assert_allclose(getattr(motion, name), getattr(mapped.motion, name), atol=1e-12, err_msg=name)


def test_a_human_posture_past_a_joint_limit_still_puts_the_palm_on_its_target(tmp_path):
    """The recorded "human" raises its upper arm past the LWR's joint 2 limit (2.3 rad against 2.09): joints 1-3
    cannot copy it, and the chains alone left the palm 0.13 m off its target here (0.38-0.44 m on three
    demonstrations of the demo). Limit-aware, the human-like mapping reaches the palm pose within the limits, as
    the direct mapping does."""
    arm = instrumented_arm(load_robot("kuka_lwr4"))
    assert arm.joint_upper[1] < 2.3
    reaches = np.array([[[0.2, 0.5, -0.3, 0.9, 0.4, -0.6, 0.1], [0.4, 2.3, 0.2, 1.2, -0.2, -0.8, 0.5]]])
    s = TAU**3 * (10 - 15 * TAU + 6 * TAU**2)
    frames = _robot_frames(arm, reaches[:, :1] + s[None, :, None] * (reaches[:, 1:] - reaches[:, :1]))
    write_mvnx(tmp_path / "reach.mvnx", _recording(frames, 0))
    geometry = arm_geometry(arm, PALM_IN_FLANGE)
    motion = human_motion([read_mvnx(tmp_path / "reach.mvnx")], np.array([DEFAULT_HAND_LENGTH]),
                          R_ROBOTPALM_HUMANPALM, geometry)
    direct, human_like, reachable = map_arm(arm, motion, geometry)
    assert reachable.all() and direct.palm_position_error.max() < 1e-6
    assert human_like.palm_position_error.max() < 1e-6 and human_like.palm_orientation_error.max() < 1e-6
    assert np.all((human_like.joints >= arm.joint_lower) & (human_like.joints <= arm.joint_upper))
