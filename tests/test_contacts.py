"""Exact checks (synergrasp.grasp.contacts) on a hand placed by hand around a sphere, with analytic answers."""

import numpy as np
import pytest

from _generate_hand import CAPSULE_RADIUS, SPHERE_RADIUS, make_test_hand
from synergrasp.grasp import contacts
from synergrasp.grasp.contacts import (Tolerances, evaluate_grasps, grasp_penetration, hand_collision_geoms,
                                       hand_surface_points)
from synergrasp.grasp.quality import ferrari_canny
from synergrasp.objects.primitives import Sphere

HAND = make_test_hand()
BALL = Sphere(radius=SPHERE_RADIUS)


def _evaluate(shift, joints=np.zeros(3)):
    return evaluate_grasps(HAND, BALL, np.asarray(shift, dtype=float), np.eye(3), joints)


def test_fingertips_on_the_equator_are_feasible_with_the_analytic_epsilon():
    result = _evaluate((0.0, 0.0, 0.0))
    assert result.feasible[0] and result.contacts[0] == 3 and result.site_contacts[0] == 3
    assert result.penetration[0] == pytest.approx(0.0, abs=1e-9)
    angles = 2 * np.pi * np.arange(3) / 3
    points = SPHERE_RADIUS * np.stack([np.cos(angles), np.sin(angles), np.zeros(3)], axis=1)
    expected = ferrari_canny(points, -points / SPHERE_RADIUS, np.zeros(3), SPHERE_RADIUS)
    # the capsules touch the ball along a flat direction (gap ~ z^2 / 2r): the witness lands within a millimetre
    fingers = [HAND.tree.body_names.index(f"f{i}") for i in range(3)]
    links = [g for g, geom in enumerate(hand_collision_geoms(HAND)) if geom.body in fingers]
    np.testing.assert_array_equal(np.flatnonzero(result.contact_mask[0]), links)
    np.testing.assert_allclose(result.contact_points[0, links], points, atol=1e-3)
    np.testing.assert_allclose(np.linalg.norm(result.contact_points[0, links], axis=1), SPHERE_RADIUS, atol=1e-12)
    assert result.epsilon[0] == pytest.approx(expected.epsilon, rel=0.05)


@pytest.mark.parametrize(("lift", "expected"), [(0.0, 1), (0.003, 0)])
def test_a_link_touching_between_its_sites_counts_one_contact(lift, expected):
    # a small ball against the outer side of finger 0's capsule, 1 cm above its contact site: one link touches
    radius = 0.01
    centre = (SPHERE_RADIUS + 2 * CAPSULE_RADIUS + radius + lift, 0.0, 0.01)
    result = evaluate_grasps(HAND, Sphere(radius=radius, position=centre), np.zeros(3), np.eye(3), np.zeros(3))
    assert result.contacts[0] == expected and result.site_contacts[0] == 0
    assert result.penetration[0] == 0.0
    if expected:
        link = [g.name for g in hand_collision_geoms(HAND)].index("f0_link")
        assert result.contact_mask[0, link]
        # inward normal of the ball at the touch point (+x); the witness is within a millimetre along the flat gap
        np.testing.assert_allclose(result.contact_normals[0, link], [1.0, 0.0, 0.0], atol=0.1)
        np.testing.assert_allclose(result.contact_points[0, link], [SPHERE_RADIUS + 2 * CAPSULE_RADIUS, 0, 0.01], atol=1e-3)


@pytest.mark.parametrize("depth", [0.002, 0.005])
def test_pushed_into_the_sphere_the_penetration_is_measured(depth):
    # finger 0's capsule moves straight into the ball by `depth`; the others stay clear
    result = _evaluate((-depth, 0.0, 0.0))
    assert result.penetration[0] == pytest.approx(depth, abs=2e-4)
    assert not result.feasible[0]
    # the penetration alone, without the contacts and the wrench hulls: the same value
    assert grasp_penetration(HAND, BALL, np.array([-depth, 0.0, 0.0]), np.eye(3), np.zeros(3))[0] == \
        result.penetration[0]


def test_pulled_away_there_are_no_contacts():
    result = _evaluate((0.0, 0.0, 0.1))
    assert result.contacts[0] == 0 and result.penetration[0] == 0.0 and result.epsilon[0] == 0.0
    assert not result.feasible[0]


def test_penetration_is_found_between_the_fine_samples():
    # A depth far below the sample spacing on a geom whose deepest point is not a sample: the ascent finds it.
    tolerances = Tolerances(sample_spacing=0.01)
    result = evaluate_grasps(HAND, BALL, np.array([-0.0007, 0.0, 0.0]), np.eye(3), np.zeros(3), tolerances)
    assert result.penetration[0] == pytest.approx(0.0007, abs=5e-5)


def test_batched_equals_looped():
    shifts = np.array([[0.0, 0.0, 0.0], [-0.003, 0.001, 0.0], [0.0, 0.0, 0.1], [0.001, -0.002, 0.004]])
    batched = evaluate_grasps(HAND, BALL, shifts, np.broadcast_to(np.eye(3), (4, 3, 3)), np.zeros((4, 3)))
    for i, shift in enumerate(shifts):
        single = _evaluate(shift)
        for name in ("feasible", "contacts", "site_contacts", "penetration", "epsilon", "volume", "geom_distance"):
            np.testing.assert_allclose(getattr(batched, name)[i], getattr(single, name)[0], atol=1e-12)


def test_surface_samples_lie_on_the_geoms():
    samples = hand_surface_points(HAND, 0.003)
    finger = samples.body == HAND.tree.body_names.index("f0")
    local = samples.local[finger]
    # capsule from z = -0.015 to 0.015 of radius CAPSULE_RADIUS in the finger body frame
    axis_point = np.column_stack([np.zeros((len(local), 2)), np.clip(local[:, 2], -0.015, 0.015)])
    np.testing.assert_allclose(np.linalg.norm(local - axis_point, axis=1), CAPSULE_RADIUS, atol=1e-12)


def test_tolerances_are_written_as_attributes():
    attrs = Tolerances().attrs()
    assert attrs["tolerance_penetration"] == 1e-3 and attrs["tolerance_contact_distance"] == 2e-3
    assert attrs["tolerance_min_contacts"] == 3


def _nearest_by_all_pairs(fine: np.ndarray, coarse: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    gap = np.linalg.norm(fine[:, None, :] - coarse[None], axis=2)
    nearest = np.argmin(gap, axis=1)
    return nearest, gap[np.arange(len(fine)), nearest]


def test_nearest_coarse_samples_in_blocks_equal_all_pairs(monkeypatch):
    """The fine-to-coarse sample search of the primitives runs in bounded blocks and gives the all-pairs answer to
    the bit (first of equals included). Mesh geoms use a KD-tree (tests/test_contacts_mesh.py)."""
    rng = np.random.default_rng(3)
    fine, coarse = rng.normal(size=(700, 3)), rng.normal(size=(90, 3))
    monkeypatch.setattr(contacts, "_PAIR_BLOCK", 1000)  # 11 rows per block
    for a, b in zip(contacts._nearest_samples(fine, coarse), _nearest_by_all_pairs(fine, coarse)):
        np.testing.assert_array_equal(a, b)
    points = np.concatenate([coarse, coarse[:7]])[rng.permutation(97)]  # with duplicated points
    for a, b in zip(contacts._nearest_samples(points, points), _nearest_by_all_pairs(points, points)):
        np.testing.assert_array_equal(a, b)