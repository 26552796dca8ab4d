"""Loading robots: built-in names, a user's MJCF file with or without a sidecar, and the errors for bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from synergrasp.errors import ModelError, NotFoundError
from synergrasp.robots import builtin_robot_names, load_robot

from model_checks import USER_HAND

from synergrasp.robots.inference import FINGERTIP_PREFIX, PALM_SITE



def test_every_builtin_loads_with_consistent_coupling():
    for name in builtin_robot_names():
        robot = load_robot(name)
        assert robot.coupling.shape == (robot.nj, robot.na)
        # The actuated joints map to themselves through the coupling.
        np.testing.assert_allclose(robot.coupling[robot.actuated_joints], np.eye(robot.na))
        assert robot.mjcf_path.is_file()


def test_user_hand_with_sidecar_beside_it(tmp_path):
    path = tmp_path / "gripper.xml"
    path.write_text(USER_HAND)
    (tmp_path / "gripper.synergrasp.toml").write_text(
        'palm_site = "palm_centre"\napproach_axis = [0, 0, 2]\nfingertip_sites = ["left_tip", "right_tip"]\n'
        'contact_sites = ["left_tip", "right_tip"]\n'
    )
    hand = load_robot(path)
    assert hand.kind == "hand" and hand.root_body == "palm_body"
    assert hand.joint_names == ("left_j", "right_j") and hand.actuated_names == ("left_j",)
    np.testing.assert_allclose(hand.approach_axis, [0, 0, 1])
    assert hand.contact_sites == ("left_tip", "right_tip") and hand.palm_site == "palm_centre"


def test_user_hand_names_its_digit_bases_and_opposition_actuator(tmp_path):
    from synergrasp.mapping.hand import hand_geometry

    path = tmp_path / "gripper.xml"
    path.write_text(USER_HAND.replace('<position joint="left_j"', '<position name="oppose" joint="left_j"'))
    (tmp_path / "gripper.toml").write_text('palm_site = "palm_centre"\nfingertip_sites = ["left_tip", "right_tip"]\n'
                                           'digit_bases = ["left", "right"]\nopposition_actuator = "oppose"\n')
    hand = load_robot(path)
    assert hand.digit_bases == ("left", "right") and hand.opposition_actuator == "oppose"
    geometry = hand_geometry(hand)  # the digits' bases are the finger bodies' origins, 1 cm above the palm site
    np.testing.assert_allclose(geometry.bases, [[-0.03, 0.0, 0.0], [0.03, 0.0, 0.0]], atol=1e-12)
    np.testing.assert_allclose(geometry.lengths, [0.058, 0.058], atol=1e-12)
    with pytest.raises(ModelError, match="names no digit_bases"):
        hand_geometry(load_robot("barrett"))


def test_home_posture_from_the_sidecar_over_the_mjcf_keyframe(tmp_path):
    path = tmp_path / "gripper.xml"
    path.write_text(USER_HAND.replace("</mujoco>", '<keyframe><key name="home" qpos="0.25 0.25"/></keyframe></mujoco>'))
    np.testing.assert_array_equal(load_robot(path).home, [0.25, 0.25])
    (tmp_path / "gripper.toml").write_text("home = { right_j = 0.75 }\n")
    np.testing.assert_array_equal(load_robot(path).home, [0.25, 0.75])
    path.write_text(USER_HAND.replace('range="0 1"', 'range="0.5 1"'))  # qpos0 = 0 lies outside: clipped into range
    np.testing.assert_array_equal(load_robot(path).home, [0.5, 0.75])


def test_the_arm_of_an_arm_with_a_hand_is_the_palm_sites_chain():
    robot = load_robot("kuka_lwr4_svh")
    arm = load_robot("kuka_lwr4")
    assert robot.chain_joints(robot.palm_site) == arm.joint_names
    assert robot.chain_joints("svh_index_tip")[:7] == arm.joint_names
    assert len(robot.chain_joints("svh_index_tip")) > 7  # the index finger's own joints follow
    np.testing.assert_array_equal(robot.home[:7], arm.home)
    assert arm.home[3] == pytest.approx(1.4) and np.all(robot.home[7:] == np.clip(0.0, robot.joint_lower[7:],
                                                                                   robot.joint_upper[7:]))
    np.testing.assert_array_equal(robot.palm_axes, load_robot("schunk_svh").palm_axes)
    assert robot.hand_prefix == "svh_" and load_robot("barrett").palm_axes is None


def test_a_misnamed_sidecar_is_an_error_not_ignored(tmp_path):
    path = tmp_path / "right_hand.xml"
    path.write_text(USER_HAND)
    (tmp_path / "hand.synergrasp.toml").write_text('palm_site = "palm_centre"\n')
    with pytest.raises(ModelError, match="right_hand.xml has no sidecar .* hand.synergrasp.toml beside it belongs "
                                         "to no MJCF file"):
        load_robot(path)
    (tmp_path / "hand.xml").write_text(USER_HAND)  # now it is hand.xml's: right_hand.xml gets the defaults
    assert load_robot(path).palm_site == PALM_SITE and load_robot(tmp_path / "hand.xml").palm_site == "palm_centre"


def test_user_hand_without_sidecar_gets_inferred_frames(tmp_path):
    """The gripper's palm is a 6 x 6 x 2 cm box with two fingers on its +z face that flex toward each other: the
    inferred palm frame sits at the centre of that face with +z as approach axis, and each fingertip site on the
    inner side of its capsule's end (the support point of pad + tip / 2, within the support directions' spacing)."""
    from synergrasp.robots import site_poses

    path = tmp_path / "gripper.xml"
    path.write_text(USER_HAND)
    hand = load_robot(str(path))
    assert hand.palm_site == PALM_SITE and hand.inferred == ("palm_site", "approach_axis", "fingertip_sites",
                                                              "contact_sites")
    palm = site_poses(hand, np.zeros(hand.nj), [PALM_SITE])
    np.testing.assert_allclose(palm.position[0], [0, 0, 0.01], atol=1e-9)
    np.testing.assert_allclose(palm.rotation[0] @ hand.approach_axis, [0, 0, 1], atol=1e-9)
    assert hand.fingertip_sites == (FINGERTIP_PREFIX + "left", FINGERTIP_PREFIX + "right")
    tips = site_poses(hand, np.zeros(hand.nj), hand.fingertip_sites).position
    direction = np.array([1.0, 0.0, 0.5]) / np.linalg.norm([1.0, 0.0, 0.5])
    expected_left = np.array([-0.03, 0, 0.01]) + [0, 0, 0.05] + 0.008 * direction
    np.testing.assert_allclose(tips[0], expected_left, atol=1.5e-3)
    np.testing.assert_allclose(tips[1], expected_left * [-1, 1, 1], atol=1.5e-3)  # mirrored about x = 0
    assert set(hand.contact_sites) == {*hand.fingertip_sites, PALM_SITE, "palm_centre", "left_tip", "right_tip"}
    # a sidecar that names the frames keeps them, and nothing is inferred
    (tmp_path / "gripper.toml").write_text('palm_site = "palm_centre"\nfingertip_sites = ["left_tip", "right_tip"]\n')
    named = load_robot(str(path))
    assert named.palm_site == "palm_centre" and named.inferred == () and named.fingertip_sites == ("left_tip",
                                                                                                    "right_tip")


SIDECAR_ERRORS = [
    ('palm_sight = "palm_centre"\n', ModelError, "unknown keys \\['palm_sight'\\]"),
    ('palm_site = "nowhere"\n', NotFoundError, "unknown site 'nowhere'; available: left_tip, palm_centre, right_tip"),
    ("palm_site = [unclosed\n", ModelError, "not valid TOML"),
    ('posture_actuators = ["spreed"]\n', NotFoundError, "unknown actuator 'spreed'"),
    ('clutch_couplings = ["nothing"]\n', NotFoundError, "unknown equality 'nothing'"),
    ('backdrivable = "no"\n', ModelError, "backdrivable must be true or false"),
    ('digit_bases = ["left", "elbow"]\n', NotFoundError, "unknown body 'elbow'"),
    ('fingertip_sites = ["left_tip", "right_tip"]\ndigit_bases = ["left"]\n', ModelError,
     "digit_bases must name one body per fingertip site \\(2\\); got 1"),
    ('opposition_actuator = "thumb"\n', NotFoundError, "unknown actuator 'thumb'"),
    ("palm_axes = [[1, 0, 0], [0, 1, 0], [0, 0, -1]]\n", ModelError, "palm_axes must be 3 rows of a rotation"),
    ("palm_axes = [1, 0, 0]\n", ModelError, "palm_axes must be 3 rows of a rotation"),
    ("home = { left_j = 2.0 }\n", ModelError, "home left_j must be a number within the joint range \\[0, 1\\]"),
    ('home = { left_j = "open" }\n', ModelError, "home left_j must be a number"),
    ("home = { elbow = 0.5 }\n", NotFoundError, "unknown joint 'elbow'"),
    ("home = 0.5\n", ModelError, "home must be a table of joint = value"),
    ("hand_prefix = 3\n", ModelError, "hand_prefix must be a string"),
    ('[sites.s]\nbody = "elbow"\n', NotFoundError, "unknown body 'elbow'"),
    ('[sites.left_tip]\nbody = "left"\n', ModelError, "sidecar site 'left_tip' is a site of the MJCF already"),
    ('[sites.s]\nbody = "left"\npos = [0, 1]\n', ModelError, "sites.s needs pos = 3 finite numbers"),
    ('[sites.s]\nbody = "left"\nquat = [0, 0, 0, 0]\n', ModelError, "not all zero"),
    ('[sites.s]\nbody = "left"\nfoot = 1\n', ModelError, "sites.s must be"),
    ('sites = 3\n', ModelError, "sidecar sites must be a table"),
]


@pytest.mark.parametrize(("text", "error", "message"), SIDECAR_ERRORS)
def test_sidecar_errors_name_what_is_wrong(tmp_path, text, error, message):
    path = tmp_path / "gripper.xml"
    path.write_text(USER_HAND)
    (tmp_path / "gripper.toml").write_text(text)
    with pytest.raises(error, match=message):
        load_robot(path)


def test_a_builtin_hand_loaded_by_its_file_keeps_its_traits():
    from synergrasp.objects import parse_spec
    from synergrasp.robots.model import MODELS_DIR
    from synergrasp.sim.scene import physics_scene

    by_name, by_path = load_robot("barrett"), load_robot(MODELS_DIR / "barrett.xml")
    assert by_name.name != by_path.name  # nothing can be looked up by the name
    for trait in ("posture_actuators", "backdrivable", "clutch_couplings", "digit_bases", "opposition_actuator",
                  "hand_prefix"):
        assert getattr(by_path, trait) == getattr(by_name, trait), trait
    np.testing.assert_array_equal(by_path.home, by_name.home)
    assert by_path.posture_actuators == ("spread",) and not by_path.backdrivable
    ball = parse_spec("sphere:diameter=0.06")
    scenes = [physics_scene(hand, ball) for hand in (by_name, by_path)]
    assert len(scenes[1].switches) == len(scenes[0].switches) == 3  # the TorqueSwitch of each finger


def test_unknown_name_lists_the_builtins_and_bad_files_fail_clearly(tmp_path):
    with pytest.raises(NotFoundError, match="unknown robot 'shadow'; available: barrett"):
        load_robot("shadow")
    with pytest.raises(ModelError, match="does not exist"):
        load_robot(tmp_path / "missing.xml")
    ball = tmp_path / "ball.xml"
    ball.write_text(
        USER_HAND.replace('<joint name="left_j" axis="0 1 0" range="0 1"/>', '<joint name="left_j" type="ball"/>')
        .replace('<equality><joint joint1="right_j" joint2="left_j"/></equality>', "")
        .replace('<position joint="left_j" kp="5"/>', '<position joint="right_j" kp="5"/>')
    )
    with pytest.raises(ModelError, match="only hinge and slide joints"):
        load_robot(ball)
    # a site actuator is refused, not read as a joint actuator of the site's index
    site = tmp_path / "site.xml"
    site.write_text(USER_HAND.replace('<position joint="left_j" kp="5"/>',
                                      '<general name="push" site="left_tip" gear="1 0 0 0 0 0"/>'))
    with pytest.raises(ModelError, match="actuator push has a site transmission; only joint and fixed-tendon"):
        load_robot(site)
    # a connect equality that ties two fingers together is a loop no linear coupling keeps closed: refused
    loop = tmp_path / "loop.xml"
    loop.write_text(USER_HAND.replace('<equality>', '<equality><connect body1="left" body2="right" anchor="0 0 .05"/>'))
    with pytest.raises(ModelError, match="does not follow its actuated joints linearly: its loops open by up to"):
        load_robot(loop)


def test_a_fixed_tendon_actuator_is_one_coordinate_split_by_its_coefficients(tmp_path):
    """Shadow's J1 + J2: a position actuator on a fixed tendon ``2 left + 1 right`` drives one coordinate, the
    tendon's first joint; the other follows as ``right = (1 / 2) left`` (the least-norm split of the tendon's
    length), and the servo's target for a coordinate value ``a`` is the tendon length ``2 a + a / 2``, which
    MuJoCo's own tendon length agrees with."""
    import mujoco

    from synergrasp.objects import get_object
    from synergrasp.sim.scene import physics_scene

    tendon = tmp_path / "tendon.xml"
    tendon.write_text(
        USER_HAND.replace('<equality><joint joint1="right_j" joint2="left_j"/></equality>',
                          '<tendon><fixed name="both"><joint joint="left_j" coef="2"/><joint joint="right_j" '
                          'coef="1"/></fixed></tendon>')
        .replace('<position joint="left_j" kp="5"/>', '<position name="close" tendon="both" kp="5"/>')
    )
    hand = load_robot(tendon)
    assert hand.actuated_names == ("left_j",) and hand.actuator_names == ("close",)
    np.testing.assert_allclose(hand.coupling[:, 0], [1.0, 0.5])
    np.testing.assert_allclose(hand.actuator_controls(np.array([0.4])), [2.5 * 0.4])
    scene = physics_scene(hand, get_object("sphere:diameter=0.05"))
    data = mujoco.MjData(scene.model)
    scene.set_joints(data, hand.joints_from_actuated(np.array([0.4])))
    mujoco.mj_forward(scene.model, data)
    scene.set_servo_targets(data, np.array([0.4]))
    assert data.ctrl[scene.actuators[0]] == pytest.approx(data.ten_length[0], abs=1e-12)


