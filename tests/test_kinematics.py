"""Batched kinematics, both engines (MuJoCo row by row and the folded NumPy pass), against MuJoCo's own mj_kinematics
and mj_jacSite, on inline models and every built-in robot."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from synergrasp.robots import builtin_robot_names, load_robot
from synergrasp.robots import kinematics
from synergrasp.robots.kinematics import body_poses, site_jacobians, site_poses, site_poses_and_jacobians
from synergrasp.robots.model import compile_model

# Small models that exercise what the kinematics must get right: body offsets with rotations, two joints in one body,
# a joint anchor away from the body origin, a nonzero joint ref, a slide joint, rotated sites, branching, a root body
# away from the world origin.
INLINE_MODELS = {
    "chain": """
<mujoco><compiler angle="radian"/><worldbody>
  <body name="base">
    <geom type="box" size=".02 .02 .02"/>
    <body name="l1" pos="0 0 .1" quat="0.9238795 0 0.3826834 0">
      <joint name="j1" type="hinge" axis="0 0 1" range="-2 2"/>
      <joint name="j2" type="hinge" axis="1 0 0" pos="0 0.01 0.02" range="-2 2" ref="0.3"/>
      <geom type="capsule" fromto="0 0 0 0 0 .1" size=".01"/>
      <body name="l2" pos="0.01 0 .1" euler="0.3 -0.2 0.5">
        <joint name="s1" type="slide" axis="0 1 1" range="-0.05 0.05"/>
        <geom type="sphere" size=".01"/>
        <site name="tip" pos="0 0.02 0.03" euler="0.1 0.2 0.3"/>
      </body>
    </body>
    <body name="b2" pos="-0.05 0 0.02">
      <joint name="j3" type="hinge" axis="0 1 0" range="-1 1"/>
      <geom type="sphere" size=".01"/>
      <site name="other" pos="0 0 0.04"/>
    </body>
  </body>
</worldbody></mujoco>""",
    "mounted": """
<mujoco><compiler angle="radian"/><worldbody>
  <body name="base" pos="0.3 -0.2 0.5" euler="0.4 -0.7 1.1">
    <geom type="box" size=".02 .02 .02"/>
    <body name="l1" pos="0 0 .1"><joint name="j1" axis="0 1 0" range="-2 2"/><geom size=".01"/>
      <site name="tip" pos="0.02 0 0.05" euler="0.2 0 0.1"/></body>
  </body>
</worldbody></mujoco>""",
    "coupled": """
<mujoco><compiler angle="radian"/><option gravity="0 0 0" integrator="implicitfast"/><worldbody>
  <body name="base">
    <geom type="box" size=".02 .02 .02"/>
    <body name="a" pos="0 0 .05"><joint name="ja" axis="1 0 0" range="0 1.5"/><geom size=".01" mass="0.05"/>
      <body name="b" pos="0 0 .05"><joint name="jb" axis="1 0 0" range="0 1"/><geom size=".01" mass="0.05"/>
        <site name="tip" pos="0 0 .03"/></body></body>
  </body>
