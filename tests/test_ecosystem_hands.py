"""The shared third-party hands as their makers ship them (../shared/ecosystem/hands, never edited): the Wonik
Allegro generates and holds grasps with no sidecar. Skipped where the shared folder is absent (a clean clone)."""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

from synergrasp.generate import generate_grasps
from synergrasp.grasp.contacts import Tolerances
from synergrasp.grasp.self_collision import self_penetration
from synergrasp.objects import get_object
from synergrasp.robots import load_robot
from synergrasp.sim.options import ExecutionOptions, ValidationOptions
from synergrasp.sim.validate import validate_grasp_set

HANDS = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "hands"
ALLEGRO = HANDS / "wonik_allegro" / "right_hand.xml"

pytestmark = pytest.mark.skipif(not ALLEGRO.is_file(), reason="the shared ecosystem hands are not on this machine")


@pytest.fixture(scope="module")
def allegro_grasps():
    hand = load_robot(str(ALLEGRO))
    sphere = get_object("sphere:diameter=0.07")
    return hand, sphere, generate_grasps(hand, sphere, positions=2, orientations=8, workers=1,
                                         hand_name=str(ALLEGRO), object_name="sphere:diameter=0.07")


def test_allegro_as_shipped_generates_feasible_grasps_clear_of_itself(allegro_grasps):
    """Issue 13, item 6: >= 60 % of trials feasible (measured 100 % over 40 trials, docs/benchmarks.md); no
    feasible grasp has the hand in itself (the thumb through the palm, as 28 of 40 did before self-collision)."""
    hand, _, grasps = allegro_grasps
    assert grasps.feasible.mean() >= 0.6
    depth = self_penetration(hand, grasps.joints[grasps.feasible])
    assert np.all(depth <= Tolerances().penetration)


def test_allegro_as_shipped_holds_most_feasible_grasps_closed_from_the_grasp(allegro_grasps):
    """Closed from its own posture with the object free (validate --at-grasp --no-hold), at least 60 % of the
    feasible grasps hold: 13 of these 16 did (6 before the thumb started opposed), 65-82 % per object over 37-40
    grasps in docs/benchmarks.md; before hand self-collision was modelled, 3 of 28 self-penetrating grasps held."""
    hand, sphere, grasps = allegro_grasps
    feasible = grasps.select(np.flatnonzero(grasps.feasible))
    options = ValidationOptions(execution=ExecutionOptions(retreat=0.0, opening=0.0, hold_object=False))
    _, result = validate_grasp_set(feasible, hand, sphere, options=options, workers=1)
    assert result.success.mean() >= 0.6


def test_allegro_holds_more_when_the_object_is_released_at_the_grasp_than_after_a_held_squeeze(allegro_grasps):
    """The default protocol lets the held object go once the fingers rest at the grasp and squeezes it free; the
    earlier one (``squeeze_held``) loaded the held object with the servos' whole squeeze, then let it go at once,
    and the release threw it out of the hand. Measured 9 against 6 of these 16 feasible grasps, 91 against 34 of
    116 over the three objects of docs/benchmarks.md."""
    hand, sphere, grasps = allegro_grasps
    feasible = grasps.select(np.flatnonzero(grasps.feasible))
    held = {}
    for squeeze_held in (False, True):
        options = ValidationOptions(execution=ExecutionOptions(squeeze_held=squeeze_held))
        _, result = validate_grasp_set(feasible, hand, sphere, options=options, workers=1)
        held[squeeze_held] = int(result.success.sum())
    assert held[False] >= held[True] + 2


