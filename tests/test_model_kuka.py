"""The KUKA LWR 4+ model (kuka_lwr4.xml) against its standard-DH table, and the arm + SCHUNK SVH composition.

References typed here on purpose (robots.md): the DH table, the limits in degrees, the velocity and torque limits.
"""

from __future__ import annotations


import tomllib
from pathlib import Path

import mujoco
import numpy as np
import pytest

import synergrasp.robots
from synergrasp.robots.compose import combined_blocks, compose_combined

MODELS = Path(synergrasp.robots.__file__).parent / "models"
ARM_XML = MODELS / "kuka_lwr4.xml"

JOINTS = ("a1", "a2", "e1", "a3", "a4", "a5", "a6")
# Standard DH (d [m], a [m], alpha [rad]) per joint, theta_i = q_i; the last row carries the flange offset.
DH = np.array(
    [
        (0.310, 0.0, np.pi / 2),
        (0.0, 0.0, -np.pi / 2),
        (0.400, 0.0, -np.pi / 2),
        (0.0, 0.0, np.pi / 2),
        (0.390, 0.0, np.pi / 2),
        (0.0, 0.0, -np.pi / 2),
        (0.078, 0.0, 0.0),
    ]
)
LIMITS_DEG = (170, 120, 170, 120, 170, 120, 170)
MAX_VELOCITY_DEG_S = (110, 110, 128, 128, 204, 184, 184)
MAX_TORQUE_NM = (176, 176, 100, 100, 100, 38, 38)
# Franka Panda limits [deg] that some toolboxes ship under an LWR4 name (robots.md warning): must not be ours.
PANDA_UPPER_DEG = (166, 101, 166, -4, 166, 215, 166)


def dh_flange_pose(q: np.ndarray) -> np.ndarray:
    """T_base_flange (4, 4) of one configuration q (7,) [rad] by the standard-DH product Rz Tz Tx Rx."""
    T = np.eye(4)
    for theta, (d, a, alpha) in zip(q, DH):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        T = T @ np.array(
            [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]]
        )
    return T


def site_pose(m: mujoco.MjModel, d: mujoco.MjData, name: str) -> np.ndarray:
    """T_world_site (4, 4) from the last kinematics pass."""
    T = np.eye(4)
    T[:3, :3] = d.site(name).xmat.reshape(3, 3)
    T[:3, 3] = d.site(name).xpos
    return T


def set_joints(m: mujoco.MjModel, d: mujoco.MjData, names, q) -> None:
    d.qpos[:] = m.qpos0
    for name, value in zip(names, q):
        d.qpos[m.joint(name).qposadr[0]] = value
    mujoco.mj_kinematics(m, d)


def random_q(m: mujoco.MjModel, names, rng, batch: int) -> np.ndarray:
    ranges = np.array([m.joint(n).range for n in names])
    return rng.uniform(ranges[:, 0], ranges[:, 1], size=(batch, len(names)))


@pytest.fixture(scope="module")
def arm():
    return mujoco.MjModel.from_xml_path(str(ARM_XML))


def test_arm_structure_joint_names_and_root(arm):
    assert arm.njnt == 7 and arm.nu == 7
    assert tuple(arm.joint(i).name for i in range(arm.njnt)) == JOINTS
    assert np.all(arm.jnt_type == int(mujoco.mjtJoint.mjJNT_HINGE))
    top_level = [b for b in range(1, arm.nbody) if arm.body_parentid[b] == 0]
    assert [arm.body(b).name for b in top_level] == ["base"]
    np.testing.assert_array_equal(arm.body_pos[top_level[0]], 0.0)
    np.testing.assert_array_equal(arm.body_quat[top_level[0]], [1, 0, 0, 0])
    assert arm.body_jntnum[top_level[0]] == 0 and arm.nbody == 10  # world, base, link1..7, flange


def test_flange_pose_equals_standard_dh_forward_kinematics(arm):
    d = mujoco.MjData(arm)
    rng = np.random.default_rng(0)
    for q in np.vstack([np.zeros(7), random_q(arm, JOINTS, rng, 20)]):
        set_joints(arm, d, JOINTS, q)
        np.testing.assert_allclose(site_pose(arm, d, "flange"), dh_flange_pose(q), atol=1e-9)


def test_joint_limits_are_the_lwr4_limits_not_panda_ones(arm):
    limits = np.deg2rad(LIMITS_DEG)
    np.testing.assert_allclose(arm.jnt_range, np.column_stack([-limits, limits]), rtol=0, atol=1e-15)
    assert np.all(arm.jnt_limited)
    assert not np.allclose(np.rad2deg(arm.jnt_range[:, 1]), PANDA_UPPER_DEG, atol=1)