SITES_SIDECAR = '''palm_site = "palm_frame"
fingertip_sites = ["left_end", "right_end"]
contact_sites = ["left_end", "right_end"]
[sites.palm_frame]
body = "palm_body"
pos = [0.0, 0.0, 0.01]
[sites.left_end]
body = "left"
pos = [0.0, 0.0, 0.058]
quat = [0.0, 2.0, 0.0, 0.0]
[sites.right_end]
body = "right"
pos = [0.0, 0.0, 0.058]
'''


def test_sidecar_sites_by_body_and_offset_agree_with_mujoco(tmp_path):
    """A hand without the sites the tool needs names them by body + offset in its sidecar, the MJCF untouched."""
    import mujoco

    from synergrasp.objects import get_object
    from synergrasp.robots import site_poses
    from synergrasp.sim.scene import physics_scene

    path = tmp_path / "gripper.xml"
    path.write_text(USER_HAND.replace('<site name="left_tip" pos="0 0 .058"/>', "").replace(
        '<site name="right_tip" pos="0 0 .058"/>', "").replace('<site name="palm_centre" pos="0 0 .01"/>', ""))
    (tmp_path / "gripper.toml").write_text(SITES_SIDECAR)
    hand = load_robot(path)
    assert hand.palm_site == "palm_frame" and hand.fingertip_sites == ("left_end", "right_end")
    q = np.array([[0.3, 0.3]])
    ours = site_poses(hand, q, ["palm_frame", "left_end", "right_end"])
    data = mujoco.MjData(hand.mj_model)
    data.qpos[:] = q[0]
    mujoco.mj_kinematics(hand.mj_model, data)
    for k, name in enumerate(("palm_frame", "left_end", "right_end")):
        site = hand.mj_model.site(name)
        np.testing.assert_allclose(ours.position[0, k], data.site_xpos[site.id], atol=1e-12)
        np.testing.assert_allclose(ours.rotation[0, k], data.site_xmat[site.id].reshape(3, 3), atol=1e-12)
    np.testing.assert_allclose(hand.mj_model.site("left_end").quat, [0.0, 1.0, 0.0, 0.0])  # normalized
    scene = physics_scene(hand, get_object("sphere:diameter=0.04"))  # the scene is built with the sites too
    assert mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_SITE, "palm_frame") >= 0


