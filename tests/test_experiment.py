"""Paper 1's experiment: the planner's frames and segments, the table scene, which objects count as seen, and one
reach-to-grasp run end to end."""

import synergrasp  # noqa: F401, I001  (first: it picks the headless MUJOCO_GL before mujoco loads)
import mujoco
import numpy as np
import pytest

from synergrasp.control import QUINTIC_PEAK_SPEED
from synergrasp.ensemble import GraspPrediction, HandCoupling, train_grasp_networks
from synergrasp.errors import InvalidParameterError, NotFoundError
from synergrasp.experiment import (PAPER1_GRASPS, PlanSettings, ReachOptions, plan_grasp, reach_scene,
                                   rest_height, run_experiment, run_reach, seen_in_training, table_scene,
                                   training_objects)
from synergrasp.experiment.reach import approach_posture
from synergrasp.objects import parse_spec
from synergrasp.robots import load_robot
from synergrasp.spatial import axis_angle_matrix, matrix_to_quat

from _mnn_data import synthetic_robot_grasps

HOME = load_robot("kuka_lwr4_svh").home[:7]  # the arm's 7 joints come first


def _prediction(position, rotation, motors=np.zeros(9)):
    return GraspPrediction(np.zeros(4), np.zeros(3), motors, np.zeros(20), np.zeros(2), np.asarray(position),
                           matrix_to_quat(rotation), np.zeros(3), np.zeros(2))


def test_plan_puts_the_palm_in_the_world_and_backs_off_along_the_approach():
    R_obj_palm = axis_angle_matrix(np.array([1.0, 0.0, 0.0]), -np.pi / 2)
    p_obj_palm = np.array([-0.03, -0.01, 0.02])
    R_world_obj = axis_angle_matrix(np.array([0.0, 0.0, 1.0]), 0.4)
    p_world_obj = np.array([0.7, 0.1, 0.1])
    start_p, start_R = np.array([0.5, 0.0, 0.4]), np.eye(3)
    settings = PlanSettings()
    plan = plan_grasp(_prediction(p_obj_palm, R_obj_palm), p_world_obj, R_world_obj, start_p, start_R,
                      [0.0, 0.0, 1.0], settings)
    np.testing.assert_allclose(plan.palm_position, p_world_obj + R_world_obj @ p_obj_palm, atol=1e-12)
    np.testing.assert_allclose(plan.palm_rotation, R_world_obj @ R_obj_palm, atol=1e-12)
    np.testing.assert_allclose(plan.approach, plan.palm_rotation[:, 2], atol=1e-12)
    np.testing.assert_allclose(plan.pregrasp_position, plan.palm_position - settings.approach_distance * plan.approach)
    end = lambda segment: segment.sample(segment.duration)  # noqa: E731
    np.testing.assert_allclose(plan.reach.sample(0.0).position[0], start_p)
    np.testing.assert_allclose(end(plan.reach).position[0], plan.pregrasp_position, atol=1e-12)
    np.testing.assert_allclose(end(plan.reach).rotation[0], plan.palm_rotation, atol=1e-9)
    np.testing.assert_allclose(end(plan.approach_path).position[0], plan.approach_end, atol=1e-12)
    np.testing.assert_allclose(plan.approach_end, plan.palm_position + settings.overreach * plan.approach, atol=1e-12)
    np.testing.assert_allclose(end(plan.lift).position[0] - plan.palm_position, [0.0, 0.0, settings.lift], atol=1e-12)
    # durations keep the peak speeds (eq. 10's peak 15 L / 8 T)
    for segment, speed in ((plan.reach, settings.reach_speed), (plan.approach_path, settings.approach_speed),
                           (plan.lift, settings.lift_speed)):
        assert QUINTIC_PEAK_SPEED * segment.length / segment.duration <= speed + 1e-12
        assert QUINTIC_PEAK_SPEED * segment.angle / segment.duration <= settings.turn_speed + 1e-12


def test_approach_posture_sets_the_named_motors_within_their_ranges():
    names = ("thumb_flexion", "thumb_opposition", "index_distal")
    lower, upper = np.array([0.0, 0.1, -0.2]), np.array([1.0, 0.9, 0.2])
    posture = approach_posture(lower, upper, names, (("thumb_opposition", 1.0), ("index_distal", 0.25)))
    np.testing.assert_allclose(posture, [0.0, 0.9, -0.1], atol=1e-12)
    np.testing.assert_array_equal(approach_posture(lower, upper, names, ()), lower)  # no pre-shape: the open hand
    with pytest.raises(NotFoundError, match="thumb_roll"):
        approach_posture(lower, upper, names, (("thumb_roll", 0.5),))
    # posture motors take the planned grasp's value (clipped), the others stay open; a pre-shape still overrides
    planned = np.array([0.7, 1.5, 0.1])
    np.testing.assert_allclose(approach_posture(lower, upper, names, (), planned=planned,
                                                posture=("thumb_opposition",)), [0.0, 0.9, -0.2], atol=1e-12)
    np.testing.assert_allclose(approach_posture(lower, upper, names, (("thumb_opposition", 0.0),), planned=planned,
                                                posture=("thumb_opposition",)), lower, atol=1e-12)
    with pytest.raises(InvalidParameterError, match="'preshape'"):
        ReachOptions(preshape=(("thumb_opposition", 1.5),))


