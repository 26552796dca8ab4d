"""Synthetic demonstrator, hand HDF5 round trip, mapping end to end on a few demonstrations, arm synergies."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from synergrasp.demonstration.human_arm import human_hand_model
from synergrasp.demonstration.synthetic import (_palm_pose, _tracker_orientation, demonstration_plan,
                                               synthesize_demonstrations)
from synergrasp.io.demonstration import read_hand_recording
from synergrasp.io.robot_grasps import read_robot_grasps, write_robot_grasps
from synergrasp.mapping.demonstrations import map_demonstrations
from synergrasp.mapping.hand import palm_to_palm
from synergrasp.robots import load_robot
from synergrasp.robots.human_hand import DEFAULT_HAND_LENGTH
from synergrasp.spatial import (matrix_to_quat, quat_mean, quat_multiply, quat_normalize, quat_to_matrix,
                                          rotation_angle)
from synergrasp.synergy.arm import CartesianSynergies


def test_plan_covers_taxonomy_and_counts():
    plan = demonstration_plan(5, 0)
    assert len(plan) >= 38
    pairs = {(t.family, t.grasp_type) for t in plan}
    assert pairs == {("sphere", "power"), ("sphere", "precision"), ("cylinder", "power"), ("cylinder", "precision"),
                     ("box", "lateral")}
    assert {t.subject for t in plan} == set(range(5))


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    """Six demonstrations (all three grasp types, all three object families) of one subject: the synthesis costs per
    subject (one reach loop each), the mapping mostly per CLIK step, not per demonstration."""
    out = tmp_path_factory.mktemp("demo")
    path, rec = synthesize_demonstrations(out, n_subjects=1, seed=1, n_demonstrations=6)
    assert set(rec.grasp_type) == {"power", "precision", "lateral"}
    return out, path, rec


@pytest.mark.slow
def test_hand_file_round_trip_and_fingertips_near_surface(demo):
    out, path, rec = demo
    back = read_hand_recording(path)
    np.testing.assert_array_equal(back.fingertips, rec.fingertips)
    assert back.grasp_type == rec.grasp_type and back.object_spec == rec.object_spec


@pytest.fixture(scope="module")
def mapped_demo(demo):
    return map_demonstrations(demo[0], workers=2)


@pytest.mark.slow
def test_map_writes_what_the_networks_need(demo, mapped_demo, tmp_path):
    out, _, rec = demo
    grasps = mapped_demo
    write_robot_grasps(tmp_path / "g.h5", grasps)
    back = read_robot_grasps(tmp_path / "g.h5")
    assert back.columns["hand_synergies"].shape == (len(rec), 3)
    assert back.columns["arm_synergies"].shape == (len(rec), 2)
    mean = back.attrs["hand_synergy_mean"]
    comps = back.attrs["hand_synergy_components"]
    # the synergies are the PCA of the placed grasps that hold: the basis' mean is their mean, their coefficients
    # the projections onto it
    held = back.columns["physics_hold"].astype(bool)
    assert held.sum() >= 4 and held.sum() <= len(rec)
    motors = back.columns["hand_motors"][held]
    np.testing.assert_allclose(mean, motors.mean(axis=0), atol=1e-12)
    np.testing.assert_allclose(back.columns["hand_synergies"][held], (motors - mean) @ comps.T, atol=1e-12)
    # placement moves the palm, never turns it: the mapped orientation (already turned to its group's azimuth) stays
    turn = quat_to_matrix(back.columns["palm_quaternion"]) @ np.swapaxes(
        quat_to_matrix(back.columns["mapped_palm_quaternion"]), 1, 2)
    np.testing.assert_allclose(turn, np.broadcast_to(np.eye(3), turn.shape), atol=1e-9)
    assert back.columns["hand_synergy_joints"].shape == (len(rec), 20)
    assert np.all(back.columns["palm_position_error_direct"] <= back.columns["palm_position_error_human_like"] + 1e-3)


def _one_dimensional_orientations(reference: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Quaternions q = q_rel(alpha) * reference with q_rel's vector part alpha * e (alpha in +-pairs, so the set's mean
    orientation is ``reference`` exactly), rows' signs flipped at random; returns (alpha (N,), q (N, 4))."""
    alpha = rng.uniform(0.05, 0.4, 10)
    alpha = np.concatenate([alpha, -alpha])
    e = np.array([0.0, 0.6, 0.8])
    relative = np.concatenate([np.sqrt(1 - alpha[:, None] ** 2), alpha[:, None] * e], axis=1)
    q = quat_multiply(relative, reference)
    return alpha, q * rng.choice([-1.0, 1.0], (len(q), 1))


def test_arm_synergies_exact_on_one_dimensional_data():
    rng = np.random.default_rng(0)
    alpha = rng.normal(size=(20, 1))
    p = np.array([0.1, 0.0, 0.05]) + alpha * np.array([0.6, 0.0, 0.8]) * 0.05
    eps = np.array([0.1, 0.2, 0.0]) + alpha * np.array([0.0, 0.6, 0.8]) * 0.1
    q = np.concatenate([np.sqrt(1 - np.sum(eps**2, axis=1, keepdims=True)), eps], axis=1)
    q[::2] *= -1  # sign flips: the same rotations
    syn = CartesianSynergies(reference="identity").fit(p, q)  # eqs. (5)-(8) as printed, on data of their form
    p_err, o_err = syn.reconstruction_error(p, q)
    assert p_err.max() < 1e-12 and o_err.max() < 1e-6
    position, quaternion = syn.inverse_transform(syn.transform(p, q))
    np.testing.assert_allclose(quaternion, quat_normalize(q), atol=1e-9)
    np.testing.assert_allclose(np.abs(syn.transform(p, q)[:, 1]), np.abs(alpha[:, 0] - alpha.mean()) * 0.1, atol=1e-12)


