"""Grasp generation: trial grid, the optimizer's Jacobian against finite differences, batched == looped, end to end."""

import numpy as np

from _generate_hand import SPHERE_RADIUS, make_test_hand
from synergrasp.generate import GraspProblem, generate_grasps, make_trials, solve
from synergrasp.generate.problem import initial_witness, linearize, retract
from synergrasp.generate.closing import CONTACT_GAP, approach, close, hand_fingers
from synergrasp.generate.sdf_grid import GridSignedDistance
from synergrasp.generate.trials import CLEARANCE, SPREAD_VALUES, grid_shape
from synergrasp.robots.hand_closing import actuated_bounds
from synergrasp.grasp.contacts import Tolerances, evaluate_grasps, hand_surface_points
from synergrasp.robots import load_robot
from synergrasp.robots.kinematics import body_poses
from synergrasp.objects.primitives import Box, Sphere

HAND = make_test_hand()
BALL = Sphere(radius=SPHERE_RADIUS)


def _proper(rotation):
    np.testing.assert_allclose(rotation @ np.swapaxes(rotation, -1, -2), np.broadcast_to(np.eye(3), rotation.shape), atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(rotation), 1.0, atol=1e-9)


def test_default_grid_is_13_by_7_by_7_and_other_counts_are_kept_exactly():
    assert grid_shape(637) == (13, 7, 7)
    for count in (1, 30, 100):
        trials = make_trials(HAND, BALL, positions=2, orientations=count)
        assert len(trials) == 2 * count


def test_trials_are_proper_open_clear_and_aim_the_palm_at_the_object():
    trials = make_trials(HAND, BALL, positions=1, orientations=40, seed=3)
    _proper(trials.rotation)
    np.testing.assert_allclose(trials.actuated, 0.0)  # the test hand has no spread coordinate
    poses = body_poses(HAND, np.zeros(3))
    samples = hand_surface_points(HAND, 0.004)
    points = trials.position[:, None] + np.einsum(
        "bij,nj->bni", trials.rotation, poses.position[samples.body] + np.einsum("nij,nj->ni", poses.rotation[samples.body], samples.local)
    )
    assert BALL.signed_distance(points).min() >= CLEARANCE
    palm = trials.position + trials.rotation @ np.array([0.0, 0.0, -0.055])
    approach = trials.rotation @ np.array([0.0, 0.0, 1.0])
    toward = trials.aim - palm
    cosine = np.einsum("bi,bi->b", approach, toward) / np.linalg.norm(toward, axis=1)
    assert np.all(cosine > 0.99)


def _random_state(count, rng):
    trials = make_trials(HAND, BALL, positions=1, orientations=count, seed=1)
    position = trials.position + rng.normal(scale=0.01, size=(count, 3))
    actuated = rng.uniform(-0.5, 0.5, size=(count, HAND.na))
    return position, trials.rotation, actuated


def test_jacobian_matches_finite_differences_on_a_half_space():
    # A half-space (a huge box face) has a constant normal, so Gauss-Newton's frozen normal is exact there.
    floor = Box(half_extents=(1.0, 1.0, 1.0), position=(0.0, 0.0, -1.0))
    problem = GraspProblem(HAND, floor)
    rng = np.random.default_rng(0)
    position, rotation, actuated = _random_state(4, rng)
    position[:, 2] = rng.uniform(0.05, 0.08, size=4)  # fingers near the face, some geoms below it
    witness = initial_witness(problem, position, rotation, actuated)
    contacting = rng.random((4, len(problem.geoms))) < 0.7
    for _ in range(3):  # let the witness points settle on each geom's deepest point
        witness = linearize(problem, position, rotation, actuated, witness, contacting).witness
    base = linearize(problem, position, rotation, actuated, witness, contacting)
    eps = 1e-6
    for k in range(problem.n_variables):
        step = np.zeros((4, problem.n_variables))
        step[:, k] = eps
        plus = linearize(problem, *retract(problem, position, rotation, actuated, step), base.witness, contacting, update_witness=False).residual
        minus = linearize(problem, *retract(problem, position, rotation, actuated, -step), base.witness, contacting, update_witness=False).residual
        np.testing.assert_allclose((plus - minus) / (2 * eps), base.jacobian[..., k], atol=1e-5)


