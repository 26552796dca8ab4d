"""Self-collision of a hand: pairs as MuJoCo filters them, depths as MuJoCo measures them, rows whose Jacobian is
the derivative of their value, and generation that keeps a hand out of itself."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from synergrasp.grasp.self_collision import SELF_MARGIN, self_collision_pairs, self_contacts, self_penetration
from synergrasp.robots.model import compile_model

RADIUS = 0.01
GAP = 0.03  # [m] each finger sphere's distance from the middle at q = 0

SLIDERS = f"""
<mujoco><worldbody>
  <body name="palm">
    <geom type="box" size=".05 .02 .005" contype="2" conaffinity="2"/>
    <body name="left" pos="-{GAP} 0 .03"><joint name="left_j" type="slide" axis="1 0 0" range="0 .03"/>
      <geom type="sphere" size="{RADIUS}"/></body>
    <body name="right" pos="{GAP} 0 .03"><joint name="right_j" type="slide" axis="-1 0 0" range="0 .03"/>
      <geom type="sphere" size="{RADIUS}"/>
      <body name="right_tip" pos="0 0 .02"><geom type="sphere" size="{RADIUS / 2}"/></body></body>
    <body name="third" pos="0 .05 .03"><joint name="third_j" type="slide" axis="0 -1 0" range="0 .03"/>
      <geom type="sphere" size="{RADIUS}"/></body>
  </body></worldbody>
<contact><exclude body1="left" body2="third"/></contact>
<actuator><position joint="left_j"/><position joint="right_j"/><position joint="third_j"/></actuator></mujoco>
"""


@pytest.fixture(scope="module")
def sliders():
    return compile_model(mujoco.MjModel.from_xml_string(SLIDERS), name="sliders")


def test_pairs_follow_mujoco_filters(sliders):
    """contype 2 of the palm meets no finger (contype/conaffinity 1), right_tip is fixed to right, left and third
    are excluded: the pairs left-right, right_tip-left, right-third and right_tip-third remain."""
    names = sliders.tree.body_names
    pairs = {tuple(sorted((names[a], names[b]))) for a, b in self_collision_pairs(sliders).bodies}
    assert pairs == {("left", "right"), ("left", "right_tip"), ("right", "third"), ("right_tip", "third")}


def test_depth_is_the_spheres_overlap(sliders):
    """Two spheres of radius r whose centres are 2 GAP - (qL + qR) apart overlap by 2 r minus that distance."""
    q = np.array([[0.0, 0.0, 0.0], [0.012, 0.0, 0.0], [0.015, 0.012, 0.0], [0.03, 0.03, 0.0]])
    expected = np.maximum(2 * RADIUS - (2 * GAP - q[:, 0] - q[:, 1]), 0.0)
    np.testing.assert_allclose(self_penetration(sliders, q), expected, atol=1e-12)
    contacts = self_contacts(sliders, q)
    row = [tuple(sorted(sliders.tree.body_names[b] for b in pair)) for pair in self_collision_pairs(sliders).bodies
           ].index(("left", "right"))
    distance = 2 * GAP - q[:, 0] - q[:, 1] - 2 * RADIUS
    np.testing.assert_allclose(contacts.distance[:, row], np.minimum(distance, SELF_MARGIN), atol=1e-12)
    near = distance < SELF_MARGIN
    np.testing.assert_allclose(np.abs(contacts.normal[near, row]), [[1.0, 0.0, 0.0]] * int(near.sum()), atol=1e-12)


def test_self_collision_rows_have_the_derivative_of_their_value(sliders):
    """The generation's self-collision rows: their Jacobian against central differences of the rows."""
    from synergrasp.generate.problem import GraspProblem, _frames, _self_collision_rows
    from synergrasp.objects import get_object

    problem = GraspProblem(sliders, get_object("sphere:diameter=0.05"))
    actuated = np.array([[0.022, 0.021, 0.028]])
    rows, jacobian = _self_collision_rows(problem, actuated, _frames(sliders, actuated))
    assert np.count_nonzero(rows) >= 1  # left and right overlap by 3 mm
    step = 1e-7
    for k in range(sliders.na):
        da = np.zeros_like(actuated)
        da[0, k] = step
        plus = _self_collision_rows(problem, actuated + da, _frames(sliders, actuated + da))[0]
        minus = _self_collision_rows(problem, actuated - da, _frames(sliders, actuated - da))[0]
        np.testing.assert_allclose(jacobian[0, :, 6 + k], (plus - minus)[0] / (2 * step), atol=1e-5)


def test_builtin_hands_have_no_self_collision_pairs():
    from synergrasp.robots import load_robot

    for name in ("barrett", "schunk_svh"):
        assert len(self_collision_pairs(load_robot(name))) == 0


def test_closing_stops_each_finger_just_short_of_the_hand_itself(tmp_path):
    """The sliders close toward each other: far from the object, conservative advancement would take both to
    their 3 cm limit, 2 cm through each other; they stop where the spheres are about to touch (each 2 cm in)."""
    from synergrasp.generate.closing import SELF_HALVINGS, close
    from synergrasp.generate.problem import GraspProblem, initial_witness
    from synergrasp.objects import get_object
    from synergrasp.robots import load_robot
    from synergrasp.robots.hand_closing import closing_directions, open_hand

    path = tmp_path / "sliders.xml"
    path.write_text(SLIDERS)
    hand = load_robot(path)
    assert closing_directions(hand).tolist() == [1.0, 1.0, 1.0]
    problem = GraspProblem(hand, get_object("sphere:diameter=0.02"))
    position, rotation = np.array([[0.0, 0.0, -1.0]]), np.eye(3)[None]  # the object 1 m away
    start = open_hand(hand)[None]
    closed, _ = close(problem, position, rotation, start, initial_witness(problem, position, rotation, start))
    joints = hand.joints_from_actuated(closed)
    assert self_penetration(hand, joints)[0] == 0.0
    overlap = 2 * GAP - 2 * RADIUS  # the sliders' summed travel at which left and right touch
    assert overlap - 2 * 0.03 / 2**SELF_HALVINGS <= closed[0, 0] + closed[0, 1] <= overlap  # each bisected its 3 cm