def test_a_shipped_allegro_gets_its_frames_from_a_sidecar_alone(tmp_path):
    """The Allegro of ../shared/ecosystem as shipped has no site at all; a sidecar passed by path gives it a palm
    frame and fingertips on its tip bodies, and MuJoCo puts them where the tool does."""
    import mujoco

    from synergrasp.robots import site_poses

    mjcf = Path(__file__).resolve().parents[2] / "shared" / "ecosystem" / "hands" / "wonik_allegro" / "right_hand.xml"
    if not mjcf.is_file():
        pytest.skip("the shared ecosystem hands are not on this machine")
    tips = ["ff_tip", "mf_tip", "rf_tip", "th_tip"]
    sidecar = tmp_path / "allegro.toml"
    sidecar.write_text('palm_site = "palm_frame"\nfingertip_sites = [' + ", ".join(f'"{t}_site"' for t in tips)
                       + ']\n[sites.palm_frame]\nbody = "palm"\npos = [0.0, 0.0, 0.0]\n'
                       + "".join(f'[sites.{t}_site]\nbody = "{t}"\n' for t in tips))
    hand = load_robot(mjcf, sidecar=sidecar)
    assert hand.mj_model.nsite == 5 and hand.fingertip_sites == tuple(f"{t}_site" for t in tips)
    q = np.random.default_rng(0).uniform(hand.joint_lower, hand.joint_upper)
    ours = site_poses(hand, q[None], list(hand.fingertip_sites)).position[0]
    data = mujoco.MjData(hand.mj_model)
    data.qpos[[hand.mj_model.joint(n).qposadr[0] for n in hand.joint_names]] = q
    mujoco.mj_kinematics(hand.mj_model, data)
    root = hand.mj_model.body(hand.root_body).id  # ours are in the root body frame
    expected = (data.site_xpos[[hand.mj_model.site(s).id for s in hand.fingertip_sites]] - data.xpos[root]) \
        @ data.xmat[root].reshape(3, 3)
    np.testing.assert_allclose(ours, expected, atol=1e-9)