def _thumb_nearest_approach(hand, coordinate: int, value: float) -> float:
    """[m] how near the thumb's fingertip comes to the grasp centre while the hand closes along its closing
    directions with ``coordinate`` at ``value``, by MuJoCo's own kinematics (mj_kinematics), not ours."""
    import mujoco

    from synergrasp.robots.hand_closing import actuated_bounds, closing_directions, grasp_centre, open_hand

    m = hand.mj_model
    data = mujoco.MjData(m)
    direction, (lower, upper), base = closing_directions(hand), actuated_bounds(hand), open_hand(hand)
    limit = np.where(direction > 0, upper, lower)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, hand.fingertip_sites[-1])
    root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, hand.root_body)
    address = [int(m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)]) for j in hand.joint_names]
    nearest = np.inf
    for fraction in np.linspace(0.0, 1.0, 21):
        actuated = np.where(direction != 0, base + fraction * (limit - base), base)
        actuated[coordinate] = value
        data.qpos[:] = m.qpos0
        data.qpos[address] = hand.joints_from_actuated(actuated)
        mujoco.mj_kinematics(m, data)
        R = data.xmat[root].reshape(3, 3)  # the site in the root frame, where the grasp centre is
        tip = R.T @ (data.site_xpos[site] - data.xpos[root])
        nearest = min(nearest, float(np.linalg.norm(tip - grasp_centre(hand))))
    return nearest


@pytest.mark.parametrize(("hand_file", "coordinate"), [(ALLEGRO, "thj1"),
                                                       (HANDS / "shadow_hand" / "right_hand.xml", "rh_THJ5")])
def test_the_thumb_opposition_of_a_hand_as_shipped_is_inferred_and_opposes(hand_file, coordinate):
    """Issue 13, item 1: with no sidecar, the held coordinate that turns the thumb (the fingertip farthest from the
    others) toward the fingers is found, and at its opposed value the closing thumb passes nearer the grasp centre
    than at any other value of its range or at the spread values the trials started it at before (measured through
    MuJoCo's kinematics: Shadow 14.8 mm at +0.37 rad against 19-102 mm at the old starts, Allegro 11.6 mm at +0.59
    against 12-58 mm)."""
    from synergrasp.generate.trials import SPREAD_VALUES
    from synergrasp.robots.hand_closing import actuated_bounds, opposition

    hand = load_robot(str(hand_file))
    opposed = opposition(hand)
    assert opposed is not None and opposed.inferred and opposed.fingertips == 1
    assert hand.actuated_names[opposed.coordinate] == coordinate
    assert "th" in hand.fingertip_sites[-1]  # the thumb is these hands' last fingertip
    at_opposed = _thumb_nearest_approach(hand, opposed.coordinate, opposed.value)
    np.testing.assert_allclose(at_opposed, opposed.distance, atol=1e-9)
    lower, upper = actuated_bounds(hand)
    others = np.clip(np.concatenate([np.linspace(lower[opposed.coordinate], upper[opposed.coordinate], 9),
                                     SPREAD_VALUES, -np.asarray(SPREAD_VALUES)]),
                     lower[opposed.coordinate], upper[opposed.coordinate])
    assert all(at_opposed <= _thumb_nearest_approach(hand, opposed.coordinate, v) + 1e-12 for v in others)
    assert at_opposed < 0.02


def test_trials_start_the_shadow_thumb_opposed_and_cycle_its_finger_spreads():
    from synergrasp.generate.closing import hand_fingers
    from synergrasp.generate.trials import make_trials
    from synergrasp.robots.hand_closing import opposition

    hand = load_robot(str(HANDS / "shadow_hand" / "right_hand.xml"))
    trials = make_trials(hand, get_object("sphere:diameter=0.07"), positions=1, orientations=8)
    opposed = opposition(hand)
    np.testing.assert_array_equal(trials.actuated[:, opposed.coordinate], opposed.value)
    spread = [k for k in hand_fingers(hand).spread if k != opposed.coordinate]
    index = hand.actuated_names.index("rh_FFJ4")
    assert index in spread
    assert len(np.unique(trials.actuated[:, index])) > 1  # the finger spreads still vary over the trials


DEFAULT_GRID_SAMPLE = [5, 15]
"""Two chunks (320 trials) of the default 5 x 637 grid ``generate`` runs: every elevation and roll, half the azimuths,
two aim points (a grid of few orientations is no sample of it: ``--orientations 10`` has no side approach)."""


@functools.cache
def _default_grid_sample(hand_folder: str, spec: str):
    """The hand, the object and the grasps of :data:`DEFAULT_GRID_SAMPLE` (made once for the tests that share them)."""
    path = str(HANDS / hand_folder / "right_hand.xml")
    hand, obj = load_robot(path), get_object(spec)
    return hand, obj, generate_grasps(hand, obj, chunks=DEFAULT_GRID_SAMPLE, workers=2, hand_name=path,
                                      object_name=spec)


