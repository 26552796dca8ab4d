"""Placement of mapped grasps on their objects: the azimuth turn of symmetric objects, the table physics test (lift,
hand-object penetration only), a mapped SVH power grasp that penetrates its cylinder placed into one that lifts it, and
the same placements whatever the worker count.
"""

from __future__ import annotations

import synergrasp  # noqa: F401, I001 (first: it sets MUJOCO_GL=egl before MuJoCo loads)
import mujoco
import numpy as np
import pytest

from synergrasp.io.robot_grasps import RobotGrasps
from synergrasp.mapping.demonstrations import canonical_azimuth
from synergrasp.mapping.placement import DEFAULT_RADIAL_SHIFTS, DEFAULT_SHIFTS, place_grasp, place_grasps
from synergrasp.objects import parse_spec
from synergrasp.robots import load_robot, site_poses
from synergrasp.sim.validate import GraspTester
from synergrasp.spatial import rotation_about_z

CYLINDER = "cylinder:diameter=0.05,height=0.2"
# SVH palm axes (x distal, y ulnar, z palmar) of a side grasp of an upright cylinder, thumb up: approach +y (world),
# fingers along +x, the ulnar side down
R_SIDE = np.column_stack([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])


def _frame(approach: np.ndarray, up: np.ndarray) -> np.ndarray:
    z = approach / np.linalg.norm(approach)
    y = -up + z * (up @ z)
    y /= np.linalg.norm(y)
    return np.column_stack([np.cross(y, z), y, z])


def test_canonical_azimuth_turns_symmetric_grasps_about_the_object_axis_only():
    rng = np.random.default_rng(0)
    n = 6
    angles = rng.uniform(0.9, 1.6, n)  # cylinder side grasps from several directions
    side = np.array([_frame(np.array([np.cos(a), np.sin(a), 0.0]), np.array([0.0, 0.0, 1.0])) for a in angles])
    p_side = -0.04 * side[:, :, 2] + rng.normal(0.0, 0.01, (n, 3))
    yaw = rng.uniform(-0.3, 0.3, n)  # sphere grasps from above, fingers along a turned x
    top = np.array([rotation_about_z(a) @ np.diag([1.0, -1.0, -1.0]) for a in yaw])
    p_top = np.array([0.0, 0.0, 0.05]) + rng.normal(0.0, 0.01, (n, 3))
    box = side[:2] @ rotation_about_z(0.2)
    family = ("cylinder",) * n + ("sphere",) * n + ("box",) * 2
    kind = ("power",) * n + ("precision",) * n + ("lateral",) * 2
    position = np.concatenate([p_side, p_top, p_side[:2]])
    rotation = np.concatenate([side, top, box])
    turned_p, turned_R = canonical_azimuth(family, kind, position, rotation)
    # each group ends at one azimuth: cylinders by the approach axis, spheres (approach vertical) by the distal axis
    approach = turned_R[:n, :, 2]
    assert np.ptp(np.arctan2(approach[:, 1], approach[:, 0])) < 1e-12
    distal = turned_R[n:2 * n, :, 0]
    assert np.ptp(np.arctan2(distal[:, 1], distal[:, 0])) < 1e-12
    # a turn about z: heights and distances from the axis kept, the pose relative to the object rigidly turned
    np.testing.assert_allclose(turned_p[:, 2], position[:, 2], atol=1e-15)
    np.testing.assert_allclose(np.hypot(turned_p[:, 0], turned_p[:, 1]), np.hypot(position[:, 0], position[:, 1]),
                               atol=1e-15)
    for k in range(2 * n):
        turn = turned_R[k] @ rotation[k].T
        np.testing.assert_allclose(turn[2], [0.0, 0.0, 1.0], atol=1e-12)
        np.testing.assert_allclose(turn @ position[k], turned_p[k], atol=1e-15)
    np.testing.assert_array_equal(turned_R[2 * n:], box)  # boxes are not symmetric: unchanged
    np.testing.assert_array_equal(turned_p[2 * n:], position[2 * n:])


def test_robot_grasps_held_selects_the_rows_that_hold():
    grasps = RobotGrasps({"grasp_type": ("power", "precision", "lateral"), "physics_hold": np.array([1, 0, 1]),
                          "hand_motors": np.arange(6.0).reshape(3, 2)}, {"hand": "schunk_svh"})
    held = grasps.held()
    assert held.columns["grasp_type"] == ("power", "lateral") and len(held) == 2
    np.testing.assert_array_equal(held.columns["hand_motors"], [[0.0, 1.0], [4.0, 5.0]])
    assert held.attrs == grasps.attrs
    without = RobotGrasps({"grasp_type": ("power",)}, {})
    assert without.held() is without