def test_a_sidecar_named_on_the_command_line_goes_with_the_hand_into_its_grasp_file(tmp_path, capsys):
    """``--sidecar`` names a sidecar that lies anywhere; the grasp file stores the hand as ``HAND?sidecar=PATH``,
    both paths relative to the file, so a later command (here after the whole folder moved) loads the same hand."""
    import json
    import shutil

    from synergrasp.cli import main
    from synergrasp.io import read_grasps

    project = tmp_path / "project"
    (project / "hands").mkdir(parents=True)
    (project / "hands" / "right_hand.xml").write_text(USER_HAND)
    (project / "config").mkdir()
    (project / "config" / "mine.toml").write_text('palm_site = "palm_centre"\n')
    hand, sidecar = str(project / "hands" / "right_hand.xml"), str(project / "config" / "mine.toml")
    assert main(["robots", "--hand", hand, "--sidecar", sidecar, "--json"]) == 0
    described = json.loads(capsys.readouterr().out)
    assert described["palm"]["site"] == "palm_centre" and described["sidecar"] == sidecar
    assert load_robot(hand).palm_site == PALM_SITE  # without it: the inferred palm
    out = project / "data" / "grasps.h5"
    out.parent.mkdir()
    assert main(["generate", "--hand", hand, "--sidecar", sidecar, "--object", "sphere:diameter=0.05",
                 "--positions", "1", "--orientations", "2", "--workers", "1", "--quiet", "--out", str(out)]) == 0
    capsys.readouterr()
    import h5py
    with h5py.File(out) as stored:
        assert stored.attrs["hand"] == "../hands/right_hand.xml?sidecar=../config/mine.toml"
    shutil.move(project, tmp_path / "moved")
    moved = read_grasps(tmp_path / "moved" / "data" / "grasps.h5")
    assert moved.hand == f"{tmp_path / 'moved' / 'hands' / 'right_hand.xml'}?sidecar={tmp_path / 'moved' / 'config' / 'mine.toml'}"
    assert load_robot(moved.hand).palm_site == "palm_centre"
    assert main(["robots", "--sidecar", sidecar]) == 2
    assert "--sidecar needs --hand" in capsys.readouterr().err


def test_a_builtin_hand_takes_a_sidecar_of_its_own_and_the_builtin_is_unchanged(tmp_path):
    sidecar = tmp_path / "barrett_free_spread.toml"
    builtin = (Path(load_robot("barrett").mjcf_path).with_suffix(".toml")).read_text()
    sidecar.write_text(builtin.replace('posture_actuators = ["spread"]', "posture_actuators = []"))
    mine = load_robot("barrett", sidecar=sidecar)
    assert mine.posture_actuators == () and load_robot("barrett").posture_actuators == ("spread",)
    assert load_robot(f"barrett?sidecar={sidecar}").posture_actuators == ()
    with pytest.raises(ModelError, match="already names a sidecar"):
        load_robot(f"barrett?sidecar={sidecar}", sidecar=sidecar)
