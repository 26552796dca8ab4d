"""CLIK: convergence to reachable targets, null-space objective kept, quaternion sign flips, Jacobians vs finite
differences."""

import mujoco
import numpy as np
import pytest

from synergrasp.ik.clik import ClikSettings, damped_pseudo_inverse, solve_clik
from synergrasp.ik.tasks import JointMap, pose_residual, positions_residual
from synergrasp.robots import compile_model, load_robot, site_poses
from synergrasp.spatial import matrix_to_quat, quat_to_matrix, quaternion_error

ORIENTATION_CHAIN = """<mujoco><compiler angle="radian"/><worldbody><body name="b">
  <joint name="j1" axis="0 0 1"/><geom size="0.01" mass="1"/>
  <body name="c"><joint name="j2" axis="1 0 0"/><geom size="0.01" mass="1"/>
    <body name="d"><joint name="j3" axis="0 1 0"/><geom size="0.01" mass="1"/>
      <body name="e"><joint name="j4" axis="0 0 1"/><geom size="0.01" mass="1"/><site name="tip" pos="0 0 0.1"/>
</body></body></body></body></worldbody></mujoco>"""


def test_clik_converges_to_reachable_pose():
    arm = load_robot("kuka_lwr4")
    rng = np.random.default_rng(1)
    q_true = rng.uniform(-0.8, 0.8, (8, 7)) + np.array([0, 0.5, 0, 1.0, 0, 0.5, 0])
    pose = site_poses(arm, q_true, ["flange"])
    residual = pose_residual(arm, JointMap(np.eye(7), np.zeros(7)), "flange", target_position=pose.position[:, 0],
                             target_quaternion=matrix_to_quat(pose.rotation[:, 0]))
    result = solve_clik(residual, q_true + rng.normal(0, 0.1, q_true.shape), ClikSettings(tolerance=1e-8))
    reached = site_poses(arm, result.q, ["flange"])
    assert np.max(np.linalg.norm(reached.position[:, 0] - pose.position[:, 0], axis=1)) < 1e-6
    assert np.max(np.abs(reached.rotation - pose.rotation)) < 1e-6


def test_hand_fingertip_clik_reaches_its_own_fingertips():
    hand = load_robot("schunk_svh")
    rng = np.random.default_rng(2)
    motors = rng.uniform(0.2, 0.8, (4, hand.na)) * hand.actuated_upper
    tips = site_poses(hand, hand.joints_from_actuated(motors), hand.fingertip_sites).position
    jm = JointMap.actuated(hand)
    start = np.repeat(hand.actuated_upper[None] / 2, 4, axis=0)
    result = solve_clik(positions_residual(hand, jm, hand.fingertip_sites, tips), start,
                        ClikSettings(tolerance=1e-8, max_iterations=800), project=hand.clip_actuated)
    reached = site_poses(hand, jm.joints(result.q), hand.fingertip_sites).position
    assert np.max(np.linalg.norm(reached - tips, axis=-1)) < 1e-6


def test_orientation_chain_keeps_null_space_objective():
    model = compile_model(mujoco.MjModel.from_xml_string(ORIENTATION_CHAIN), name="chain", sidecar={"kind": "arm"})
    rng = np.random.default_rng(3)
    q_goal = rng.uniform(-0.6, 0.6, (5, 4))
    target = matrix_to_quat(site_poses(model, q_goal, ["tip"]).rotation[:, 0])
    wanted_j1 = np.full((5, 1), 0.3)
    null = lambda q: np.eye(4)[0] * 20.0 * (wanted_j1 - q[:, :1])  # noqa: E731
    jm = JointMap(np.eye(4), np.zeros(4))
    result = solve_clik(pose_residual(model, jm, "tip", target_quaternion=target), np.zeros((5, 4)),
                        ClikSettings(tolerance=0.0, step_tolerance=0.0, max_iterations=3000), null_velocity=null)
    reached = matrix_to_quat(site_poses(model, result.q, ["tip"]).rotation[:, 0])
    assert np.max(np.abs(quaternion_error(target, reached))) < 1e-8
    # with 4 joints for 3 orientation DoF, the objective on j1 is met exactly without leaving the task
    assert np.max(np.abs(result.q[:, 0] - 0.3)) < 1e-4


