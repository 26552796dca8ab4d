"""The DexGraspBench protocol (synergrasp.sim.dexgraspbench): the benchmark's scene numbers, its postures, its
verdicts on grasps with known answers, its rotation angle, serial == parallel, and ``validate --protocol``."""

from __future__ import annotations

import synergrasp  # noqa: F401, I001 (first: it sets MUJOCO_GL=egl before MuJoCo loads, for offscreen renders)
import json
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from synergrasp.cli import main
from synergrasp.grasp.record import GraspSet
from synergrasp.io import read_grasps, write_grasps
from synergrasp.objects import get_object
from synergrasp.robots import load_robot
from synergrasp.robots.hand_closing import closing_directions
from synergrasp.sim.dexgraspbench import (BenchmarkTester, DexGraspBenchOptions, _quaternion_angle, benchmark_grasps,
                                          derived_postures)
from synergrasp.sim.execute import approach_direction
from synergrasp.sim.options import BENCHMARK_SQUEEZE, ExecutionOptions
from synergrasp.spatial import axis_angle_matrix, matrix_to_quat, quat_multiply
from model_checks import BARRETT_WRAP_ROTATION, wrap_barrett

OBJECT = "cylinder:diameter=0.06,height=0.2"
R_OBJECT_ROOT = BARRETT_WRAP_ROTATION


@pytest.fixture(scope="module")
def barrett_wrap():
    """The Barrett closed around the cylinder from 2 mm off its palm (found on a static copy), and the same grasp
    0.3 m out of reach along its approach axis."""
    hand, obj = load_robot("barrett"), get_object(OBJECT)
    position, joints = wrap_barrett(hand, obj, 0.03)
    away = position - 0.3 * R_OBJECT_ROOT[:, 2]
    return hand, obj, np.stack([position, away]), np.stack([R_OBJECT_ROOT] * 2), np.stack([joints] * 2)


def _grasp_set(hand, position, rotation, joints) -> GraspSet:
    count = len(position)
    return GraspSet(hand="barrett", object=OBJECT, joint_names=hand.joint_names, position=position,
                    rotation=rotation, joints=joints, feasible=np.ones(count, bool), epsilon=np.zeros(count),
                    volume=np.zeros(count), penetration=np.zeros(count), contacts=np.zeros(count, np.int64))


def test_the_scene_has_the_benchmarks_numbers(barrett_wrap):
    hand, obj, *_ = barrett_wrap
    tester = BenchmarkTester(hand, obj)
    model, scene = tester.scene.model, tester.scene
    assert model.opt.timestep == 0.004 and model.opt.noslip_iterations == 2 and model.opt.impratio == 10
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert np.all(model.opt.gravity == 0)
    assert model.body_mass[scene.object_body] == pytest.approx(0.1, rel=1e-9)
    np.testing.assert_allclose(model.geom_friction[:, :2], [[0.6, 0.02]] * model.ngeom)
    assert np.all(model.geom_condim == 4) and np.all(model.geom_priority == 0)
    np.testing.assert_allclose(model.geom_solref[scene.hand_geoms], [[0.005, 1.0]] * len(scene.hand_geoms))
    np.testing.assert_allclose(model.geom_solimp[scene.hand_geoms, :3], [[0.5, 0.99, 0.0001]] * len(scene.hand_geoms))
    np.testing.assert_allclose(model.eq_solref[scene.weld], [0.02, 1.0])  # MuJoCo's default, the benchmark's weld


def test_derived_postures_open_and_close_the_closing_coordinates_about_the_grasp(barrett_wrap):
    hand, _, position, rotation, joints = barrett_wrap
    execution = ExecutionOptions(retreat=0.01, opening=0.1, closing=0.1)
    postures = derived_postures(hand, _grasp_set(hand, position, rotation, joints), execution)
    direction = closing_directions(hand)
    grasp = hand.actuated_from_joints(joints[0])
    np.testing.assert_allclose(hand.actuated_from_joints(postures.pregrasp_joints[0]),
                               hand.clip_actuated(grasp - 0.1 * direction), atol=1e-12)
    np.testing.assert_allclose(hand.actuated_from_joints(postures.squeeze_joints[0]),
                               hand.clip_actuated(grasp + 0.1 * direction), atol=1e-12)
    backed = rotation[0] @ approach_direction(hand, joints[0])
    np.testing.assert_allclose(postures.pregrasp_position[0], position[0] - 0.01 * backed, atol=1e-12)
    np.testing.assert_array_equal(postures.squeeze_position, position)


