"""Physics validation in MuJoCo: scenes, force-limited closing with the TorqueSwitch, the 6-direction gravity test.

Known answers: a Barrett hand wrapped around a cylinder holds in every direction; the same hand with the object out
of its reach, or left open, fails; a proximal link blocked by an obstacle stops while its distal keeps closing, a
finger stopped by its distal link stays coupled; the weld keeps the base in place; the held object does not move while
the palm presses on it, a free one does; locked joints do not yield under load; contacts use the object's friction and
contact stiffness; the object's mass is what was asked.
"""

from __future__ import annotations

import synergrasp  # noqa: F401, I001 (first: it sets MUJOCO_GL=egl before MuJoCo loads, for offscreen renders)
import mujoco
from pathlib import Path

import numpy as np
import pytest

from synergrasp.errors import InvalidParameterError, NotFoundError
from synergrasp.objects import Box, get_object
from synergrasp.robots import load_robot
from synergrasp.robots.hand_closing import closing_directions
from synergrasp.sim.execute import execute_grasp
from synergrasp.sim.options import DEFAULT_DENSITY, DEFAULT_FRICTION, DEFAULT_TIMESTEP, ExecutionOptions, ValidationOptions
from synergrasp.sim.scene import physics_scene
from synergrasp.sim.validate import GRAVITY_DIRECTIONS, GraspTester, validate_grasps
from model_checks import palm_height

RADIUS = 0.03
"""Radius of the test cylinder [m] (height 0.2, axis along the object z)."""

