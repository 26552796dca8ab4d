"""Refinement of synthesized preshapes: back off until clear, open, approach, close, exact checks.

Known answers on a sphere (radius 4 cm) approached by the Barrett palm along the object +x: the open fingers pass
beside the sphere, so the palm touches first and a preshape 1 cm inside ends 1 cm + the contact gap back, with no
penetration and fingers wrapped around; a grasp that is already in contact barely moves; batched == one by one.
The roll retry on a long cylinder approached from the side: a preshape whose fingers (spread apart) close along the
axis fails the exact checks, and the retry rolled by 90 deg about the approach axis is exactly the refinement of the
preshape rolled beforehand.
"""

from __future__ import annotations

import numpy as np
import pytest

from synergrasp.errors import InvalidParameterError
from synergrasp.generate.closing import CONTACT_GAP, open_hand_approach
from synergrasp.generate.refine import PRESHAPE_COLUMNS, REFINE_COLUMNS, refine_grasp_set, refine_grasps
from synergrasp.generate.sdf_grid import GridSignedDistance
from synergrasp.generate.search import BACK_OFF_ITERATIONS, DEFAULT_CLEARANCE, SAMPLE_SPACING, back_off
from synergrasp.grasp.contacts import evaluate_grasps, hand_surface_points, points_in_object_frame
from synergrasp.grasp.record import GraspSet
from synergrasp.objects import get_object
from synergrasp.robots import body_poses, load_robot
from synergrasp.spatial import matrix_exp
from model_checks import palm_height