def test_actuators_are_force_limited_position_servos_over_the_joint_ranges(arm):
    for i, name in enumerate(JOINTS):
        act = arm.actuator(i)
        assert arm.joint(act.trnid[0]).name == name
        assert act.biastype[0] == int(mujoco.mjtBias.mjBIAS_AFFINE) and act.gainprm[0] == -act.biasprm[1] > 0
        np.testing.assert_array_equal(act.ctrlrange, arm.joint(name).range)
        np.testing.assert_array_equal(act.forcerange, [-MAX_TORQUE_NM[i], MAX_TORQUE_NM[i]])
        assert act.forcelimited[0]


def test_sidecar_names_the_flange_and_the_velocity_limits(arm):
    sidecar = tomllib.loads((MODELS / "kuka_lwr4.toml").read_text())
    assert sidecar["kind"] == "arm"
    assert sidecar["flange_site"] == "flange"
    np.testing.assert_allclose(sidecar["max_velocity"], np.deg2rad(MAX_VELOCITY_DEG_S), rtol=1e-15)


def test_masses_are_about_sixteen_kilograms_with_positive_inertias(arm):
    assert 15.0 <= arm.body_mass.sum() <= 17.0
    links = [arm.body(f"link{i}").id for i in range(1, 8)]
    assert np.all(arm.body_mass[links] > 0) and np.all(arm.body_inertia[links] > 0)


def test_arm_is_redundant_rank_six_jacobian_at_generic_q_and_singular_when_stretched(arm):
    d = mujoco.MjData(arm)
    site = arm.site("flange").id

    def rank(q):
        set_joints(arm, d, JOINTS, q)
        mujoco.mj_comPos(arm, d)
        jp, jr = np.zeros((3, arm.nv)), np.zeros((3, arm.nv))
        mujoco.mj_jacSite(arm, d, jp, jr, site)
        return np.linalg.matrix_rank(np.vstack([jp, jr]), tol=1e-8)

    assert rank(random_q(arm, JOINTS, np.random.default_rng(3), 1)[0]) == 6
    assert rank(np.zeros(7)) < 6  # stretched straight up: the test above can fail


def test_geoms_collide_with_objects_but_not_with_each_other(arm):
    """Link capsules overlap at every joint; a box object through the forearm must be the only contact partner."""
    spec = mujoco.MjSpec.from_file(str(ARM_XML))
    spec.worldbody.add_geom(
        name="object", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.05, 0.05, 0.05], pos=[0.0, 0.0, 0.9]
    )
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    obj = m.geom("object").id
    assert d.ncon > 0
    assert all(obj in (c.geom1, c.geom2) for c in d.contact[: d.ncon])


def test_position_servos_track_a_target_under_their_torque_limits(arm):
    m = arm
    d = mujoco.MjData(m)
    target = random_q(m, JOINTS, np.random.default_rng(11), 1)[0] * 0.5
    d.ctrl[:] = target
    for _ in range(1500):  # 3 s at the default 2 ms time step
        mujoco.mj_step(m, d)
    np.testing.assert_allclose(d.qpos, target, atol=2e-3)
    assert np.all(np.abs(d.actuator_force) <= np.array(MAX_TORQUE_NM) + 1e-9)


# ---------------------------------------------------------------------------------------------------------------------
# kuka_lwr4_svh.xml = kuka_lwr4.xml verbatim + blocks between BLOCK_BEGIN / BLOCK_END lines (the hand asset, the mount).
# The arm is never typed twice by hand: after editing kuka_lwr4.xml, run `python -m synergrasp.robots.compose` to rebuild
# the combined file from it (its blocks are kept); the SVH itself is referenced by <attach>, never copied.

COMBINED_XML = MODELS / "kuka_lwr4_svh.xml"
HAND_XML = MODELS / "schunk_svh.xml"
HAND_PREFIX = "svh_"
# T_flange_handbase: the SVH base frame is the flange frame (documented in kuka_lwr4_svh.xml).
T_FLANGE_HANDBASE = np.eye(4)


@pytest.fixture(scope="module")
def combined():
    return mujoco.MjModel.from_xml_path(str(COMBINED_XML))


@pytest.fixture(scope="module")
def svh():
    return mujoco.MjModel.from_xml_path(str(HAND_XML))


def test_combined_file_is_the_arm_file_plus_its_marked_blocks():
    text = COMBINED_XML.read_text()
    blocks = combined_blocks(text)
    assert len(blocks) == 2
    assert compose_combined(ARM_XML.read_text(), blocks) == text


def test_combined_has_the_arm_joints_then_the_prefixed_hand_joints(combined, svh):
    names = [combined.joint(i).name for i in range(combined.njnt)]
    hand_names = [HAND_PREFIX + svh.joint(i).name for i in range(svh.njnt)]
    assert combined.njnt == 27 and svh.njnt == 20
    assert names == list(JOINTS) + hand_names
    assert np.all(combined.jnt_type == int(mujoco.mjtJoint.mjJNT_HINGE))
    assert combined.nu == 7 + svh.nu and combined.neq == svh.neq
    np.testing.assert_array_equal(combined.jnt_range[7:], svh.jnt_range)
    top_level = [b for b in range(1, combined.nbody) if combined.body_parentid[b] == 0]
    assert [combined.body(b).name for b in top_level] == ["base"]
    assert combined.body(HAND_PREFIX + "base").parentid[0] == combined.body("flange").id