</worldbody>
<equality><joint joint1="jb" joint2="ja" polycoef="0.1 0.5 0 0 0"/></equality>
<actuator><position joint="ja" kp="1" kv="0.1"/></actuator></mujoco>""",
}


def _inline(name: str):
    return compile_model(mujoco.MjModel.from_xml_string(INLINE_MODELS[name]), name=name)


MODELS = [pytest.param(lambda n=n: _inline(n), id=f"inline-{n}") for n in INLINE_MODELS] + [
    pytest.param(lambda n=n: load_robot(n), id=n) for n in builtin_robot_names()
]


@pytest.fixture(params=["mujoco", "folded"])
def engine(request, monkeypatch):
    """Run a test through either engine of the kinematics (MuJoCo row by row, or the folded NumPy pass)."""
    monkeypatch.setattr(kinematics, "MUJOCO_BATCH", 10**9 if request.param == "mujoco" else 0)
    return request.param


def _random_q(model, rng, batch):
    low = np.where(np.isfinite(model.joint_lower), model.joint_lower, -np.pi)
    high = np.where(np.isfinite(model.joint_upper), model.joint_upper, np.pi)
    return rng.uniform(low, high, size=(batch, model.nj))


def _mujoco_reference(model, q):
    """Per-sample loop over mj_kinematics / mj_jacSite, expressed in the root body frame."""
    m = model.mj_model
    d = mujoco.MjData(m)
    qadr = [m.jnt_qposadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in model.joint_names]
    dadr = [m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n)] for n in model.joint_names]
    root = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, model.root_body)
    site_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, s) for s in model.tree.site_names]
    body_ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b) for b in model.tree.body_names]
    pos, rot, jac, bpos, brot = [], [], [], [], []
    for qi in q:
        d.qpos[:] = m.qpos0
        d.qpos[qadr] = qi
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        R0 = d.xmat[root].reshape(3, 3)
        p0 = d.xpos[root]
        pos.append([(d.site_xpos[s] - p0) @ R0 for s in site_ids])
        rot.append([R0.T @ d.site_xmat[s].reshape(3, 3) for s in site_ids])
        bpos.append([(d.xpos[b] - p0) @ R0 for b in body_ids])
        brot.append([R0.T @ d.xmat[b].reshape(3, 3) for b in body_ids])
        per_site = []
        for s in site_ids:
            jp = np.zeros((3, m.nv))
            jr = np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jp, jr, s)
            per_site.append(np.vstack([R0.T @ jp[:, dadr], R0.T @ jr[:, dadr]]))
        jac.append(per_site)
    return tuple(np.array(a) for a in (pos, rot, jac, bpos, brot))


@pytest.mark.parametrize("make", MODELS)
def test_batched_kinematics_matches_mujoco(make, engine):
    model = make()
    rng = np.random.default_rng(7)
    q = _random_q(model, rng, 12)
    ref_pos, ref_rot, ref_jac, ref_bpos, ref_brot = _mujoco_reference(model, q)
    poses = site_poses(model, q)
    np.testing.assert_allclose(poses.position, ref_pos, atol=1e-9)
    np.testing.assert_allclose(poses.rotation, ref_rot, atol=1e-9)
    bodies = body_poses(model, q)
    np.testing.assert_allclose(bodies.position, ref_bpos, atol=1e-9)
    np.testing.assert_allclose(bodies.rotation, ref_brot, atol=1e-9)
    np.testing.assert_allclose(site_jacobians(model, q), ref_jac, atol=1e-9)


@pytest.mark.parametrize("make", MODELS)
def test_single_configuration_equals_batch_of_one_and_subset_equals_all(make, engine):
    model = make()
    q = _random_q(model, np.random.default_rng(1), 3)
    every = site_poses(model, q)
    single = site_poses(model, q[1])
    np.testing.assert_array_equal(single.position, every.position[1])
    names = model.tree.site_names[-1:]
    subset = site_poses(model, q, names)
    np.testing.assert_allclose(subset.position[:, 0], every.position[:, -1], atol=1e-15)


@pytest.mark.parametrize("make", MODELS)
def test_poses_and_jacobians_in_one_pass_are_those_of_two(make, engine):
    model = make()
    q = _random_q(model, np.random.default_rng(5), 4)
    names = model.tree.site_names[::2]
    poses, jacobians = site_poses_and_jacobians(model, q, names, actuated=True)
    alone = site_poses(model, q, names)
    np.testing.assert_array_equal(poses.position, alone.position)
    np.testing.assert_array_equal(poses.rotation, alone.rotation)
    np.testing.assert_array_equal(jacobians, site_jacobians(model, q, names, actuated=True))
    single, jacobian = site_poses_and_jacobians(model, q[2], names)
    np.testing.assert_array_equal(single.position, alone.position[2])
    np.testing.assert_array_equal(jacobian, site_jacobians(model, q, names)[2])


@pytest.mark.parametrize("make", MODELS)
def test_jacobian_matches_finite_differences_of_site_positions(make, engine):
    model = make()
    q = _random_q(model, np.random.default_rng(3), 1)[0]
    J = site_jacobians(model, q)
    step = 1e-6
    for j in range(model.nj):
        dq = np.zeros(model.nj)
        dq[j] = step
        fd = (site_poses(model, q + dq).position - site_poses(model, q - dq).position) / (2 * step)
        np.testing.assert_allclose(J[:, :3, j], fd, atol=1e-6)


def test_base_pose_moves_every_site_rigidly(engine):
    model = _inline("chain")
    rng = np.random.default_rng(5)
    q = _random_q(model, rng, 4)
    from scipy.spatial.transform import Rotation

    R = Rotation.random(4, random_state=2).as_matrix()
    h = rng.normal(size=(4, 3))
    local = site_poses(model, q)
    moved = site_poses(model, q, base_position=h, base_rotation=R)
    np.testing.assert_allclose(moved.position, h[:, None] + np.einsum("bij,bnj->bni", R, local.position), atol=1e-12)
    np.testing.assert_allclose(moved.rotation, np.einsum("bij,bnjk->bnik", R, local.rotation), atol=1e-12)


def test_coupling_is_derived_from_the_equality_constraints():
    model = _inline("coupled")
    assert model.joint_names == ("ja", "jb")
    assert model.actuated_names == ("ja",)
    np.testing.assert_allclose(model.coupling, [[1.0], [0.5]])
    np.testing.assert_allclose(model.coupling_offset, [0.0, 0.1])
    np.testing.assert_allclose(model.joints_from_actuated([[1.0], [0.2]]), [[1.0, 0.6], [0.2, 0.2]])
    J = site_jacobians(model, [1.0, 0.6])
    Ja = site_jacobians(model, [1.0, 0.6], actuated=True)
    np.testing.assert_allclose(Ja[0, :, 0], J[0, :, 0] + 0.5 * J[0, :, 1])


def test_coupling_follows_mujoco_physics():
    """With the equality active, MuJoCo's simulated joints satisfy joints = C @ actuated + offset."""
    model = _inline("coupled")
    m = model.mj_model
    d = mujoco.MjData(m)
    d.ctrl[0] = 1.0
    for _ in range(3000):
        mujoco.mj_step(m, d)
    predicted = model.joints_from_actuated(d.qpos[:1])
    assert abs(d.qpos[0] - 1.0) < 1e-2  # the actuator brought the leader near its target
    np.testing.assert_allclose(d.qpos, predicted, atol=1e-3)


@pytest.mark.parametrize("make", MODELS)
def test_point_jacobians_match_site_jacobians_at_site_positions(make, engine):
    """A point placed where a site is has the site's position and translational Jacobian."""
    from synergrasp.robots.kinematics import point_jacobians

    model = make()
    tree = model.tree
    q = _random_q(model, np.random.default_rng(11), 5)
    positions, J = point_jacobians(model, q, tree.site_body, tree.site_pos, actuated=True)
    np.testing.assert_allclose(positions, site_poses(model, q).position, atol=1e-12)
    np.testing.assert_allclose(J, site_jacobians(model, q, actuated=True)[:, :, :3], atol=1e-12)