def test_net_wrench_jacobian_matches_finite_differences_on_a_sphere():
    # On a ball the normals turn with the contact points: the rows' Jacobian includes the Hessian of sd.
    problem = GraspProblem(HAND, BALL)
    rng = np.random.default_rng(1)
    position, rotation, actuated = _random_state(3, rng)
    contacting = np.ones((3, len(problem.geoms)), dtype=bool)
    witness = initial_witness(problem, position, rotation, actuated)
    for _ in range(5):
        witness = linearize(problem, position, rotation, actuated, witness, contacting).witness
    base = linearize(problem, position, rotation, actuated, witness, contacting)
    wrench = slice(-6, None)
    eps = 1e-6
    for k in range(problem.n_variables):
        step = np.zeros((3, problem.n_variables))
        step[:, k] = eps
        plus = linearize(problem, *retract(problem, position, rotation, actuated, step), base.witness, contacting, update_witness=False)
        minus = linearize(problem, *retract(problem, position, rotation, actuated, -step), base.witness, contacting, update_witness=False)
        fd = (plus.residual[:, wrench] - minus.residual[:, wrench]) / (2 * eps)
        np.testing.assert_allclose(fd, base.jacobian[:, wrench, k], atol=1e-3)  # Hessian by differences


def test_batched_solve_equals_looped():
    problem = GraspProblem(HAND, BALL)
    trials = make_trials(HAND, BALL, positions=1, orientations=3, seed=2)
    batched = solve(problem, trials.position, trials.rotation, trials.actuated, iterations=15)
    for i in range(3):
        single = solve(problem, trials.position[i : i + 1], trials.rotation[i : i + 1], trials.actuated[i : i + 1], iterations=15)
        np.testing.assert_allclose(single.position[0], batched.position[i], atol=1e-10)
        np.testing.assert_allclose(single.actuated[0], batched.actuated[i], atol=1e-10)


def test_end_to_end_rows_are_valid_and_flags_agree_with_recomputed_checks():
    grasps = generate_grasps(HAND, BALL, positions=1, orientations=24, workers=1, iterations=10, restarts=1)
    assert len(grasps) == 24
    _proper(grasps.rotation)
    assert np.all(HAND.within_limits(grasps.joints))
    actuated = HAND.actuated_from_joints(grasps.joints)
    np.testing.assert_allclose(HAND.joints_from_actuated(actuated), grasps.joints, atol=1e-12)
    lower, upper = actuated_bounds(HAND)
    assert np.all((actuated >= lower - 1e-12) & (actuated <= upper + 1e-12))
    checks = evaluate_grasps(HAND, BALL, grasps.position, grasps.rotation, grasps.joints)
    np.testing.assert_array_equal(checks.feasible, grasps.feasible)
    np.testing.assert_allclose(checks.penetration, grasps.penetration)
    assert grasps.feasible.any()
    assert grasps.attrs["tolerance_penetration"] == 1e-3


def test_workers_give_the_same_rows_as_one_process(monkeypatch):
    from synergrasp.generate import engine

    monkeypatch.setattr(engine, "CHUNK_SIZE", 4)
    one = generate_grasps(HAND, BALL, positions=1, orientations=10, workers=1, iterations=5, restarts=1)
    two = generate_grasps(HAND, BALL, positions=1, orientations=10, workers=2, iterations=5, restarts=1)
    for column in ("position", "rotation", "joints", "feasible", "epsilon", "init_position", "iterations"):
        np.testing.assert_array_equal(getattr(two, column), getattr(one, column), err_msg=column)  # to the bit


def test_spread_cycles_through_its_values_on_the_barrett():
    barrett = load_robot("barrett")
    trials = make_trials(barrett, BALL, positions=1, orientations=8)
    spread = hand_fingers(barrett).spread
    assert list(spread) == [barrett.actuated_names.index("f1_spread")]
    np.testing.assert_allclose(trials.actuated[:, spread[0]], np.tile(SPREAD_VALUES, 2))
    np.testing.assert_allclose(np.delete(trials.actuated, spread, axis=1), 0.0)


def test_approach_stops_at_the_gap_and_closing_touches_or_reaches_the_limit():
    problem = GraspProblem(HAND, BALL)
    trials = make_trials(HAND, BALL, positions=1, orientations=12, seed=0)
    position, witness = approach(problem, trials)
    exact = evaluate_grasps(HAND, BALL, position, trials.rotation, HAND.joints_from_actuated(trials.actuated))
    np.testing.assert_allclose(exact.geom_distance.min(axis=1), CONTACT_GAP, atol=3e-4)
    actuated, _ = close(problem, position, trials.rotation, trials.actuated, witness)
    closed = evaluate_grasps(HAND, BALL, position, trials.rotation, HAND.joints_from_actuated(actuated))
    fingers = hand_fingers(HAND)
    lower, upper = actuated_bounds(HAND)
    limit = np.where(fingers.direction > 0, upper[fingers.coordinate], lower[fingers.coordinate])
    finger_gap = np.where(fingers.geoms[None], closed.geom_distance[:, None, :], np.inf).min(axis=2)
    touching = np.abs(finger_gap - CONTACT_GAP) < 3e-4
    at_limit = np.isclose(actuated[:, fingers.coordinate], limit)
    assert np.all(touching | at_limit)
    assert touching.any() and np.all(closed.penetration <= Tolerances().penetration)