def test_a_wrapping_grasp_holds_and_one_out_of_reach_fails(barrett_wrap):
    hand, obj, position, rotation, joints = barrett_wrap
    postures = derived_postures(hand, _grasp_set(hand, position, rotation, joints),
                                ExecutionOptions(retreat=0.0, opening=BENCHMARK_SQUEEZE, closing=BENCHMARK_SQUEEZE))
    result = benchmark_grasps(hand, obj, postures, workers=1)
    assert result.success.tolist() == [True, False]
    assert result.translation[0] < 0.05 and result.angle[0] < 15.0
    assert result.translation[1] >= 0.05  # nothing holds it: the push carries it away
    assert result.contacts[0] >= 3 and result.contacts[1] == 0  # the fingers and palm on the cylinder, none away


def test_a_hand_deep_in_the_object_at_the_pregrasp_fails_unrun(barrett_wrap):
    hand, obj, position, rotation, joints = barrett_wrap
    sunk = position[:1] + 0.02 * rotation[0][:, 2]  # 2 cm further along the approach: the palm inside
    postures = replace(_grasp_set(hand, sunk, rotation[:1], joints[:1]), pregrasp_position=sunk,
                       pregrasp_rotation=rotation[:1], pregrasp_joints=joints[:1], squeeze_position=sunk,
                       squeeze_rotation=rotation[:1], squeeze_joints=joints[:1])
    held, translation, angle, depth = BenchmarkTester(hand, obj).run(postures, 0)
    assert not held and np.isinf(translation) and np.isinf(angle)
    assert depth > DexGraspBenchOptions().max_penetration


@pytest.mark.parametrize("degrees", [1.0, 10.0, 90.0])
def test_the_rotation_angle_is_the_angle_of_the_relative_rotation(degrees):
    """``q_end = q_rel q_start`` with ``q_rel`` a rotation by ``degrees`` about a random axis (as MuJoCo integrates
    an object's quaternion: continuously, no sign flip)."""
    rng = np.random.default_rng(int(degrees))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    start = matrix_to_quat(axis_angle_matrix(axis[::-1], rng.uniform(0, np.pi)))
    half = np.deg2rad(degrees) / 2
    end = quat_multiply(np.concatenate([[np.cos(half)], np.sin(half) * axis]), start)
    assert _quaternion_angle(start, end) == pytest.approx(degrees, abs=1e-6)


@pytest.mark.slow
def test_two_worker_processes_give_the_same_verdicts(barrett_wrap):
    hand, obj, position, rotation, joints = barrett_wrap
    shifts = np.random.default_rng(0).uniform(-0.005, 0.005, (4, 3))
    postures = derived_postures(hand, _grasp_set(hand, position[0] + shifts, np.stack([rotation[0]] * 4),
                                                 np.stack([joints[0]] * 4)))
    serial = benchmark_grasps(hand, obj, postures, workers=1, chunk=2)
    parallel = benchmark_grasps(hand, obj, postures, workers=2, chunk=2)
    np.testing.assert_array_equal(serial.success, parallel.success)
    np.testing.assert_array_equal(serial.translation, parallel.translation)


def test_validate_protocol_dexgraspbench_writes_verdicts_measures_and_settings(tmp_path, capsys, barrett_wrap):
    hand, _, position, rotation, joints = barrett_wrap
    grasps = _grasp_set(hand, position, rotation, joints)
    source, ours, theirs = tmp_path / "g.h5", tmp_path / "ours.h5", tmp_path / "bench.h5"
    write_grasps(source, grasps)
    assert main(["validate", str(source), "--out", str(ours), "--json"]) == 0
    capsys.readouterr()
    assert main(["validate", str(ours), "--protocol", "dexgraspbench", "--out", str(theirs), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert (summary["grasps"], summary["succeeded"]) == (2, 1)
    validated = read_grasps(theirs)
    assert validated.success.tolist() == [True, False]
    assert validated.attrs["sim_protocol"] == "dexgraspbench" and validated.attrs["sim_mass"] == 0.1
    assert "sim_hold_object" not in validated.attrs  # the earlier test's settings are replaced, not mixed
    assert validated.extra["sim_translation"][0] < 0.05 and validated.extra["sim_contacts"][0] >= 3


def test_validate_protocol_dexgraspbench_refuses_our_protocols_options(tmp_path, capsys, barrett_wrap):
    hand, _, position, rotation, joints = barrett_wrap
    grasps = _grasp_set(hand, position[:1], rotation[:1], joints[:1])
    path = tmp_path / "g.h5"
    write_grasps(path, grasps)
    assert main(["validate", str(path), "--protocol", "dexgraspbench", "--friction", "0.3"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--friction" in err[0]
    assert read_grasps(path).success is None