@pytest.fixture(scope="module")
def svh():
    return load_robot("schunk_svh")


@pytest.fixture(scope="module")
def table_tester(svh):
    return GraspTester(svh, parse_spec(CYLINDER), table=True)


def _root_pose(hand, palm_position, palm_rotation):
    palm = site_poses(hand, np.zeros(hand.nj), [hand.palm_site])
    rotation = palm_rotation @ palm.rotation[0].T
    return palm_position - rotation @ palm.position[0], rotation


def test_start_penetration_counts_hand_object_contacts_only(svh, table_tester):
    """Under the table (its plane at the cylinder's foot, z = -0.1) the hand touches nothing but the table: no
    hand-object penetration; with the palm 2 cm inside the cylinder it is about 2 cm."""
    below = _root_pose(svh, np.array([0.3, 0.0, -0.15]), R_SIDE)
    assert table_tester.start_penetration(*below, np.zeros(svh.nj)) == 0.0
    data = table_tester.data
    assert data.ncon > 0  # the hand does penetrate the table there
    inside = _root_pose(svh, np.array([0.0, -0.025 + 0.02, 0.0]), R_SIDE)  # palm surface 2 cm past the cylinder's
    assert table_tester.start_penetration(*inside, np.zeros(svh.nj)) == pytest.approx(0.02, abs=0.004)


@pytest.mark.slow
def test_placement_turns_a_penetrating_mapped_grasp_into_one_that_lifts(svh, table_tester):
    """The raw mapping's failure: a demonstrator's power grasp of a 5 cm cylinder as the fingertip CLIK maps it (the
    palm where the human's was, its surface inside the cylinder; the fingers closed through it; thumb not opposed).
    Placement finds a grasp that lifts the cylinder off the table; executed again from the stored pose and posture
    (MuJoCo's closed posture: a closing target that presses on the object) it lifts it by the 10 cm, while the same
    grasp left open does not."""
    mapped_palm = np.array([-0.0295, -0.0296, -0.0157])  # synergrasp demonstrate's grasp 23, turned to R_SIDE
    actuated = np.array([0.0, 0.8495, 0.7985, 1.2214, 0.7985, 1.334, 0.8898, 0.0, 0.7776])
    table_tester.execute(*_root_pose(svh, mapped_palm, R_SIDE), svh.joints_from_actuated(actuated))
    assert not table_tester.lift_test()[0]  # as mapped, it does not lift the cylinder
    placed = place_grasp(svh, CYLINDER, mapped_palm, R_SIDE, actuated)
    assert placed["held"]
    np.testing.assert_allclose(placed["palm_rotation"], R_SIDE, atol=1e-9)  # the demonstrated orientation is kept
    assert placed["move"] <= np.hypot(max(DEFAULT_SHIFTS), max(DEFAULT_RADIAL_SHIFTS)) + 0.05
    position, rotation = _root_pose(svh, placed["palm_position"], placed["palm_rotation"])
    table_tester.execute(position, rotation, placed["joints"])
    held, rise = table_tester.lift_test()
    assert held and rise == pytest.approx(0.1, abs=0.01)
    table_tester.execute(position, rotation, placed["joints"], close=False)
    held, rise = table_tester.lift_test()
    assert not held and rise < 0.02


@pytest.mark.slow
def test_placement_over_worker_processes_equals_the_serial_one():
    """Three mapped grasps of one group (the group pass on): every field to the last bit, whatever the
    worker count (issue 19: results do not depend on the workers)."""
    mapped_palm = np.array([-0.0295, -0.0296, -0.0157])
    actuated = np.array([0.0, 0.8495, 0.7985, 1.2214, 0.7985, 1.334, 0.8898, 0.0, 0.7776])
    palms = np.stack([mapped_palm, mapped_palm + [0.0, 0.0, 0.01], mapped_palm + [0.005, -0.005, 0.0]])
    specs = (CYLINDER, "cylinder:diameter=0.055,height=0.2", CYLINDER)
    arguments = ("schunk_svh", specs, palms, np.stack([R_SIDE] * 3), np.stack([actuated] * 3))
    serial = place_grasps(*arguments, groups=("cylinder/power",) * 3, workers=1)
    parallel = place_grasps(*arguments, groups=("cylinder/power",) * 3, workers=2)
    assert serial.held.any()  # something to compare beyond the fallback
    for name in serial.__dataclass_fields__:
        np.testing.assert_array_equal(getattr(parallel, name), getattr(serial, name), err_msg=name)