@pytest.mark.parametrize("hand_folder", ["wonik_allegro", "shadow_hand"])
@pytest.mark.parametrize("spec", ["sphere:diameter=0.07", "cylinder:diameter=0.05,height=0.2",
                                  "box:length=0.06,width=0.06,height=0.12"])
def test_a_hand_as_shipped_makes_most_default_trials_feasible(hand_folder, spec):
    """Issue 13, item 6: >= 60 % of trials feasible, on a sample of the default grid. Measured on these 320 trials:
    Allegro 320, 310, 304; Shadow 320, 268, 284 (sphere, cylinder, box; docs/benchmarks.md, "The benchmark's
    trials")."""
    _, _, grasps = _default_grid_sample(hand_folder, spec)
    assert len(grasps) == 320
    assert grasps.feasible.mean() >= 0.6


@pytest.mark.parametrize("hand_folder", ["wonik_allegro", "shadow_hand"])
def test_a_hand_as_shipped_holds_most_of_its_feasible_sphere_grasps(hand_folder):
    """Issue 13, item 6: >= 75 % of the feasible grasps held (default protocol), on 40 evenly spaced feasible grasps
    of the sample above. Measured: Allegro 37, Shadow 40 of 40. The cylinders and boxes miss it (Allegro 29 and 23,
    Shadow 18 and 27 of 40) and are not asserted (docs/benchmarks.md)."""
    hand, obj, grasps = _default_grid_sample(hand_folder, "sphere:diameter=0.07")
    feasible = np.flatnonzero(grasps.feasible)
    sample = feasible[np.round(np.linspace(0, len(feasible) - 1, 40)).astype(np.int64)]
    _, result = validate_grasp_set(grasps.select(sample), hand, obj, workers=2)
    assert result.success.mean() >= 0.75


def test_a_soft_servo_is_squeezed_as_far_past_the_grasp_as_its_force_limit_needs():
    """The Shadow's finger servos (kp 1 N m/rad; the J1 + J2 tendons kp 0.5 over two joints; 1 N m limits) push with
    their force limit only 1 rad past where they stall, checked against MuJoCo's own actuator forces; the Barrett's
    (kp 10, 2.5 N m) within 0.25 rad, so the protocol's 0.3 rad is kept for it."""
    import mujoco

    from synergrasp.robots.hand_closing import closing_directions
    from synergrasp.sim.scene import physics_scene

    far_away = get_object("sphere:diameter=0.02").transformed(position=(1.0, 1.0, 1.0))
    barrett = load_robot("barrett")
    error = physics_scene(barrett, far_away, fixed_object=True).saturating_error(closing_directions(barrett))
    np.testing.assert_allclose(error, [0.0, 0.25, 0.25, 0.25])
    shadow = load_robot(str(HANDS / "shadow_hand" / "right_hand.xml"))
    scene = physics_scene(shadow, far_away, fixed_object=True)
    direction = closing_directions(shadow)
    error = scene.saturating_error(direction)
    closing = np.flatnonzero(direction)
    assert np.all(error[closing] >= 1.0 - 1e-12) and np.all(error[direction == 0] == 0.0)
    data = mujoco.MjData(scene.model)
    start = shadow.clip_actuated(np.full(shadow.na, 0.1))
    scene.set_joints(data, shadow.joints_from_actuated(start))
    m, ids = scene.model, scene.actuators[closing]
    for fraction in (0.5, 1.0):
        scene.set_servo_targets(data, start + fraction * error * direction)
        mujoco.mj_forward(m, data)
        inside = (data.ctrl[ids] >= m.actuator_ctrlrange[ids, 0]) & (data.ctrl[ids] <= m.actuator_ctrlrange[ids, 1])
        assert inside.sum() >= 8  # every finger's two servos (the thumb's base runs out of control range)
        limit = np.where(direction[closing] > 0, m.actuator_forcerange[ids, 1], -m.actuator_forcerange[ids, 0])
        np.testing.assert_allclose(np.abs(data.actuator_force[ids][inside]), fraction * limit[inside], rtol=1e-9)
