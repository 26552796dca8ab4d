"""Closed-chain linkages: a two-finger parallelogram gripper (written for these tests, shaped like the Robotiq 2F-85:
four-bar fingers closed by connect equalities, one affine servo on a tendon of the two drivers) against MuJoCo."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from synergrasp.cli import main
from synergrasp.robots import load_robot

GRIPPER = """<mujoco model="parallel_linkage_gripper">
  <compiler angle="radian" autolimits="true"/>
  <default>
    <joint axis="1 0 0" damping="0.05" armature="0.001"/>
    <geom friction="1 0.005 0.0001" density="1000"/>
    <default class="driver"><joint range="0 0.8"/></default>
    <default class="passive"><joint range="-1 1" damping="0.01"/></default>
  </default>
  <worldbody>
    <body name="base">
      <geom name="palm" type="box" size="0.05 0.05 0.012" pos="0 0 0.012"/>
      <body name="right_driver" pos="0 0.025 0.03">
        <joint name="right_driver_joint" class="driver"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.05" size="0.004"/>
      </body>
      <body name="right_rocker" pos="0 0.04 0.03">
        <joint name="right_rocker_joint" class="passive"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.05" size="0.004"/>
        <body name="right_pad" pos="0 0 0.05">
          <joint name="right_pad_joint" class="passive"/>
          <geom name="right_pad" type="box" pos="0 -0.009 0.025" size="0.012 0.004 0.025"/>
        </body>
      </body>
      <body name="left_driver" pos="0 -0.025 0.03" quat="0 0 0 1">
        <joint name="left_driver_joint" class="driver"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.05" size="0.004"/>
      </body>
      <body name="left_rocker" pos="0 -0.04 0.03" quat="0 0 0 1">
        <joint name="left_rocker_joint" class="passive"/>
        <geom type="capsule" fromto="0 0 0 0 0 0.05" size="0.004"/>
        <body name="left_pad" pos="0 0 0.05">
          <joint name="left_pad_joint" class="passive"/>
          <geom name="left_pad" type="box" pos="0 -0.009 0.025" size="0.012 0.004 0.025"/>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <exclude body1="right_driver" body2="right_pad"/>
    <exclude body1="left_driver" body2="left_pad"/>
    <exclude body1="base" body2="right_driver"/>
    <exclude body1="base" body2="right_rocker"/>
    <exclude body1="base" body2="left_driver"/>
    <exclude body1="base" body2="left_rocker"/>
  </contact>
  <tendon>
    <fixed name="split">
      <joint joint="right_driver_joint" coef="0.5"/>
      <joint joint="left_driver_joint" coef="0.5"/>
    </fixed>
  </tendon>
  <equality>
    <connect name="right_loop" body1="right_pad" body2="right_driver" anchor="0 -0.015 0"/>
    <connect name="left_loop" body1="left_pad" body2="left_driver" anchor="0 -0.015 0"/>
    <joint joint1="left_driver_joint" joint2="right_driver_joint"/>
  </equality>
  <actuator>
    <general name="fingers" tendon="split" biastype="affine" gainprm="2" biasprm="0 -20 -1" ctrlrange="0 8"
             forcerange="-5 5"/>
  </actuator>