@pytest.mark.parametrize("spec", ["cylinder:diameter=0.05,height=0.2", "sphere:diameter=0.06"])
def test_object_rests_on_the_table(spec):
    obj = parse_spec(spec)
    scene = table_scene(load_robot("kuka_lwr4_svh"), obj, (0.7, 0.05), object_yaw=0.3)
    data = mujoco.MjData(scene.model)
    data.qpos[scene.arm_qpos] = HOME
    data.ctrl[scene.arm_servos] = HOME
    mujoco.mj_forward(scene.model, data)
    start = scene.object_pose(data)
    np.testing.assert_allclose(start[0], [0.7, 0.05, rest_height(obj)], atol=1e-12)
    mujoco.mj_step(scene.model, data, nstep=250)
    end = scene.object_pose(data)
    assert np.linalg.norm(end[0] - start[0]) < 1e-3
    assert scene.touching(data, scene.object_geoms, np.array([scene.table_geom]))
    assert not scene.touching(data, scene.robot_geoms, scene.object_geoms)
    assert scene.model.body_mass[scene.object_body] == pytest.approx(500.0 * obj.volume, rel=1e-6)
    # at rest the table carries the object's weight; the hand presses on nothing
    weight = scene.model.body_mass[scene.object_body] * 9.81
    assert scene.contact_force(data, scene.object_geoms, np.array([scene.table_geom])) == pytest.approx(weight, rel=0.02)
    assert scene.contact_force(data, scene.robot_geoms, scene.object_geoms) == 0.0
    assert set(scene.object_geoms).isdisjoint(scene.robot_geoms)
    names = [mujoco.mj_id2name(scene.model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) for a in scene.hand_servos]
    assert names == ["svh_" + n for n in scene.motor_names]


def test_the_render_counts_the_object_pixels_a_camera_sees():
    from synergrasp.experiment.render import AZIMUTHS, visible_object_pixels

    obj = parse_spec("sphere:diameter=0.06")
    scene = table_scene(load_robot("kuka_lwr4_svh"), obj, (0.7, 0.05))
    data = mujoco.MjData(scene.model)
    data.qpos[scene.arm_qpos] = HOME
    mujoco.mj_forward(scene.model, data)
    seen = visible_object_pixels(scene, data, AZIMUTHS)
    assert np.count_nonzero(seen) >= len(AZIMUTHS) - 2  # the arm may hide the ball from a side or two
    assert seen.max() < 0.05 * 160 * 120  # a 6 cm ball at about a metre
    data.qpos[scene.object_qpos:scene.object_qpos + 3] = [0.7, 0.05, -5.0]  # under the floor: out of sight
    mujoco.mj_forward(scene.model, data)
    assert not visible_object_pixels(scene, data, AZIMUTHS).any()


@pytest.fixture(scope="module")
def networks():
    return train_grasp_networks(synthetic_robot_grasps(), HandCoupling.from_robot(load_robot("schunk_svh")), 3)


def test_seen_objects_compare_sizes_and_leave_held_out_objects_out(networks):
    training = training_objects(networks)
    held = set(networks.held_out.object_spec)
    assert held and held.isdisjoint(training)
    some = sorted(training)[0]
    family, _, body = some.partition(":")
    respelled = f"{family}:" + ",".join(f"{k}={float(v):.9f}" for k, v in (kv.split("=") for kv in body.split(",")))
    assert seen_in_training(respelled, training)
    assert not seen_in_training(sorted(held)[0], training)
    assert not seen_in_training("sphere:diameter=0.0612345", training)
    seen = [seen_in_training(spec, training) for spec, _ in PAPER1_GRASPS]
    assert any(seen) and not all(seen)
    assert [spec.split(":")[0] for spec, _ in PAPER1_GRASPS].count("cylinder") == 5
    assert {grasp for _, grasp in PAPER1_GRASPS} == {"power", "precision"}


@pytest.mark.slow
def test_a_free_space_reach_reaches_and_the_experiment_record(networks):
    # a reach that nothing blocks: the palm 3 cm above the sphere's top, facing down, no overreach; the arm must
    # follow the planned path and arrive at the planned pose (the hand then closes on nothing)
    spec, grasp = "sphere:diameter=0.06", "power"
    free = ReachOptions(hold_time=0.3, guarded=False, plan=PlanSettings(overreach=0.0))
    above = _prediction([0.0, 0.0, 0.09], axis_angle_matrix(np.array([1.0, 0.0, 0.0]), np.pi))
    result = run_reach(reach_scene(spec, free), networks, spec, grasp, options=free, prediction=above)
    assert result.tracking_error_m < 5e-3
    assert result.palm_error_m < 1e-3 and result.palm_error_rad < 1e-3
    assert not result.success and abs(result.object_rise) < 1e-6  # the object was never touched
    assert result.motors.shape == result.target_motors.shape == (9,)
    # unguarded: the approach runs to its end, ``overreach`` past the plan (the synthetic networks' grasp comes from
    # below, through the table: a guarded approach stops on the table, where the pressed hand turns)
    options = ReachOptions(hold_time=0.3, guarded=False)
    experiment = run_experiment(networks, [(spec, grasp)], options=options)
    record = experiment.to_dict()
    assert set(record) == {"success_rate", "success_rate_without_correction", "grasps"}
    (row,) = record["grasps"]
    assert {"object", "grasp", "seen_in_training", "palm_error_m", "palm_error_rad", "success",
            "success_without_correction"} <= set(row)
    assert row["palm_error_m"] == pytest.approx(options.plan.overreach, abs=5e-3)
    assert row["palm_error_rad"] < 0.05
    assert record["success_rate"] == float(row["success"])
