"""MuJoCo checks shared by the robot model tests: probes on geom surfaces, closing in physics, self-contacts."""

from __future__ import annotations

import tomllib

import mujoco
import numpy as np


def probe_distances(xml_path, site_names, offset: float = 1e-3) -> np.ndarray:
    """Signed distance [m] from each site, and from the site moved +-offset along its +z, to its body's geoms.

    Uses MuJoCo's own mj_geomDistance: a tiny probe sphere (no contacts, no mass) is added at each point of each
    site's body, and the smallest distance to the collision geoms of that body (their union) is returned.

    Returns:
        (nsite, 3) [m]: columns are the site itself, +offset along +z, -offset along +z.
    """
    base = mujoco.MjModel.from_xml_path(str(xml_path))
    spec = mujoco.MjSpec.from_file(str(xml_path))
    radius = 1e-6
    probes = []
    for name in site_names:
        sid = base.site(name).id
        body = base.body(base.site_bodyid[sid])
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, base.site_quat[sid])
        normal = rot.reshape(3, 3)[:, 2]
        row = []
        for k, shift in enumerate((0.0, offset, -offset)):
            probe = spec.body(body.name).add_geom()
            probe.name = f"probe_{name}_{k}"
            probe.type = mujoco.mjtGeom.mjGEOM_SPHERE
            probe.size = [radius, 0, 0]
            probe.pos = base.site_pos[sid] + shift * normal
            probe.contype, probe.conaffinity, probe.mass = 0, 0, 0.0
            row.append(probe.name)
        probes.append((row, body.name))
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    out = np.empty((len(site_names), 3))
    for i, (row, body) in enumerate(probes):
        bid = m.body(body).id
        targets = [g for g in range(m.ngeom) if m.geom_bodyid[g] == bid and not m.geom(g).name.startswith("probe_")]
        assert targets, f"site {site_names[i]} is on a body without geoms"
        for k, probe in enumerate(row):
            pid = m.geom(probe).id
            out[i, k] = min(mujoco.mj_geomDistance(m, d, pid, g, 0.05, None) for g in targets) + radius
    return out


def close_in_physics(m: mujoco.MjModel, ctrl: np.ndarray, seconds: float) -> mujoco.MjData:
    """Drive the position actuators to ``ctrl`` (nu,) with physics (gravity, equalities active), no object."""
    d = mujoco.MjData(m)
    d.ctrl[:] = ctrl
    for _ in range(int(round(seconds / m.opt.timestep))):
        mujoco.mj_step(m, d)
    return d


def add_object_sphere(xml_path, pos, radius: float) -> mujoco.MjModel:
    """The hand plus a free sphere with MuJoCo's default contype = conaffinity = 1 (an object)."""
    spec = mujoco.MjSpec.from_file(str(xml_path))
    body = spec.worldbody.add_body()
    body.name = "object"
    body.pos = pos
    body.add_freejoint()
    geom = body.add_geom()
    geom.name = "object"
    geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
    geom.size = [radius, 0, 0]
    return spec.compile()


def self_contacts_with_collisions_on(xml_path, qpos: np.ndarray) -> int:
    """Contacts at ``qpos`` if every hand geom had contype = 1: shows that the bit scheme is what excludes them."""
    spec = mujoco.MjSpec.from_file(str(xml_path))
    for geom in spec.geoms:
        geom.contype = 1
    m = spec.compile()
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    return d.ncon


def assert_contact_sites_on_surfaces(xml_path, sidecar_path) -> None:
    """Every contact site (and the palm site) of the sidecar lies on its body's geoms (within 0.5 mm), +z outward."""
    sidecar = tomllib.loads(sidecar_path.read_text())
    sites = sidecar["contact_sites"] + [sidecar["palm_site"]]
    dist = probe_distances(xml_path, sites)
    np.testing.assert_allclose(dist[:, 0], 0.0, atol=5e-4, err_msg=str(sites))
    np.testing.assert_allclose(dist[:, 1], 1e-3, atol=2e-4)  # +z leaves the link
    assert np.all(dist[:, 2] < -8e-4)  # -z goes into it


BARRETT_WRAP_ROTATION = np.column_stack([[0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
"""Barrett root frame in the object frame of a wrap grasp: flexion axes along the object z, approach along +x."""


def wrap_barrett(hand, obj, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """A Barrett wrap grasp of an upright cylinder of ``radius`` [m]: the palm 2 mm from it, the fingers closed onto
    it (found on a static copy): root position (3,) [m] (rotation :data:`BARRETT_WRAP_ROTATION`) and joints."""
    from synergrasp.sim.execute import execute_grasp
    from synergrasp.sim.options import ExecutionOptions
    from synergrasp.sim.scene import physics_scene

    position = -BARRETT_WRAP_ROTATION @ np.array([0.0, 0.0, palm_height(hand) + radius + 0.002])
    static = physics_scene(hand, obj, fixed_object=True)
    closing = ExecutionOptions(retreat=0.0, opening=0.0, closing=float(hand.actuated_upper.max()))
    joints = execute_grasp(static, mujoco.MjData(static.model), position, BARRETT_WRAP_ROTATION, np.zeros(hand.nj),
                           closing).joints
    return position, joints


def palm_height(hand) -> float:
    """Height [m] of ``hand``'s palm site over its root origin along the root z axis, at the zero posture, read from
    the model (for the Barrett hand: the palm surface, with root z the approach axis)."""
    from synergrasp.robots import site_poses

    return float(site_poses(hand, np.zeros(hand.nj), [hand.palm_site]).position[0, 2])


# A two-finger gripper as a user would write it: one actuator, the right finger coupled to the left by a joint
# equality, three sites (palm centre and fingertips).
USER_HAND = """
<mujoco model="gripper"><compiler angle="radian"/><worldbody>
  <body name="palm_body">
    <geom type="box" size=".03 .03 .01"/>
    <site name="palm_centre" pos="0 0 .01"/>
    <body name="left" pos="-.03 0 .01"><joint name="left_j" axis="0 1 0" range="0 1"/>
      <geom type="capsule" fromto="0 0 0 0 0 .05" size=".008"/><site name="left_tip" pos="0 0 .058"/></body>
    <body name="right" pos=".03 0 .01"><joint name="right_j" axis="0 -1 0" range="0 1"/>
      <geom type="capsule" fromto="0 0 0 0 0 .05" size=".008"/><site name="right_tip" pos="0 0 .058"/></body>
  </body></worldbody>
<equality><joint joint1="right_j" joint2="left_j"/></equality>
<actuator><position joint="left_j" kp="5"/></actuator></mujoco>
"""
