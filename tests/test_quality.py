"""Ferrari-Canny quality: analytic answers, physical invariances, batched == looped, fast path == reference."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial.transform import Rotation

import synergrasp.grasp.quality as quality
from synergrasp.errors import InvalidParameterError
from synergrasp.grasp.quality import (
    FORCE_CLOSURE_TOLERANCE,
    contact_wrenches,
    ferrari_canny,
    ferrari_canny_batch,
    tangent_basis,
)

RADIUS = 0.05  # [m]


def equator_contacts(count: int, radius: float = RADIUS) -> tuple[np.ndarray, np.ndarray]:
    """``count`` contacts evenly spaced on the equator of a sphere centred at the origin, inward normals."""
    angles = 2 * np.pi * np.arange(count) / count
    points = radius * np.stack([np.cos(angles), np.sin(angles), np.zeros(count)], axis=1)
    return points, -points / radius


def cube_contacts(half_side: float, offset: float) -> tuple[np.ndarray, np.ndarray]:
    """12 contacts on a cube centred at the origin, two per face, shifted by +-offset along a cyclic tangent axis.

    The face normal to axis k holds contacts at (+-half_side) e_k +- offset e_(k+1). Frictionless, each pair of
    opposite faces gives the wrenches (+-1 along force k, +-offset/L along torque k+2), all four sign pairs.
    """
    points, normals = [], []
    for axis in range(3):
        tangent = (axis + 1) % 3
        for side in (1.0, -1.0):
            for shift in (1.0, -1.0):
                point = np.zeros(3)
                point[axis], point[tangent] = side * half_side, shift * offset
                normal = np.zeros(3)
                normal[axis] = -side
                points.append(point)
                normals.append(normal)
    return np.array(points), np.array(normals)


def random_grasps(rng: np.random.Generator, batch: int, contacts: int, spread: float = 3.0):
    """Contacts on a sphere of radius RADIUS around a random pole, slightly off the surface, inward radial normals."""
    pole = rng.normal(size=(batch, 1, 3))
    directions = pole / np.linalg.norm(pole, axis=-1, keepdims=True) + spread * rng.normal(size=(batch, contacts, 3))
    directions /= np.linalg.norm(directions, axis=-1, keepdims=True)
    points = RADIUS * directions + 0.005 * rng.normal(size=(batch, contacts, 3))
    return points, -directions


def strictly_inside_by_lp(wrenches: np.ndarray) -> bool:
    """Independent force-closure test: full rank and the origin a convex combination with all weights > 0."""
    if np.linalg.matrix_rank(wrenches, tol=1e-9) < 6:
        return False
    count = len(wrenches)
    # variables: weights (count), margin s; maximize s s.t. weights >= s, W^T weights = 0, sum weights = 1
    cost = np.zeros(count + 1)
    cost[-1] = -1.0
    equality = np.zeros((7, count + 1))
    equality[:6, :count] = wrenches.T
    equality[6, :count] = 1.0
    inequality = np.hstack([-np.eye(count), np.ones((count, 1))])
    result = linprog(cost, A_ub=inequality, b_ub=np.zeros(count), A_eq=equality, b_eq=np.r_[np.zeros(6), 1.0],
                     bounds=[(0, None)] * count + [(None, None)])
    return result.status == 0 and -result.fun > 1e-9


def test_tangent_basis_is_right_handed_orthonormal():
    normals = Rotation.random(50, random_state=1).apply([0.0, 0.0, 1.0])
    t1, t2 = tangent_basis(normals)
    frames = np.stack([t1, t2, normals], axis=-1)
    np.testing.assert_allclose(np.einsum("bji,bjk->bik", frames, frames), np.broadcast_to(np.eye(3), (50, 3, 3)),
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(frames), 1.0, atol=1e-12)


def test_cone_edges_have_unit_normal_component_and_friction_tangent():
    points, normals = equator_contacts(3)
    wrenches = contact_wrenches(points[None], normals[None], np.zeros((1, 3)), RADIUS, friction=0.3, cone_edges=8)
    forces = wrenches[0, :, :, :3]
    normal_part = np.einsum("ngc,nc->ng", forces, normals)
    np.testing.assert_allclose(normal_part, 1.0)
    tangential = forces - normal_part[..., None] * normals[:, None, :]
    np.testing.assert_allclose(np.linalg.norm(tangential, axis=-1), 0.3)
    torques = wrenches[0, :, :, 3:] * RADIUS
    np.testing.assert_allclose(torques, np.cross(points[:, None, :], forces), atol=1e-15)


def test_three_frictional_contacts_on_equator_are_force_closure():
    points, normals = equator_contacts(3)
    result = ferrari_canny(points, normals, np.zeros(3), RADIUS, friction=0.5)
    assert result.force_closure
    assert result.epsilon > 0.01 and result.volume > 0


@pytest.mark.parametrize("seed", range(5))
def test_three_frictionless_contacts_are_never_force_closure(seed):
    rng = np.random.default_rng(seed)
    points, normals = random_grasps(rng, 1, 3)
    result = ferrari_canny(points[0], normals[0], np.zeros(3), RADIUS, friction=0.0)
    assert result == quality.GraspQuality(0.0, 0.0, False)
    equator = ferrari_canny(*equator_contacts(3), np.zeros(3), RADIUS, friction=0.0)
    assert not equator.force_closure


def test_antipodal_pair_needs_soft_finger_torsion():
    points = np.array([[RADIUS, 0.0, 0.0], [-RADIUS, 0.0, 0.0]])
    normals = -points / RADIUS
    hard = ferrari_canny(points, normals, np.zeros(3), RADIUS, friction=0.5)
    soft = ferrari_canny(points, normals, np.zeros(3), RADIUS, friction=0.5, torsion=0.005)
    assert not hard.force_closure and hard.epsilon == 0.0
    assert soft.force_closure and soft.epsilon > 0


def test_six_frictionless_face_contacts_are_not_force_closure():
    # 6 wrenches cannot positively span R^6 (7 are needed), whatever their placement.
    points, normals = cube_contacts(0.04, 0.01)
    result = ferrari_canny(points[::2], normals[::2], np.zeros(3), RADIUS, friction=0.0)
    assert not result.force_closure


@pytest.mark.parametrize(("half_side", "offset", "torque_scale"),
                         [(0.05, 0.02, 0.05), (0.05, 0.02, 0.1), (0.03, 0.01, 0.04), (0.05, 0.04, 0.02)])
def test_cube_grasp_matches_analytic_l1_quality(half_side, offset, torque_scale):
    # The L1 space is the free sum of three rectangles [-1, 1] x [-beta, beta] in orthogonal planes (beta = offset / L):
    # its support is max_k (|u_k1| + beta |u_k2|), minimal over unit u at min(1, beta) / sqrt(3); its volume is
    # 2! 2! 2! / 6! * (4 beta)^3.
    beta = offset / torque_scale
    points, normals = cube_contacts(half_side, offset)
    result = ferrari_canny(points, normals, np.zeros(3), torque_scale, friction=0.0)
    assert result.force_closure
    np.testing.assert_allclose(result.epsilon, min(1.0, beta) / np.sqrt(3), rtol=1e-9)
    np.testing.assert_allclose(result.volume, 8 / 720 * (4 * beta) ** 3, rtol=1e-9)


@pytest.mark.parametrize(("offset", "torque_scale"), [(0.02, 0.05), (0.04, 0.02)])
def test_cube_grasp_matches_analytic_linf_quality(offset, torque_scale):
    # The L-infinity space is the product of three zonogons with generators (+-1, +-beta): support
    # 2 max(|x|, beta |y|) per plane, inradius 2 beta / sqrt(1 + beta^2), area 8 beta each.
    beta = offset / torque_scale
    points, normals = cube_contacts(0.05, offset)
    result = ferrari_canny(points, normals, np.zeros(3), torque_scale, friction=0.0, wrench_space="Linf")
    np.testing.assert_allclose(result.epsilon, 2 * beta / np.sqrt(1 + beta**2), rtol=1e-9)
    np.testing.assert_allclose(result.volume, (8 * beta) ** 3, rtol=1e-9)


def test_torque_limited_epsilon_scales_inversely_with_torque_scale():
    points, normals = cube_contacts(0.05, 0.01)
    small = ferrari_canny(points, normals, np.zeros(3), 0.05, friction=0.0)
    large = ferrari_canny(points, normals, np.zeros(3), 0.10, friction=0.0)
    np.testing.assert_allclose(large.epsilon, small.epsilon / 2, rtol=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_epsilon_invariant_to_translating_grasp_and_center(seed):
    rng = np.random.default_rng(seed)
    points, normals = random_grasps(rng, 8, 5)
    center = rng.normal(scale=0.01, size=3)
    shift = rng.normal(scale=0.5, size=3)
    here = ferrari_canny_batch(points, normals, center, RADIUS)
    there = ferrari_canny_batch(points + shift, normals, center + shift, RADIUS)
    assert here.force_closure.any()
    np.testing.assert_array_equal(here.force_closure, there.force_closure)
    np.testing.assert_allclose(there.epsilon, here.epsilon, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(there.volume, here.volume, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_epsilon_invariant_to_rotating_everything(seed):
    # Frictionless, so the result does not depend on how each cone's edges are placed around its normal.
    rotation = Rotation.random(random_state=seed)
    points, normals = cube_contacts(0.05, 0.02)
    center = np.array([0.003, -0.002, 0.001])
    reference = ferrari_canny(points, normals, center, RADIUS, friction=0.0)
    rotated = ferrari_canny(rotation.apply(points), rotation.apply(normals), rotation.apply(center), RADIUS,
                            friction=0.0)
    np.testing.assert_allclose(rotated.epsilon, reference.epsilon, rtol=1e-9)
    np.testing.assert_allclose(rotated.volume, reference.volume, rtol=1e-9)


@pytest.mark.parametrize("options", [dict(), dict(friction=0.3, cone_edges=6, torsion=0.004)])
def test_batched_equals_looped(options):
    rng = np.random.default_rng(7)
    points, normals = random_grasps(rng, 30, 5)
    mask = rng.random((30, 5)) < 0.8
    mask[0] = False
    centers = rng.normal(scale=0.005, size=(30, 3))
    scales = rng.uniform(0.03, 0.08, size=30)
    batched = ferrari_canny_batch(points, normals, centers, scales, mask, **options)
    for b in range(30):
        single = ferrari_canny(points[b, mask[b]], normals[b, mask[b]], centers[b], scales[b], **options)
        assert batched[b].force_closure == single.force_closure
        np.testing.assert_allclose(batched.epsilon[b], single.epsilon, rtol=1e-12, atol=0)
        np.testing.assert_allclose(batched.volume[b], single.volume, rtol=1e-12, atol=0)
    assert 0 < batched.force_closure.sum() < 30


def test_linf_batched_equals_looped():
    rng = np.random.default_rng(8)
    points, normals = random_grasps(rng, 4, 3)
    batched = ferrari_canny_batch(points, normals, np.zeros(3), RADIUS, friction=0.5, cone_edges=4,
                                  wrench_space="Linf")
    for b in range(4):
        single = ferrari_canny(points[b], normals[b], np.zeros(3), RADIUS, friction=0.5, cone_edges=4,
                               wrench_space="Linf")
        np.testing.assert_allclose(batched.epsilon[b], single.epsilon, rtol=1e-12)


def test_linf_space_contains_l1_space():
    # Each normal force <= 1 allows more than their sum <= 1: the L-infinity epsilon is never smaller.
    rng = np.random.default_rng(9)
    points, normals = random_grasps(rng, 6, 3)
    l1 = ferrari_canny_batch(points, normals, np.zeros(3), RADIUS, cone_edges=4)
    linf = ferrari_canny_batch(points, normals, np.zeros(3), RADIUS, cone_edges=4, wrench_space="Linf")
    np.testing.assert_array_equal(l1.force_closure, linf.force_closure)
    assert np.all(linf.epsilon >= l1.epsilon - 1e-12)
    assert np.all(linf.volume >= l1.volume - 1e-12)


def test_force_closure_agrees_with_linear_program():
    rng = np.random.default_rng(11)
    points, normals = random_grasps(rng, 40, 4, spread=1.0)
    result = ferrari_canny_batch(points, normals, np.zeros(3), RADIUS)
    wrenches = contact_wrenches(points, normals, np.zeros((40, 3)), RADIUS).reshape(40, -1, 6)
    by_lp = np.array([strictly_inside_by_lp(w) for w in wrenches])
    assert 0 < by_lp.sum() < 40
    np.testing.assert_array_equal(result.force_closure, by_lp)


def test_epsilon_ball_is_inside_and_bounded_by_support_function():
    rng = np.random.default_rng(12)
    points, normals = equator_contacts(4)
    result = ferrari_canny(points, normals, np.zeros(3), RADIUS)
    wrenches = contact_wrenches(points[None], normals[None], np.zeros((1, 3)), RADIUS)[0].reshape(-1, 6)
    directions = rng.normal(size=(300, 6))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    support = (directions @ wrenches.T).max(axis=1)
    assert result.epsilon <= support.min() + 1e-12
    for direction in directions[:10]:  # points on the epsilon ball are convex combinations of the wrenches
        target = 0.999 * result.epsilon * direction
        lp = linprog(np.zeros(len(wrenches)), A_eq=np.vstack([wrenches.T, np.ones(len(wrenches))]),
                     b_eq=np.r_[target, 1.0], bounds=[(0, None)] * len(wrenches))
        assert lp.status == 0


def test_precheck_does_not_change_results(monkeypatch):
    rng = np.random.default_rng(13)
    points, normals = random_grasps(rng, 60, 5, spread=1.0)
    mask = rng.random((60, 5)) < 0.8
    fast = ferrari_canny_batch(points, normals, np.zeros(3), RADIUS, mask)
    monkeypatch.setattr(quality, "_maybe_force_closure", lambda wrenches, active: np.ones(len(wrenches), bool))
    reference = ferrari_canny_batch(points, normals, np.zeros(3), RADIUS, mask)
    np.testing.assert_array_equal(fast.force_closure, reference.force_closure)
    np.testing.assert_array_equal(fast.epsilon, reference.epsilon)
    np.testing.assert_array_equal(fast.volume, reference.volume)


def test_the_descent_proves_grasps_not_force_closure_that_the_candidate_planes_miss(monkeypatch):
    """The Frank-Wolfe search for a separating plane rejects grasps the fixed candidate planes (the mean wrench,
    the axes) let through to the hull, and never one a linear program finds force closure."""
    rng = np.random.default_rng(14)
    points, normals = random_grasps(rng, 200, 5, spread=1.0)
    wrenches = contact_wrenches(points, normals, np.zeros((200, 3)), RADIUS).reshape(200, -1, 6)
    active = np.ones(wrenches.shape[:2], dtype=bool)
    by_lp = np.array([strictly_inside_by_lp(w) for w in wrenches])
    with_descent = quality._maybe_force_closure(wrenches, active)
    monkeypatch.setattr(quality, "_separated_by_descent", lambda w, on, start: np.zeros(len(w), dtype=bool))
    candidates_only = quality._maybe_force_closure(wrenches, active)
    assert np.all(with_descent <= candidates_only) and np.all(with_descent >= by_lp)
    assert (candidates_only & ~with_descent).sum() >= 0.5 * (candidates_only & ~by_lp).sum() > 0


def test_degenerate_grasps_give_zero_without_exception():
    points, normals = equator_contacts(4)
    batch_points = np.stack([points, points, np.zeros((4, 3)) + [RADIUS, 0, 0]])
    batch_normals = np.stack([normals, normals, np.tile([-1.0, 0.0, 0.0], (4, 1))])
    mask = np.array([[False] * 4, [True, False, False, False], [True] * 4])  # none, one contact, 4 identical
    result = ferrari_canny_batch(batch_points, batch_normals, np.zeros(3), RADIUS, mask)
    np.testing.assert_array_equal(result.epsilon, 0.0)
    np.testing.assert_array_equal(result.volume, 0.0)
    assert not result.force_closure.any()
    empty = ferrari_canny_batch(np.zeros((0, 4, 3)), np.ones((0, 4, 3)), np.zeros(3), RADIUS)
    assert empty.epsilon.shape == (0,) and len(empty) == 0


def test_force_closure_means_epsilon_above_tolerance():
    rng = np.random.default_rng(14)
    points, normals = random_grasps(rng, 30, 4)
    result = ferrari_canny_batch(points, normals, np.zeros(3), RADIUS)
    np.testing.assert_array_equal(result.force_closure, result.epsilon > FORCE_CLOSURE_TOLERANCE)
    assert np.all(result.volume[~result.force_closure] == 0)
    assert np.all(result.volume[result.force_closure] > 0)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(friction=-0.1), "friction"),
        (dict(cone_edges=2), "cone_edges"),
        (dict(wrench_space="L2"), "wrench_space"),
        (dict(torsion=-1.0), "torsion"),
        (dict(torque_scale=0.0), "torque_scale"),
        (dict(normals=np.zeros((3, 3))), "normals"),
        (dict(points=np.zeros((3, 2))), "points"),
        (dict(center=np.zeros(2)), "center"),
    ],
)
def test_invalid_parameters_are_named(kwargs, name):
    points, normals = equator_contacts(3)
    arguments = dict(points=points, normals=normals, center=np.zeros(3), torque_scale=RADIUS) | kwargs
    with pytest.raises(InvalidParameterError, match=f"'{name}'"):
        ferrari_canny(**arguments)


def test_batch_rejects_mask_of_wrong_shape():
    points, normals = random_grasps(np.random.default_rng(0), 2, 3)
    with pytest.raises(InvalidParameterError, match="'mask'"):
        ferrari_canny_batch(points, normals, np.zeros(3), RADIUS, np.ones((2, 4), bool))