def test_attached_hand_keeps_its_own_geometry_dynamics_actuators_and_couplings(combined, svh):
    """The arm's defaults must not leak into the attached hand: its part of the combined model equals the hand."""
    geoms = [combined.geom(HAND_PREFIX + svh.geom(i).name).id for i in range(svh.ngeom)]
    geom_fields = ("geom_type", "geom_size", "geom_pos", "geom_quat", "geom_contype", "geom_conaffinity", "geom_friction")
    for field in geom_fields:
        np.testing.assert_array_equal(getattr(combined, field)[geoms], getattr(svh, field), err_msg=field)
    bodies = [combined.body(HAND_PREFIX + svh.body(i).name).id for i in range(1, svh.nbody)]
    np.testing.assert_allclose(combined.body_mass[bodies], svh.body_mass[1:], rtol=1e-12)
    np.testing.assert_allclose(combined.dof_damping[7:], svh.dof_damping)
    np.testing.assert_allclose(combined.dof_armature[7:], svh.dof_armature)
    for field in ("actuator_gainprm", "actuator_biasprm", "actuator_ctrlrange", "actuator_forcerange"):
        np.testing.assert_allclose(getattr(combined, field)[7:], getattr(svh, field), err_msg=field)
    np.testing.assert_array_equal(combined.eq_obj1id - 7, svh.eq_obj1id)  # the arm's 7 joints come first
    np.testing.assert_array_equal(combined.eq_obj2id - 7, svh.eq_obj2id)
    np.testing.assert_allclose(combined.eq_data[:, :5], svh.eq_data[:, :5])


def test_combined_palm_pose_is_flange_pose_composed_with_the_hand_palm_pose(combined, svh, arm):
    sidecar = tomllib.loads((MODELS / "schunk_svh.toml").read_text())
    hand_sites = [sidecar["palm_site"], *sidecar["fingertip_sites"]]
    d_combined, d_arm, d_hand = mujoco.MjData(combined), mujoco.MjData(arm), mujoco.MjData(svh)
    hand_joints = [svh.joint(i).name for i in range(svh.njnt)]
    rng = np.random.default_rng(5)
    for q_arm, q_hand in zip(random_q(arm, JOINTS, rng, 8), random_q(svh, hand_joints, rng, 8)):
        set_joints(combined, d_combined, list(JOINTS) + [HAND_PREFIX + j for j in hand_joints], [*q_arm, *q_hand])
        set_joints(arm, d_arm, JOINTS, q_arm)
        set_joints(svh, d_hand, hand_joints, q_hand)
        T_base_flange = site_pose(arm, d_arm, "flange")
        for name in hand_sites:
            expected = T_base_flange @ T_FLANGE_HANDBASE @ site_pose(svh, d_hand, name)
            np.testing.assert_allclose(site_pose(combined, d_combined, HAND_PREFIX + name), expected, atol=1e-9)


def test_combined_sidecar_is_the_arm_sidecar_plus_the_prefixed_hand_sidecar():
    arm_side = tomllib.loads((MODELS / "kuka_lwr4.toml").read_text())
    hand_side = tomllib.loads((MODELS / "schunk_svh.toml").read_text())
    side = tomllib.loads((MODELS / "kuka_lwr4_svh.toml").read_text())
    assert side["kind"] == "arm_hand"
    assert side["flange_site"] == arm_side["flange_site"]
    assert side["max_velocity"][:7] == arm_side["max_velocity"]
    assert len(side["max_velocity"]) == 27 and all(v == np.inf for v in side["max_velocity"][7:])
    assert side["palm_site"] == HAND_PREFIX + hand_side["palm_site"]
    assert side["approach_axis"] == hand_side["approach_axis"]
    for key in ("fingertip_sites", "contact_sites", "posture_actuators", "digit_bases"):
        assert side[key] == [HAND_PREFIX + s for s in hand_side[key]], key
    assert side["opposition_actuator"] == HAND_PREFIX + hand_side["opposition_actuator"]
    assert side["palm_axes"] == hand_side["palm_axes"]
    assert side["home"] == arm_side["home"]
    assert side["hand_prefix"] == HAND_PREFIX


def test_combined_sidecar_sites_exist(combined):
    side = tomllib.loads((MODELS / "kuka_lwr4_svh.toml").read_text())
    sites = {combined.site(i).name for i in range(combined.nsite)}
    assert {side["palm_site"], side["flange_site"], *side["contact_sites"]} <= sites


def test_arm_and_hand_geoms_never_collide_with_each_other(combined):
    d = mujoco.MjData(combined)
    d.qpos[:] = combined.jnt_range[:, 1]  # hand closed, arm folded at its upper limits
    mujoco.mj_forward(combined, d)
    assert d.ncon == 0