@pytest.mark.parametrize("turn", [0.3, np.pi - 0.02])  # palm near the object frame, and palm facing down
def test_arm_synergies_relative_to_the_mean_orientation(turn):
    """Orientations one-dimensional about their mean, whatever the mean: alpha_eps is +-the generating coefficient,
    the same for q and -q, and the reconstruction is exact."""
    rng = np.random.default_rng(1)
    reference = np.array([np.cos(turn / 2), *(np.sin(turn / 2) * np.array([0.96, 0.0, 0.28]))])
    alpha, q = _one_dimensional_orientations(reference, rng)
    p = rng.normal(size=(len(q), 3)) * 0.01
    syn = CartesianSynergies().fit(p, q)
    np.testing.assert_allclose(syn.orientation_reference_, quat_normalize(reference), atol=1e-12)
    coefficient = syn.transform(p, q)[:, 1]
    np.testing.assert_allclose(coefficient * np.sign(coefficient[0] * alpha[0]), alpha, atol=1e-12)
    np.testing.assert_allclose(syn.transform(p, -q), syn.transform(p, q), atol=1e-12)
    _, o_err = syn.reconstruction_error(p, q)
    assert o_err.max() < 1e-6
    again = CartesianSynergies.from_arrays(syn.to_arrays())
    np.testing.assert_allclose(again.transform(p, q), syn.transform(p, q), atol=1e-15)


def test_palm_facing_down_splits_alpha_eps_only_without_the_reference():
    """The failure the mean reference fixes: rotations about 180 degrees from the object frame (eta about 0) whose
    noise flips the sign of eta. Taken with eta >= 0 (reference identity) the vector parts jump between e and -e,
    alpha_eps falls into two clusters about 2 apart; relative to the mean it spans only the noise."""
    rng = np.random.default_rng(2)
    axis = np.array([0.96, 0.0, 0.28])
    angle = np.pi + rng.normal(0.0, 0.03, 30)
    q = np.concatenate([np.cos(angle / 2)[:, None], np.sin(angle / 2)[:, None] * axis], axis=1)
    p = rng.normal(size=(len(q), 3)) * 0.01
    literal = CartesianSynergies(reference="identity").fit(p, q).transform(p, q)[:, 1]
    relative = CartesianSynergies().fit(p, q).transform(p, q)[:, 1]
    assert np.ptp(literal) > 1.9
    half_turn = np.sin((angle - np.pi) / 2)  # the vector part's length along the axis, relative to 180 degrees
    np.testing.assert_allclose(np.abs(relative), np.abs(half_turn - half_turn.mean()), atol=1e-3)


def test_quat_mean_agrees_with_scipy_and_ignores_signs():
    rng = np.random.default_rng(3)
    rotations = Rotation.from_rotvec(rng.normal(0.0, 0.4, (25, 3))) * Rotation.from_rotvec([0.0, 3.0, 0.5])
    q = np.roll(rotations.as_quat(), 1, axis=1)  # scipy is scalar-last
    q_mean = quat_mean(q * rng.choice([-1.0, 1.0], (len(q), 1)))
    expected = quat_normalize(np.roll(rotations.mean().as_quat(), 1))
    np.testing.assert_allclose(q_mean, expected, atol=1e-10)


def test_one_palm_orientation_family_and_one_alpha_eps_cluster_per_family_and_grasp_type():
    """The demonstrator's palm orientations, with the tracker's noise and mapped to the SVH palm as the mapping does,
    stay within 25 degrees of their family + grasp type's mean, and each family + grasp type's alpha_eps spans under
    a quarter of the range (the SVH palm of a grasp from above is about 180 degrees from the object frame)."""
    rng = np.random.default_rng(0)
    plan = demonstration_plan(5, 0)
    R = np.array([_palm_pose(task, DEFAULT_HAND_LENGTH, rng)[1] for task in plan])
    R = _tracker_orientation(R, rng) @ palm_to_palm(load_robot("schunk_svh"), human_hand_model(DEFAULT_HAND_LENGTH)).T
    q = matrix_to_quat(R)
    groups = np.array([f"{t.family}/{t.grasp_type}" for t in plan])
    alpha_eps = CartesianSynergies().fit(rng.normal(size=(len(q), 3)), q).transform(np.zeros((len(q), 3)), q)[:, 1]
    for group in np.unique(groups):
        rows = groups == group
        spread = rotation_angle(R[rows], quat_to_matrix(quat_mean(q[rows])))
        assert spread.max() < np.deg2rad(25), group
        assert np.ptp(alpha_eps[rows]) < 0.25 * np.ptp(alpha_eps), group


@pytest.mark.slow
def test_arm_recordings_as_mvn_exports_them_map_the_same(demo, mapped_demo, tmp_path):
    """The same reaches in files shaped like real MVN exports (calibration frames of every type, the full body,
    gloves, joint angles) map to the same robot grasps."""
    import shutil

    from _mvn_export import write_mvn_export

    from synergrasp.demonstration.mvnx import read_mvnx

    out, _, rec = demo
    copy = tmp_path / "exported"
    shutil.copytree(out, copy)
    for name in rec.arm_recording:
        write_mvn_export(copy / name, read_mvnx(out / name))
    exported = map_demonstrations(copy, workers=2)
    for name, column in mapped_demo.columns.items():
        if np.asarray(column).dtype.kind in "fc":
            np.testing.assert_allclose(exported.columns[name], column, atol=1e-9, err_msg=name)
        else:
            np.testing.assert_array_equal(exported.columns[name], column, err_msg=name)