RADIUS = 0.04
PALM_HEIGHT = palm_height(load_robot("barrett"))
"""Palm surface height in the Barrett root frame [m], from its palm site; the root z axis is the approach axis."""
R_OBJECT_ROOT = np.column_stack([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
"""Root z (approach) along the object +x: the palm faces the sphere from -x."""
DEPTH = 0.01


@pytest.fixture(scope="module")
def barrett():
    return load_robot("barrett")


@pytest.fixture(scope="module")
def sphere():
    return get_object(f"sphere:diameter={2 * RADIUS}")


@pytest.fixture(scope="module")
def cached(sphere):
    return GridSignedDistance.build(sphere)


@pytest.fixture(scope="module")
def preshape(barrett):
    """The palm 1 cm inside the sphere, the fingers half closed (spread 0.3 rad): a penetrating preshape."""
    position = -R_OBJECT_ROOT @ np.array([0.0, 0.0, PALM_HEIGHT + RADIUS - DEPTH])
    joints = barrett.joints_from_actuated(np.array([0.3, 1.0, 1.0, 1.0]))
    return position, R_OBJECT_ROOT, joints


@pytest.fixture(scope="module")
def refined(barrett, sphere, cached, preshape):
    return refine_grasps(barrett, sphere, *preshape, cached=cached)


def test_a_preshape_inside_the_sphere_becomes_a_feasible_grasp_without_penetration(barrett, sphere, preshape,
                                                                                    refined):
    assert evaluate_grasps(barrett, sphere, *preshape).penetration[0] > 0.009  # the start is 1 cm deep
    assert refined.feasible.tolist() == [True] and refined.epsilon[0] > 0
    assert refined.penetration[0] <= 1e-3 and refined.contacts[0] >= 3
    assert refined.back_off[0] == pytest.approx(DEPTH + DEFAULT_CLEARANCE, abs=5e-4)  # palm face led the back-off
    # the palm ends the contact gap from the surface, on the same approach line, in the same orientation
    expected = -R_OBJECT_ROOT @ np.array([0.0, 0.0, PALM_HEIGHT + RADIUS + CONTACT_GAP])
    np.testing.assert_allclose(refined.position[0], expected, atol=5e-4)
    assert refined.translation[0] == pytest.approx(DEPTH + CONTACT_GAP, abs=5e-4)
    assert refined.rotation_angle[0] == pytest.approx(0.0, abs=1e-9) and not refined.polished[0]
    actuated = barrett.actuated_from_joints(refined.joints[0])
    assert actuated[0] == pytest.approx(0.3, abs=1e-9)  # the spread is the preshape's
    assert np.all(actuated[1:] > 0.3)  # the fingers closed onto the sphere


def test_refining_a_feasible_grasp_changes_it_little(barrett, sphere, cached, refined):
    again = refine_grasps(barrett, sphere, refined.position, refined.rotation, refined.joints, cached=cached)
    assert again.feasible.tolist() == [True]
    assert again.translation[0] < 1e-3 and again.rotation_angle[0] < 1e-6
    np.testing.assert_allclose(again.joints, refined.joints, atol=0.02)


def test_batched_refinement_equals_one_by_one(barrett, sphere, cached, preshape, refined):
    position, rotation, joints = preshape
    turned = np.column_stack([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])  # flexion axes along -z
    other = (-turned @ np.array([0.0, 0.0, PALM_HEIGHT + RADIUS + 0.03]), turned, joints)  # 3 cm away
    single = refine_grasps(barrett, sphere, *other, cached=cached)
    both = refine_grasps(barrett, sphere, np.stack([position, other[0]]), np.stack([rotation, turned]),
                         np.stack([joints, joints]), cached=cached)
    np.testing.assert_allclose(both.position, np.concatenate([refined.position, single.position]), atol=1e-12)
    np.testing.assert_allclose(both.joints, np.concatenate([refined.joints, single.joints]), atol=1e-12)
    assert single.back_off[0] == 0.0 and single.translation[0] == pytest.approx(0.03 - CONTACT_GAP, abs=5e-4)


def test_refinement_over_processes_equals_serial(barrett, sphere, cached, preshape, monkeypatch):
    import synergrasp.generate.refine as refine_module

    monkeypatch.setattr(refine_module, "REFINE_CHUNK", 1)  # 2 preshapes: 2 tasks
    position, rotation, joints = preshape
    batch = (np.stack([position, position + 0.004]), np.stack([rotation, rotation]), np.stack([joints, joints]))
    done = []
    serial = refine_grasps(barrett, sphere, *batch, cached=cached, workers=1, progress=lambda *a: done.append(a))
    parallel = refine_grasps(barrett, sphere, *batch, cached=cached, workers=2)
    for name in ("position", "rotation", "joints", "epsilon", "feasible", "back_off"):
        np.testing.assert_array_equal(getattr(parallel, name), getattr(serial, name))
    assert done == [(1, 2), (2, 2)]


def _side_preshape(barrett, roll):
    """Palm 3 cm from the axis of a vertical cylinder, approaching along -y, root x at ``roll`` from the axis' normal
    (x) towards its axis (z), the fingers spread apart (spread pi / 2) and half closed."""
    approach_axis = np.array([0.0, -1.0, 0.0])
    root_x = np.array([np.cos(roll), 0.0, np.sin(roll)])
    rotation = np.column_stack([root_x, np.cross(approach_axis, root_x), approach_axis])
    position = -rotation @ np.array([0.0, 0.0, PALM_HEIGHT + 0.03])
    return position, rotation, barrett.joints_from_actuated(np.array([np.pi / 2, 1.0, 1.0, 1.0]))


def test_a_failing_grasp_retried_rolled_is_the_refinement_of_the_rolled_preshape(barrett):
    cylinder = get_object("cylinder:diameter=0.04,height=0.3")
    grid = GridSignedDistance.build(cylinder)
    options = {"lateral_shifts": (), "standoffs": (), "iterations": 0, "cached": grid}
    unrolled = refine_grasps(barrett, cylinder, *_side_preshape(barrett, 0.0), rolls=(), **options)
    assert unrolled.feasible.tolist() == [False] and unrolled.roll[0] == 0.0
    retried = refine_grasps(barrett, cylinder, *_side_preshape(barrett, 0.0), rolls=(np.pi / 2,), **options)
    rolled = refine_grasps(barrett, cylinder, *_side_preshape(barrett, np.pi / 2), rolls=(), **options)
    assert rolled.feasible.tolist() == [True]
    assert retried.feasible.tolist() == [True] and retried.epsilon[0] == pytest.approx(rolled.epsilon[0], abs=1e-9)
    assert retried.roll[0] == pytest.approx(np.pi / 2) and retried.rotation_angle[0] == pytest.approx(np.pi / 2)
    np.testing.assert_allclose(retried.rotation, rolled.rotation, atol=1e-12)
    np.testing.assert_allclose(retried.position, rolled.position, atol=1e-9)
    np.testing.assert_allclose(retried.joints, rolled.joints, atol=1e-9)
    np.testing.assert_allclose(retried.rotation[0, :, 2], [0.0, -1.0, 0.0], atol=1e-12)  # approach axis kept


def test_back_off_clears_every_surface_sample(barrett, sphere, preshape):
    position, rotation, joints = preshape
    opened = barrett.actuated_from_joints(joints)[None].copy()
    opened[:, 1:] = 0.0
    start, moved = back_off(barrett, sphere, position[None], rotation[None], opened, clearance=0.004)
    assert moved[0] == pytest.approx(DEPTH + 0.004, abs=5e-4)
    np.testing.assert_allclose(start[0], position - moved[0] * rotation[:, 2], atol=1e-12)
    assert evaluate_grasps(barrett, sphere, start, rotation[None], barrett.joints_from_actuated(opened)
                           ).penetration[0] == 0.0


def _back_off_measuring_every_sample(hand, obj, position, rotation, actuated, clearance):
    """The back-off's definition: every surface sample measured at every step."""
    samples = hand_surface_points(hand, SAMPLE_SPACING)
    poses = body_poses(hand, hand.joints_from_actuated(actuated))
    offsets = points_in_object_frame(np.einsum("bij,bnj->bni", rotation, poses.position),
                                     np.einsum("bij,bnjk->bnik", rotation, poses.rotation), samples.body,
                                     samples.local)
    direction = open_hand_approach(hand, rotation)
    moved = np.zeros(len(position))
    for _ in range(BACK_OFF_ITERATIONS):
        current = position - moved[:, None] * direction
        short = clearance - obj.signed_distance(offsets + current[:, None, :]).min(axis=1)
        if np.all(short <= 0):
            break
        moved += np.maximum(short, 0.0)
    return position - moved[:, None] * direction, moved


def test_back_off_measures_few_samples_but_steps_as_if_it_measured_all(barrett):
    ball = get_object("sphere:diameter=0.16")
    rng = np.random.default_rng(3)
    count = 6
    rotation = matrix_exp(rng.normal(size=(count, 3)))
    palm = rng.uniform(-0.03, 0.03, size=(count, 3))  # deep inside
    position = palm - rotation @ np.array([0.0, 0.0, PALM_HEIGHT])
    opened = np.tile(barrett.clip_actuated(np.array([0.5, 0.0, 0.0, 0.0])), (count, 1))
    measured = []

    class Counted:
        center_of_mass, bounding_radius = ball.center_of_mass, ball.bounding_radius

        def signed_distance(self, points):
            measured.append(np.size(points) // 3)
            return ball.signed_distance(points)

    start, moved = back_off(barrett, Counted(), position, rotation, opened, clearance=0.005)
    reference, reference_moved = _back_off_measuring_every_sample(barrett, ball, position, rotation, opened, 0.005)
    assert np.all(moved > 0.05)
    every_step = len(measured) * count * len(hand_surface_points(barrett, SAMPLE_SPACING).local)
    assert len(measured) > 3 and sum(measured) < 0.5 * every_step
    np.testing.assert_array_equal(moved, reference_moved)
    np.testing.assert_array_equal(start, reference)


def test_refined_grasp_set_keeps_the_preshape_and_the_synthesis_columns(barrett, sphere, cached, preshape):
    position, rotation, joints = preshape
    grasps = GraspSet(
        hand="barrett", object="sphere", joint_names=barrett.joint_names, position=position[None],
        rotation=rotation[None], joints=joints[None], feasible=np.zeros(1, bool), epsilon=np.zeros(1),
        volume=np.zeros(1), penetration=np.full(1, DEPTH), contacts=np.zeros(1, np.int64),
        log_likelihood=np.array([-3.5]), reached=np.array([True]), attrs={"method": "synergy"},
    )
    updated, refined = refine_grasp_set(grasps, barrett, sphere, cached=cached)
    assert set(PRESHAPE_COLUMNS) <= set(updated.extra) and set(REFINE_COLUMNS) <= set(updated.extra)
    np.testing.assert_array_equal(updated.extra["refine_roll"], refined.roll)
    np.testing.assert_array_equal(updated.extra["preshape_position"], grasps.position)
    np.testing.assert_array_equal(updated.extra["preshape_joints"], grasps.joints)
    np.testing.assert_array_equal(updated.position, refined.position)
    assert updated.feasible.tolist() == [True] and updated.penetration[0] == refined.penetration[0]
    assert updated.log_likelihood.tolist() == [-3.5] and updated.reached.tolist() == [True]
    assert updated.attrs["refined"] and updated.attrs["method"] == "synergy"


def test_bad_refinement_parameters_are_rejected_with_their_name(barrett, sphere, cached, preshape):
    position, rotation, joints = preshape
    with pytest.raises(InvalidParameterError, match="'clearance'"):
        refine_grasps(barrett, sphere, *preshape, clearance=0.0, cached=cached)
    with pytest.raises(InvalidParameterError, match="'rolls'"):
        refine_grasps(barrett, sphere, *preshape, rolls=(0.0,), cached=cached)
    with pytest.raises(InvalidParameterError, match="same number of rows"):
        refine_grasps(barrett, sphere, np.stack([position] * 2), rotation, joints, cached=cached)