def test_grid_signed_distance_interpolates_the_exact_one_with_its_own_gradient():
    grid = GridSignedDistance.build(BALL, spacing=0.002, padding=0.01)
    rng = np.random.default_rng(4)
    points = rng.uniform(-0.04, 0.04, size=(200, 3))
    sd, gradient = grid.signed_distance_and_gradient(points)
    np.testing.assert_allclose(sd, BALL.signed_distance(points), atol=2e-4)  # trilinear error ~ h^2 / (8 r)
    eps = 1e-7
    for axis in range(3):
        offset = np.zeros(3)
        offset[axis] = eps
        fd = (grid.signed_distance(points + offset) - grid.signed_distance(points - offset)) / (2 * eps)
        np.testing.assert_allclose(gradient[:, axis], fd, atol=1e-5)
    far = rng.normal(size=(50, 3))
    far = 0.2 * far / np.linalg.norm(far, axis=1, keepdims=True)
    assert np.all(grid.signed_distance(far) <= BALL.signed_distance(far) + 1e-12)  # a lower bound outside the grid


def test_a_mesh_grid_is_exact_near_the_surface_and_a_lower_bound_with_the_right_sign_beyond():
    import trimesh

    from synergrasp.objects.mesh import Mesh

    box = trimesh.creation.box(extents=(0.08, 0.05, 0.03))
    mesh = Mesh(box.vertices, box.faces, source="box")
    banded = GridSignedDistance.build(mesh, spacing=0.003, padding=0.03)
    exact = GridSignedDistance.build(mesh, spacing=0.003, padding=0.03, band=1e3)  # every node exact
    near = np.abs(exact.values) < 0.01
    np.testing.assert_array_equal(banded.values[near], exact.values[near])
    assert np.all(np.abs(banded.values) <= np.abs(exact.values) + 1e-12)
    np.testing.assert_array_equal(np.sign(banded.values), np.sign(exact.values))
    assert np.mean(banded.values != exact.values) > 0.3  # the far nodes were not computed exactly


def test_grid_signed_distance_of_a_point_does_not_depend_on_the_rest_of_the_batch():
    grid = GridSignedDistance.build(BALL, spacing=0.002, padding=0.01)
    inside = np.array([[0.0, 0.0, 0.0], [0.01, -0.005, 0.002]])
    far = np.array([[1.0, 0.0, 0.0]])  # outside the grid's box
    alone = grid.signed_distance(inside)
    assert np.all(alone < 0)
    np.testing.assert_array_equal(grid.signed_distance(np.concatenate([inside, far]))[:2], alone)
    sd, gradient = grid.signed_distance_and_gradient(np.concatenate([inside, far]))
    np.testing.assert_array_equal(gradient[:2], grid.signed_distance_and_gradient(inside)[1])


def test_a_run_resumed_from_the_chunks_an_interrupted_one_kept_gives_the_uninterrupted_rows(monkeypatch):
    """Rows of chunks 0 and 2 of 3 given as ``resume``: only chunk 1 is solved again, and the result equals the
    run that was never interrupted, trial by trial; rows of another seed are refused."""
    import pytest

    from synergrasp.errors import InvalidParameterError
    from synergrasp.generate import engine

    monkeypatch.setattr(engine, "CHUNK_SIZE", 4)
    settings = dict(positions=1, orientations=10, workers=1, iterations=5, restarts=1)
    whole = generate_grasps(HAND, BALL, **settings)
    np.testing.assert_array_equal(whole.extra["trial"], np.arange(10))
    kept = whole.select(np.r_[8:10, 0:4])  # as a checkpoint holds them: chunks in completion order
    solved = []
    original = engine._solve_chunk
    monkeypatch.setattr(engine, "_solve_chunk",
                        lambda state, index: solved.append(index.tolist()) or original(state, index))
    resumed = generate_grasps(HAND, BALL, **settings, resume=kept)
    assert solved == [[4, 5, 6, 7]]
    for column in ("position", "rotation", "joints", "feasible", "epsilon", "init_position", "iterations"):
        np.testing.assert_array_equal(getattr(resumed, column), getattr(whole, column), err_msg=column)
    np.testing.assert_array_equal(resumed.extra["trial"], np.arange(10))
    with pytest.raises(InvalidParameterError, match="seed"):
        generate_grasps(HAND, BALL, **settings, seed=1, resume=kept)