def test_quaternion_error_sign_flip_and_zero():
    rng = np.random.default_rng(4)
    q = rng.normal(size=(10, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    p = rng.normal(size=(10, 4))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    np.testing.assert_allclose(quaternion_error(q, -q), 0.0, atol=1e-12)
    np.testing.assert_allclose(quaternion_error(-p, q), quaternion_error(p, q), atol=1e-12)
    np.testing.assert_allclose(quat_to_matrix(matrix_to_quat(quat_to_matrix(q))), quat_to_matrix(q), atol=1e-12)


def test_pose_jacobian_matches_finite_differences():
    arm = load_robot("kuka_lwr4")
    q = np.random.default_rng(5).uniform(-1, 1, (3, 7))
    residual = pose_residual(arm, JointMap(np.eye(7), np.zeros(7)), "flange", target_position=np.zeros((3, 3)),
                             target_quaternion=np.tile([1.0, 0, 0, 0], (3, 1)))
    _, J = residual(q)
    h = 1e-6
    for j in range(7):
        dq = np.zeros(7)
        dq[j] = h
        e_plus, _ = residual(q + dq)
        e_minus, _ = residual(q - dq)
        # position rows: e = p_d - p, so -de/dq = dp/dq
        np.testing.assert_allclose(-(e_plus - e_minus)[:, :3] / (2 * h), J[:, :3, j], atol=1e-6)


def test_pseudo_inverse_right_inverse_and_projector():
    J = np.random.default_rng(6).normal(size=(4, 3, 7))
    J_pinv, N = damped_pseudo_inverse(J)
    np.testing.assert_allclose(J @ J_pinv, np.broadcast_to(np.eye(3), (4, 3, 3)), atol=1e-10)
    np.testing.assert_allclose(J @ N, 0.0, atol=1e-10)
    np.testing.assert_allclose(J_pinv, np.swapaxes(J, 1, 2) @ np.linalg.inv(J @ np.swapaxes(J, 1, 2)), atol=1e-10)


def test_svh_posture_mapped_from_equivalent_human_fingertips_is_recovered():
    from synergrasp.demonstration.human_arm import human_hand_model
    from synergrasp.mapping.hand import digit_reach, fingertip_clik, hand_geometry, palm_to_palm, scale_fingertips

    hand = load_robot("schunk_svh")
    rng = np.random.default_rng(7)
    motors = rng.uniform(0.15, 0.85, (4, hand.na)) * hand.actuated_upper
    tips = site_poses(hand, hand.joints_from_actuated(motors), hand.fingertip_sites).position
    human_model = human_hand_model(0.18)
    robot, human = hand_geometry(hand), hand_geometry(human_model)
    R_robot_human = palm_to_palm(hand, human_model)
    # invert the mapping by hand: robot palm frame -> per-digit unscaling -> human palm axes
    in_palm = (tips - robot.palm_position) @ robot.palm_rotation
    human_tips = human.bases + ((in_palm - robot.bases) / (robot.lengths / human.lengths)[:, None]) @ R_robot_human
    targets = scale_fingertips(human_tips, human, robot, R_robot_human)
    np.testing.assert_allclose(targets, tips, atol=1e-12)
    distance, _ = digit_reach(hand, targets)
    assert distance.max() < 1e-3  # grid search + 200 refining steps: far below REACH_TOLERANCE
    fit = fingertip_clik(hand, targets, ClikSettings(max_iterations=800, tolerance=1e-9))
    assert fit.distance.max() < 1e-4


@pytest.mark.parametrize("name", ["schunk_svh", "human_hand"])
def test_palm_axes_point_distal_along_the_fingers_and_radial_to_the_thumb(name):
    """The sidecar's anatomical palm axes against the hand's own geometry at q = 0: the middle finger points distal,
    the thumb tip lies radial and palmar, the index finger radial of the little finger."""
    from synergrasp.demonstration.human_arm import human_hand_model
    from synergrasp.mapping.hand import hand_geometry

    hand = human_hand_model(0.18) if name == "human_hand" else load_robot(name)
    geometry = hand_geometry(hand)
    q0 = np.clip(np.zeros(hand.nj), hand.joint_lower, hand.joint_upper)
    tips = site_poses(hand, q0, hand.fingertip_sites).position
    radial, distal, palmar = (((tips - geometry.palm_position) @ geometry.palm_rotation) @ hand.palm_axes).T
    thumb, index, middle, little = 0, 1, 2, 4
    assert distal[middle] > 0.9 * np.linalg.norm([radial[middle], distal[middle], palmar[middle]])
    assert radial[thumb] > 0 and palmar[thumb] > 0
    assert radial[index] > radial[little]


def test_joint_limits_as_constraints_keep_the_task_where_clipping_fights_it():
    """The null-space objective pulls j1 to 0.6 past its limit 0.3. Clipped after each step (``project``), j1 sits
    at 0.3 and the task's share of each step assumed it moved, so the orientation error (the quaternion error's largest
    component) settles at 0.012; with the limits as constraints (``bounds``) j1 stops short of its limit, the other
    joints do the task, and the error vanishes."""
    model = compile_model(mujoco.MjModel.from_xml_string(ORIENTATION_CHAIN), name="chain", sidecar={"kind": "arm"})
    rng = np.random.default_rng(3)
    q_goal = rng.uniform(-0.6, 0.6, (5, 4))
    q_goal[:, 0] = rng.uniform(-0.6, 0.1, 5)
    target = matrix_to_quat(site_poses(model, q_goal, ["tip"]).rotation[:, 0])
    lower, upper = np.full(4, -1.0), np.array([0.3, 1.0, 1.0, 1.0])
    null = lambda q: np.eye(4)[0] * 20.0 * (0.6 - q[:, :1])  # noqa: E731
    task = pose_residual(model, JointMap(np.eye(4), np.zeros(4)), "tip", target_quaternion=target)
    settings = ClikSettings(tolerance=0.0, step_tolerance=0.0, max_iterations=3000)
    errors = {}
    for name, limits in (("clipped", {"project": lambda q: np.clip(q, lower, upper)}),
                         ("bounded", {"bounds": (lower, upper)})):
        result = solve_clik(task, np.zeros((5, 4)), settings, null_velocity=null, **limits)
        assert np.all((result.q >= lower) & (result.q <= upper))
        assert np.all(result.q[:, 0] > 0.29)  # pulled up to its limit, or nearly
        reached = matrix_to_quat(site_poses(model, result.q, ["tip"]).rotation[:, 0])
        errors[name] = np.max(np.abs(quaternion_error(target, reached)))
    assert errors["bounded"] < 1e-10 < 1e-3 < errors["clipped"]