# Hand root frame in the object frame: the flexion axes (root x) along the cylinder axis, the approach (root z)
# along the object +x, so the palm faces the cylinder from -x.
R_OBJECT_ROOT = np.column_stack([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
PALM_HEIGHT = palm_height(load_robot("barrett"))
"""Palm surface height in the Barrett root frame [m], from its palm site; the root z axis is the approach axis."""


@pytest.fixture(scope="module")
def barrett():
    return load_robot("barrett")


@pytest.fixture(scope="module")
def cylinder():
    return get_object(f"cylinder:diameter={2 * RADIUS},height=0.2")


@pytest.fixture(scope="module")
def wrap_grasp(barrett, cylinder):
    """(position, rotation, joints): the palm 2 mm from the cylinder, fingers closed onto it (found on a static copy)."""
    position = -R_OBJECT_ROOT @ np.array([0.0, 0.0, PALM_HEIGHT + RADIUS + 0.002])
    static = physics_scene(barrett, cylinder, fixed_object=True)
    data = mujoco.MjData(static.model)
    full_close = ExecutionOptions(retreat=0.0, opening=0.0, closing=float(barrett.actuated_upper.max()))
    touching = execute_grasp(static, data, position, R_OBJECT_ROOT, np.zeros(barrett.nj), full_close).joints
    return position, R_OBJECT_ROOT, touching


@pytest.fixture(scope="module")
def tester(barrett, cylinder):
    return GraspTester(barrett, cylinder)


def test_wrapping_grasp_holds_under_gravity_from_all_six_directions(tester, wrap_grasp):
    execution, held, translation, rotation, penetration = tester.run(*wrap_grasp)
    assert held.shape == (len(GRAVITY_DIRECTIONS),) and held.all()
    assert translation < tester.options.max_translation and rotation < tester.options.max_rotation
    assert np.linalg.norm(execution.object_position) < 0.02  # the closing did not throw the object away
    assert penetration < tester.options.max_start_penetration  # fingers rest on the surface, palm 2 mm off


def test_the_barrett_loaded_by_its_file_gives_the_same_verdicts(barrett, cylinder, wrap_grasp):
    """Everything the physics knows of the Barrett (its locked worm gears, its TorqueSwitch, its held spread) comes
    from its MJCF and sidecar, none from its name: loaded by path, the same grasps get the same verdicts."""
    from synergrasp.robots.model import MODELS_DIR

    position, rotation, joints = wrap_grasp
    far = position - 0.3 * rotation[:, 2]  # the same posture out of reach: it fails
    batch = np.stack([position, far]), np.stack([rotation, rotation]), np.stack([joints, joints])
    by_name = validate_grasps(barrett, cylinder, *batch, chunk=1)
    by_path = validate_grasps(load_robot(MODELS_DIR / "barrett.xml"), cylinder, *batch, chunk=1)
    np.testing.assert_array_equal(by_path.success, by_name.success)
    np.testing.assert_array_equal(by_name.success, [True, False])
    np.testing.assert_array_equal(by_path.translation_error, by_name.translation_error)


def test_hand_embedded_in_the_object_fails_without_being_tested(tester, wrap_grasp):
    position, rotation, joints = wrap_grasp
    inside = position + 0.02 * rotation[:, 2]  # palm 18 mm deep in the cylinder
    execution, held, translation, _, penetration = tester.run(inside, rotation, joints)
    assert penetration == pytest.approx(0.018, abs=2e-3) and not held.any() and translation == np.inf
    # not run: the data is not stepped, the record is the grasp as given and the object where it started
    assert tester.data.time == 0.0
    np.testing.assert_array_equal(execution.joints, joints)
    np.testing.assert_array_equal(execution.object_position, np.zeros(3))
    assert not execution.switched.any()


def test_object_out_of_reach_falls_away(tester, wrap_grasp):
    position, rotation, joints = wrap_grasp
    _, held, translation, _, _ = tester.run(position - 0.3 * rotation[:, 2], rotation, joints)
    assert not held.any() and translation > tester.options.max_translation


def test_open_hand_fails(tester, wrap_grasp):
    _, held, _, _, _ = tester.run(*wrap_grasp, close=False)
    assert not held.all()


def test_weld_holds_the_base_still_under_load(tester, wrap_grasp):
    position, rotation, _ = wrap_grasp
    tester.execute(*wrap_grasp)
    scene, data = tester.scene, tester.data
    scene.model.opt.gravity[:] = (0.0, 0.0, -9.81)
    try:
        mujoco.mj_step(scene.model, data, nstep=int(round(0.5 / scene.model.opt.timestep)))
    finally:
        scene.model.opt.gravity[:] = 0.0
    root_position, root_rotation = scene.root_pose(data)
    assert np.linalg.norm(root_position - position) < 1e-3
    assert np.arccos(np.clip((np.trace(rotation.T @ root_rotation) - 1) / 2, -1, 1)) < 1e-2
    in_contact = {int(data.contact[i].geom1) for i in range(data.ncon)} | {int(data.contact[i].geom2) for i in range(data.ncon)}
    assert in_contact & set(scene.object_geoms.tolist())  # the base was loaded by a held object


def test_contacts_use_the_object_friction_and_mass_follows_density_or_mass(barrett, cylinder, tester, wrap_grasp):
    tester.execute(*wrap_grasp)
    data = tester.data
    frictions = {round(float(data.contact[i].friction[0]), 9) for i in range(data.ncon)}
    assert data.ncon > 0 and frictions == {DEFAULT_FRICTION}  # not the hand's 1.0 (MuJoCo's default max rule)
    time_constants = {round(float(data.contact[i].solref[0]), 9) for i in range(data.ncon)}
    assert time_constants == {2 * DEFAULT_TIMESTEP}  # the object's stiff contacts, not MuJoCo's default 0.02 s
    assert tester.scene.object_mass == pytest.approx(DEFAULT_DENSITY * cylinder.volume, rel=1e-6)
    assert physics_scene(barrett, cylinder, mass=0.3).object_mass == pytest.approx(0.3, rel=1e-9)


def test_torque_switch_blocked_proximal_stops_while_its_distal_keeps_closing(barrett):
    # an obstacle 1 cm above F3's proximal link (F3 lies along +y of the root at zero flexion, closing toward +z)
    obstacle = Box((0.03, 0.012, 0.005)).transformed(position=(0.0, 0.085, 0.1))
    scene = physics_scene(barrett, obstacle, fixed_object=True)
    data = mujoco.MjData(scene.model)
    options = ExecutionOptions(retreat=0.0, opening=0.0, closing=2.4)
    execution = execute_grasp(scene, data, np.zeros(3), np.eye(3), np.zeros(barrett.nj), options)
    q = dict(zip(barrett.joint_names, execution.joints))
    assert execution.switched.tolist() == [False, False, True]
    assert q["f3_prox"] < 0.5  # stopped by the obstacle
    assert q["f3_dist"] > q["f3_prox"] / 3 + 0.3  # the distal closed on alone
    for finger in ("f1", "f2"):  # unobstructed: coupled all the way to the target
        assert q[f"{finger}_prox"] == pytest.approx(2.4, abs=0.02)
        assert q[f"{finger}_dist"] == pytest.approx(q[f"{finger}_prox"] / 3, abs=1e-3)


def test_a_finger_stopped_by_its_distal_link_stays_coupled(barrett):
    # an obstacle on F3's fingertip path (the tip moves from (y, z) = (0.151, 0.116) at zero flexion to (0.130,
    # 0.145) at 0.3 rad), far above its proximal link (below z = 0.1 up to a flexion of 0.4 rad)
    obstacle = Box((0.03, 0.006, 0.006)).transformed(position=(0.0, 0.112, 0.165))
    scene = physics_scene(barrett, obstacle, fixed_object=True)
    data = mujoco.MjData(scene.model)
    options = ExecutionOptions(retreat=0.0, opening=0.0, closing=2.4)
    execution = execute_grasp(scene, data, np.zeros(3), np.eye(3), np.zeros(barrett.nj), options)
    q = dict(zip(barrett.joint_names, execution.joints))
    assert not execution.switched.any()
    assert q["f3_prox"] < 1.0  # stopped by the obstacle
    assert abs(q["f3_dist"] - q["f3_prox"] / 3) < 0.02  # coupled (the loaded coupling yields a little), not curled


def test_the_held_object_stays_put_while_the_palm_presses_on_it_and_a_free_one_is_pushed(barrett, cylinder,
                                                                                           wrap_grasp):
    position, rotation, joints = wrap_grasp
    depth = 0.003
    pressing = position + (0.002 + depth) * rotation[:, 2]  # the palm 3 mm inside the cylinder
    shifts = {}
    for hold in (True, False):
        scene = physics_scene(barrett, cylinder)
        options = ExecutionOptions(hold_object=hold, settle_time=0.0)
        execution = execute_grasp(scene, mujoco.MjData(scene.model), pressing, rotation, joints, options,
                                  close=False)
        shifts[hold] = float(np.linalg.norm(execution.object_position))
    assert shifts[False] == pytest.approx(depth, abs=1e-3)  # the free object is pushed off the palm
    assert shifts[True] < 0.5 * shifts[False]  # the held one only yields in the weld's compliance


def test_locked_joints_do_not_yield_when_the_object_is_loaded(tester, wrap_grasp):
    closed = tester.execute(*wrap_grasp).joints  # the Barrett's joints are locked after the settle
    scene, data = tester.scene, tester.data
    scene.model.opt.gravity[:] = (0.0, 0.0, -3 * 9.81)
    try:
        mujoco.mj_step(scene.model, data, nstep=int(round(0.3 / scene.model.opt.timestep)))
    finally:
        scene.model.opt.gravity[:] = 0.0
    np.testing.assert_allclose(data.qpos[scene.qpos_address], closed, atol=2e-3)


def test_without_a_clutch_the_blocked_finger_stays_coupled(barrett):
    obstacle = Box((0.03, 0.012, 0.005)).transformed(position=(0.0, 0.085, 0.1))
    scene = physics_scene(barrett, obstacle, fixed_object=True, torque_switch=())
    data = mujoco.MjData(scene.model)
    options = ExecutionOptions(retreat=0.0, opening=0.0, closing=2.4)
    q = dict(zip(barrett.joint_names, execute_grasp(scene, data, np.zeros(3), np.eye(3), np.zeros(barrett.nj),
                                                     options).joints))
    assert q["f3_prox"] < 0.5 and q["f3_dist"] == pytest.approx(q["f3_prox"] / 3, abs=1e-3)


SHADOW = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "hands" / "shadow_hand" / "right_hand.xml"


@pytest.mark.parametrize("hand_name", ["barrett", "schunk_svh", pytest.param(str(SHADOW), marks=pytest.mark.skipif(
    not SHADOW.is_file(), reason="the shared ecosystem hands are not on this machine"))])
def test_unobstructed_closing_reaches_the_clipped_targets(hand_name):
    """The servo targets end ``closing`` past the grasp, or as far as a soft servo needs to reach its force limit
    (the Shadow's); the joints reach them where the servos are stiff enough to in the closing's time (not the
    Shadow's: kp 1 N m/rad against its joints' damping)."""
    hand = load_robot(hand_name)
    far_away = get_object("sphere:diameter=0.02").transformed(position=(1.0, 1.0, 1.0))
    scene = physics_scene(hand, far_away, fixed_object=True)
    data = mujoco.MjData(scene.model)
    grasp = hand.joints_from_actuated(0.5 * (hand.actuated_lower + hand.actuated_upper))
    options = ExecutionOptions(closing=0.3)
    execution = execute_grasp(scene, data, np.zeros(3), np.eye(3), grasp, options)
    direction = closing_directions(hand)
    squeeze = np.maximum(options.closing, scene.saturating_error(direction))
    expected = hand.clip_actuated(hand.actuated_from_joints(grasp) + squeeze * direction)
    np.testing.assert_allclose(data.ctrl[scene.actuators], scene.servo_gain * expected + scene.servo_bias, atol=1e-12)
    if hand_name != str(SHADOW):
        np.testing.assert_allclose(hand.actuated_from_joints(execution.joints), expected, atol=0.03)
    assert not execution.switched.any()


def test_batch_matches_the_single_grasp_runs_and_counts_successes(barrett, cylinder, tester, wrap_grasp):
    position, rotation, joints = wrap_grasp
    far = position - 0.3 * rotation[:, 2]
    result = validate_grasps(barrett, cylinder, np.stack([position, far]), np.stack([rotation, rotation]),
                             np.stack([joints, joints]), chunk=1)
    assert result.success.tolist() == [True, False] and result.success_rate == 0.5
    _, held, translation, rotation_error, _ = tester.run(position, rotation, joints)
    np.testing.assert_array_equal(result.held[0], held)
    assert result.translation_error[0] == pytest.approx(translation, abs=1e-12)
    assert result.rotation_error[0] == pytest.approx(rotation_error, abs=1e-12)


@pytest.mark.slow
def test_two_worker_processes_give_the_same_results(barrett, cylinder, wrap_grasp):
    position, rotation, joints = wrap_grasp
    rng = np.random.default_rng(0)
    shifts = rng.uniform(-0.01, 0.01, (4, 3))
    arguments = (barrett, cylinder, position + shifts, np.stack([rotation] * 4), np.stack([joints] * 4))
    serial = validate_grasps(*arguments, chunk=2)
    parallel = validate_grasps(*arguments, chunk=2, workers=2)
    np.testing.assert_array_equal(serial.held, parallel.held)
    np.testing.assert_allclose(serial.joints, parallel.joints, atol=1e-12)


def test_bad_parameters_are_rejected_with_their_name(barrett, cylinder):
    with pytest.raises(InvalidParameterError, match="'condim'"):
        physics_scene(barrett, cylinder, condim=2)
    with pytest.raises(NotFoundError, match="f9_coupling"):
        physics_scene(barrett, cylinder, torque_switch=("f9_coupling",))
    with pytest.raises(InvalidParameterError, match="'test_time'"):
        ValidationOptions(test_time=0.0)
    with pytest.raises(InvalidParameterError, match="same number of rows"):
        validate_grasps(barrett, cylinder, np.zeros((2, 3)), np.stack([np.eye(3)] * 3), np.zeros((2, barrett.nj)))


def test_contacts_between_picks_the_contacts_that_join_the_two_geom_sets_either_way(barrett, cylinder, wrap_grasp):
    """On the closed wrap grasp: the hand-object contacts are those whose geoms are one of the hand's and one of
    the object's, in either order (read contact by contact from MuJoCo's list); none join the object to itself."""
    from synergrasp.sim.scene import contacts_between

    static = physics_scene(barrett, cylinder, fixed_object=True)
    data = mujoco.MjData(static.model)
    execute_grasp(static, data, *wrap_grasp[:2], wrap_grasp[2],
                  ExecutionOptions(retreat=0.0, opening=0.0, closing=float(barrett.actuated_upper.max())))
    mujoco.mj_forward(static.model, data)
    hand, obj = set(static.hand_geoms.tolist()), set(static.object_geoms.tolist())
    pairs = [(int(data.contact[i].geom1), int(data.contact[i].geom2)) for i in range(data.ncon)]
    expected = [(a in hand and b in obj) or (b in hand and a in obj) for a, b in pairs]
    assert sum(expected) >= 3
    np.testing.assert_array_equal(contacts_between(data, static.hand_geoms, static.object_geoms), expected)
    np.testing.assert_array_equal(contacts_between(data, static.object_geoms, static.hand_geoms), expected)
    assert not contacts_between(data, static.object_geoms, static.object_geoms).any()
    assert contacts_between(data, np.zeros(0, dtype=int), static.object_geoms).shape == (data.ncon,)