</mujoco>
"""

# the same fingers with the rocker moved off the parallelogram: a crank-rocker whose free motion is far from linear
CRANK_ROCKER = (GRIPPER.replace('name="right_rocker" pos="0 0.04 0.03"', 'name="right_rocker" pos="0 0.045 0.045"')
                .replace('name="left_rocker" pos="0 -0.04 0.03"', 'name="left_rocker" pos="0 -0.045 0.045"')
                .replace('name="right_pad" pos="0 0 0.05"', 'name="right_pad" pos="0 0 0.02"')
                .replace('name="left_pad" pos="0 0 0.05"', 'name="left_pad" pos="0 0 0.02"')
                .replace('anchor="0 -0.015 0"', 'anchor="0 -0.02 0.015"'))


@pytest.fixture(scope="module")
def gripper(tmp_path_factory):
    path = tmp_path_factory.mktemp("linkage") / "gripper.xml"
    path.write_text(GRIPPER)
    return load_robot(path)


def _equality_violation(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    mujoco.mj_forward(model, data)
    rows = data.efc_type[: data.nefc] == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    return float(np.max(np.abs(data.efc_pos[: data.nefc][rows]), initial=0.0))


def test_a_parallelogram_linkage_is_one_coordinate_whose_loops_mujoco_finds_closed(gripper):
    """One actuated coordinate (the tendon's first driver; the joint equality that says the same is one coupling);
    each rocker turns with its driver and each pad against it (a parallelogram keeps the pad parallel); with the
    joints set from the coupling anywhere in the range, MuJoCo's own equality rows are satisfied."""
    assert gripper.actuated_names == ("right_driver_joint",)
    expected = {"right_driver_joint": 1, "right_rocker_joint": 1, "right_pad_joint": -1,
                "left_driver_joint": 1, "left_rocker_joint": 1, "left_pad_joint": -1}
    np.testing.assert_allclose(gripper.coupling[:, 0], [expected[n] for n in gripper.joint_names], atol=1e-4)
    np.testing.assert_allclose(gripper.coupling_offset, 0.0, atol=1e-4)
    assert gripper.linkage_closure < 1e-5
    model = gripper.mj_model
    data = mujoco.MjData(model)
    for a in np.linspace(0.0, 0.8, 7):
        data.qpos[:] = gripper.joints_from_actuated(np.array([a]))
        assert _equality_violation(model, data) < 1e-5


def test_the_gripper_under_its_own_servo_rests_where_the_model_puts_it(gripper):
    """The servo's control from ``actuator_controls`` (an affine servo, control = 10 x tendon length) brings the
    MuJoCo model, gravity and contacts off, to the joints of the kinematic model."""
    model = gripper.mj_model
    flags = int(model.opt.disableflags)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONTACT | mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    data = mujoco.MjData(model)
    try:
        for a in (0.2, 0.5, 0.7):
            mujoco.mj_resetData(model, data)
            data.ctrl[:] = gripper.actuator_controls(np.array([a]))
            assert data.ctrl[0] == pytest.approx(10 * a)
            for _ in range(3000):
                mujoco.mj_step(model, data)
            np.testing.assert_allclose(data.qpos, gripper.joints_from_actuated(np.array([a])), atol=3e-3)
    finally:
        model.opt.disableflags = flags


def test_each_finger_of_the_linkage_is_one_digit_with_its_pad_as_the_tip(gripper):
    assert gripper.fingertip_sites == ("synergrasp_tip_right_pad", "synergrasp_tip_left_pad")


def test_robots_reports_the_linkage_and_a_nonlinear_one_is_refused_in_one_line(tmp_path, capsys):
    good, bad = tmp_path / "gripper.xml", tmp_path / "crank_rocker.xml"
    good.write_text(GRIPPER)
    bad.write_text(CRANK_ROCKER)
    assert main(["robots", "--hand", str(good)]) == 0
    assert "closed-chain linkage: right_loop, left_loop" in capsys.readouterr().out
    assert main(["robots", "--hand", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "does not follow its actuated joints linearly" in err
    assert "loops open by up to" in err


@pytest.mark.slow
def test_the_linkage_gripper_generates_grasps_that_hold_in_mujoco(tmp_path, capsys):
    hand = tmp_path / "gripper.xml"
    hand.write_text(GRIPPER)
    out = tmp_path / "grasps.h5"
    assert main(["generate", "--hand", str(hand), "--object", "box:length=0.03,width=0.03,height=0.06",
                 "--positions", "2", "--orientations", "10", "--workers", "1", "--quiet", "--out", str(out)]) == 0
    assert main(["validate", str(out), "--workers", "1", "--quiet"]) == 0
    capsys.readouterr()
    from synergrasp.io import read_grasps

    grasps = read_grasps(out)
    feasible = grasps.feasible
    assert feasible.sum() >= 2
    assert grasps.success[feasible].mean() >= 0.75
