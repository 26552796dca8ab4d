"""The CLIK arm controller: MuJoCo kinematics against the batched NumPy kinematics, tracking, joint and speed limits,
and the simulated LWR 4+ following the joint reference through its servos."""

import numpy as np
import pytest

from synergrasp.control import ArmControlSettings, ArmController, JointLimits, PoseTrajectory, SiteKinematics
from synergrasp.control.arm import _quaternion_error
from synergrasp.errors import InvalidParameterError, NotFoundError
from synergrasp.experiment import ReachOptions, ReachSimulation, table_scene
from synergrasp.objects import parse_spec
from synergrasp.robots import load_robot, site_jacobians, site_poses
from synergrasp.spatial import (
    axis_angle_matrix,
    matrix_to_quat,
    quat_normalize,
    quat_to_matrix,
    quaternion_error,
)

LWR_SVH = load_robot("kuka_lwr4_svh")
ARM_JOINTS = LWR_SVH.chain_joints(LWR_SVH.palm_site)
HOME = LWR_SVH.home[[LWR_SVH.joint_index(n) for n in ARM_JOINTS]]


@pytest.fixture(scope="module")
def robot():
    return load_robot("kuka_lwr4_svh")


@pytest.fixture(scope="module")
def controller(robot):
    return ArmController(SiteKinematics(robot, robot.palm_site, ARM_JOINTS), JointLimits.of(robot, ARM_JOINTS), HOME)


def _path(controller, offset=(0.08, -0.12, -0.1), turn=0.5, duration=1.5):
    p, R = controller.kinematics.pose(np.array(HOME))
    R_f = axis_angle_matrix(np.array([0.0, 0.6, 0.8]), turn) @ R
    return PoseTrajectory.between(p, R, p + np.asarray(offset), R_f, duration)


def test_site_kinematics_agrees_with_batched_kinematics(robot):
    kinematics = SiteKinematics(robot, robot.palm_site, ARM_JOINTS)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = np.zeros(robot.nj)
        q[:7] = rng.uniform(robot.joint_lower[:7], robot.joint_upper[:7])
        p, R, J = kinematics.pose_and_jacobian(q[:7])
        reference = site_poses(robot, q, [robot.palm_site])
        np.testing.assert_allclose(p, reference.position[0], atol=1e-12)
        np.testing.assert_allclose(R, reference.rotation[0], atol=1e-12)
        np.testing.assert_allclose(J, site_jacobians(robot, q, [robot.palm_site])[0][:, :7], atol=1e-12)


def test_site_kinematics_rejects_unknown_names_and_shapes(robot):
    with pytest.raises(NotFoundError, match="site"):
        SiteKinematics(robot, "nowhere", ARM_JOINTS)
    with pytest.raises(NotFoundError, match="joint"):
        SiteKinematics(robot, robot.palm_site, ("a1", "elbow"))
    with pytest.raises(InvalidParameterError, match="'q'"):
        SiteKinematics(robot, robot.palm_site, ARM_JOINTS).pose(np.zeros(6))


def test_one_configuration_orientation_error_is_the_batched_one():
    rng = np.random.default_rng(5)
    desired = quat_normalize(rng.normal(size=(40, 4)))
    desired[::2] *= -1  # both signs of Q_d, so both branches of the shorter-way flip run
    R = quat_to_matrix(rng.normal(size=(40, 4)))
    expected = quaternion_error(desired, matrix_to_quat(R))
    got = np.array([_quaternion_error(qd, Rk) for qd, Rk in zip(desired, R)])
    np.testing.assert_allclose(got, expected, atol=1e-14)


def test_step_at_the_reference_pose_stays_put(controller):
    p, R = controller.kinematics.pose(np.array(HOME))
    reference = PoseTrajectory.between(p, R, p, R, 1.0).sample([0.0])
    step = controller.step(np.array(HOME), reference)
    np.testing.assert_allclose(step.q, HOME, atol=1e-12)
    np.testing.assert_allclose(step.error, 0.0, atol=1e-12)


def test_kinematic_tracking_of_a_reachable_line(controller):
    tracking = controller.track(_path(controller), np.array(HOME), settle=0.1)
    assert tracking.position_error.max() < 1e-5
    assert tracking.orientation_error.max() < 1e-5
    assert tracking.position_error[-1] < 1e-8


def test_velocity_and_joint_limits_hold_for_an_unreachable_target(robot, controller):
    limits, margin = controller.limits, controller.settings.limit_margin
    p, R = controller.kinematics.pose(np.array(HOME))
    far = PoseTrajectory.between(p, R, p + np.array([1.5, -1.0, 0.8]), R, 0.3)
    tracking = controller.track(far, np.array(HOME), settle=1.5)
    assert np.all(np.abs(tracking.qdot) <= limits.max_velocity * (1 + 1e-9))
    assert np.any(np.isclose(np.abs(tracking.qdot), limits.max_velocity, rtol=1e-9))  # the speed limit binds
    assert np.all(tracking.q >= limits.lower + margin - 1e-12)
    assert np.all(tracking.q <= limits.upper - margin + 1e-12)
    assert tracking.position_error[-1] > 0.1  # it cannot get there
    np.testing.assert_allclose(limits.max_velocity, robot.max_velocity[:7])


def test_joint_limits_hold_where_the_path_needs_more(controller):
    limits = controller.limits
    narrow = JointLimits(limits.lower.copy(), limits.upper.copy(), limits.max_velocity)
    narrow.lower[0], narrow.upper[0] = -0.05, 0.05  # a1 nearly locked: a sideways reach needs it
    locked = ArmController(controller.kinematics, narrow, HOME)
    p, R = controller.kinematics.pose(np.array(HOME))
    side = PoseTrajectory.between(p, R, p + np.array([0.0, 0.3, 0.0]), R, 1.0)
    tracking = locked.track(side, np.array(HOME), settle=0.5)
    margin = locked.settings.limit_margin
    assert tracking.q[:, 0].max() == pytest.approx(0.05 - margin, abs=1e-12)
    assert np.all(tracking.q >= narrow.lower + margin - 1e-12) and np.all(tracking.q <= narrow.upper - margin + 1e-12)
    assert controller.track(side, np.array(HOME)).q[:, 0].max() > 0.1  # unconstrained, a1 does move that far


def test_settings_are_validated():
    with pytest.raises(InvalidParameterError, match="'position_gain'"):
        ArmControlSettings(position_gain=0.0)


def test_simulated_arm_follows_the_reference_to_1_mm(robot, controller):
    scene = table_scene(robot, parse_spec("sphere:diameter=0.04"), (0.9, 0.5))  # object out of the way
    run = ReachSimulation(scene, ReachOptions())
    run.reset(np.zeros(len(scene.hand_servos)), np.zeros(len(scene.hand_qpos)))
    trajectory = _path(controller)
    speeds = []
    worst = run.follow(trajectory, hand=lambda t: speeds.append(np.abs(run.data.qvel[scene.arm_dof])))
    assert worst < 1e-3
    palm, _ = scene.palm_pose(run.data)
    assert np.linalg.norm(palm - trajectory.final_position) < 1e-3
    assert np.all(np.max(speeds, axis=0) <= controller.limits.max_velocity)
    assert np.max(speeds) > 0.1  # the arm did move
