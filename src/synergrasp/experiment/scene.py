"""The table scene of paper 1's experiment: the LWR 4+ with the SVH (``kuka_lwr4_svh``) on a table, a free object
standing on the table in front of it.

World frame = the arm's base frame (z up, the table top at z = 0 where the base stands). Physics as in
:mod:`synergrasp.sim.scene`: the object's geoms have priority (their friction and condim in every contact),
the solver options of :func:`synergrasp.sim.scene.set_grasp_physics`; here with gravity on. The robot's bodies are
gravity-compensated (``gravcomp``): the LWR's own controller compensates its links and, configured with the SVH as
tool load, the hand. Each arm joint gets, beside its position servo, a torque feed-forward channel (a motor actuator,
as the LWR's joint-impedance interface takes one) that the reach controller uses to cancel the servo's damping and
the inertia along the reference; hand joints keep their position servos (the driver's channels). A floor plane
lies :data:`FLOOR_HEIGHT` below the table top.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from synergrasp._validation import as_batch, check_positive
from synergrasp.errors import ModelError
from synergrasp.objects.base import GraspObject
from synergrasp.robots.model import RobotModel, body_descends_from
from synergrasp.sim.scene import (DEFAULT_CONDIM, DEFAULT_DENSITY, DEFAULT_FRICTION, DEFAULT_TIMESTEP, OBJECT_BODY,
                                  add_object, contacts_between, hand_spec, set_grasp_physics)
from synergrasp.spatial import matrix_to_quat

OBJECT_RGBA = (0.2, 0.45, 0.85, 1.0)
"""The object's colour in the table scene: blue, apart from the orange arm and the brown table in renders."""
TABLE_GEOM = "table"
TABLE_EXTENT = ((0.2, 1.0), (-0.6, 0.6), 0.05)
"""Table top in the world: x range, y range [m] and thickness [m]; its top is z = 0 (the arm's base stands beside
it at the origin)."""
FLOOR_HEIGHT = -0.75
"""[m] the floor below the table (an object knocked off the table lands there)."""
FEEDFORWARD_SUFFIX = "_feedforward"
GRAVITY = 9.81


@dataclass(frozen=True)
class TableScene:
    """The compiled table scene and how to address its parts (ids and addresses in ``model``).

    Attributes:
        model: the compiled MuJoCo model.
        robot: the robot description (an arm_hand model such as ``kuka_lwr4_svh``).
        arm_joints: (na,) the arm's joints: those that move the palm site (:meth:`RobotModel.chain_joints`).
        arm_qpos, arm_dof: (na,) qpos / qvel address of each arm joint.
        arm_servos: (na,) position servo of each arm joint; arm_feedforward: (na,) its torque feed-forward motor.
        hand_servos: (nu,) the hand's servos (the actuators of the other joints) in the order of ``motor_names``.
        motor_names: (nu,) their names without the robot's ``hand_prefix`` (the hand model's own names).
        posture_motors: those of them the robot's sidecar names posture actuators (held, not closed).
        hand_qpos: (nj_hand,) qpos address of each hand joint (the joints after the arm's, in joint order).
        palm_site: id of the palm site.
        object_body, object_qpos, object_dof: the free object's body, and its free joint's qpos / qvel address.
        object_geoms, robot_geoms: geom ids; table_geom: the table's geom id.
        object_position, object_rotation: (3,) [m], (3, 3): ``T_world_object`` at rest on the table.
    """

    model: mujoco.MjModel
    robot: RobotModel
    arm_joints: tuple[str, ...]
    arm_qpos: np.ndarray
    arm_dof: np.ndarray
    arm_servos: np.ndarray
    arm_feedforward: np.ndarray
    hand_servos: np.ndarray
    motor_names: tuple[str, ...]
    posture_motors: tuple[str, ...]
    hand_qpos: np.ndarray
    palm_site: int
    object_body: int
    object_qpos: int
    object_dof: int
    object_geoms: np.ndarray
    robot_geoms: np.ndarray
    table_geom: int
    object_position: np.ndarray
    object_rotation: np.ndarray

    def object_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """The object's current ``T_world_object``: position (3,) [m], rotation (3, 3)."""
        return data.xpos[self.object_body].copy(), data.xmat[self.object_body].reshape(3, 3).copy()

    def palm_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """The palm site's current ``T_world_palm``: position (3,) [m], rotation (3, 3)."""
        return data.site_xpos[self.palm_site].copy(), data.site_xmat[self.palm_site].reshape(3, 3).copy()

    def touching(self, data: mujoco.MjData, geoms_a: np.ndarray, geoms_b: np.ndarray) -> bool:
        """Whether any active contact joins a geom of ``geoms_a`` to one of ``geoms_b``."""
        return bool(np.any(contacts_between(data, geoms_a, geoms_b)))

    def contact_force(self, data: mujoco.MjData, geoms_a: np.ndarray, geoms_b: np.ndarray) -> float:
        """Sum [N] of the normal forces of the active contacts joining a geom of ``geoms_a`` to one of ``geoms_b``."""
        wrench = np.zeros(6)
        total = 0.0
        for i in np.flatnonzero(contacts_between(data, geoms_a, geoms_b)):
            mujoco.mj_contactForce(self.model, data, int(i), wrench)
            total += abs(wrench[0])
        return total


def rest_height(obj: GraspObject) -> float:
    """Height [m] of the object's frame origin above a table it stands on upright (object z up)."""
    return float(-obj.aabb.lower[2])


def table_scene(
    robot: RobotModel,
    obj: GraspObject,
    object_xy: object,
    object_yaw: float = 0.0,
    *,
    friction: float = DEFAULT_FRICTION,
    density: float = DEFAULT_DENSITY,
    condim: int = DEFAULT_CONDIM,
    timestep: float = DEFAULT_TIMESTEP,
) -> TableScene:
    """Compile the table scene with ``obj`` standing upright at ``object_xy`` (2,) [m] turned by ``object_yaw`` [rad].

    Args:
        robot: an arm_hand model (``kuka_lwr4_svh``): its arm joints move the palm site, each has a position servo,
            and the hand's actuators carry the sidecar's ``hand_prefix`` before the hand model's names.
        obj: the object (its frame: z up, the origin at ``rest_height`` above the table).
        object_xy: the object's origin on the table, world x, y [m].
        object_yaw: its rotation about the world z axis [rad].
        friction, density, condim, timestep: physics as in :func:`synergrasp.sim.scene.physics_scene`.
    """
    xy, _ = as_batch("object_xy", object_xy, (2,))
    check_positive("timestep", timestep)
    spec = hand_spec(robot)
    set_grasp_physics(spec, timestep=timestep, gravity=GRAVITY)
    root = spec.body(robot.root_body)
    for body in (root, *root.find_all(mujoco.mjtObj.mjOBJ_BODY)):
        body.gravcomp = 1.0
    m = robot.mj_model
    arm_servos = _arm_servos(robot)
    for name, servo in zip(robot.chain_joints(robot.palm_site), arm_servos):
        limit = float(np.max(np.abs(m.actuator_forcerange[servo]))) if m.actuator_forcelimited[servo] else 1e3
        spec.add_actuator(name=f"{name}{FEEDFORWARD_SUFFIX}", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          ctrllimited=True, ctrlrange=[-limit, limit])
    (x0, x1), (y0, y1), thickness = TABLE_EXTENT
    spec.worldbody.add_geom(name=TABLE_GEOM, type=mujoco.mjtGeom.mjGEOM_BOX,
                            size=[(x1 - x0) / 2, (y1 - y0) / 2, thickness / 2],
                            pos=[(x0 + x1) / 2, (y0 + y1) / 2, -thickness / 2], contype=1, conaffinity=1,
                            rgba=[0.62, 0.5, 0.38, 1.0])
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05],
                            pos=[0.0, 0.0, FLOOR_HEIGHT], contype=1, conaffinity=1, rgba=[0.8, 0.8, 0.8, 1.0])
    body = add_object(spec, obj.mujoco_geoms(), friction=friction, free=True, density=density, condim=condim,
                      priority=1, rgba=OBJECT_RGBA)
    c, s = np.cos(object_yaw), np.sin(object_yaw)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    position = np.array([xy[0, 0], xy[0, 1], rest_height(obj)])
    body.pos = position
    body.quat = matrix_to_quat(rotation)
    spec.worldbody.add_light(name="key", pos=[0.3, -0.8, 1.5], dir=[0.2, 0.5, -1.0], diffuse=[0.7, 0.7, 0.7])
    spec.worldbody.add_light(name="fill", pos=[-0.5, 0.6, 1.0], dir=[0.5, -0.3, -0.6], diffuse=[0.35, 0.35, 0.35])
    try:
        model = spec.compile()
    except ValueError as error:
        raise ModelError(f"table scene of {robot.name} does not compile: {' '.join(str(error).split())}") from None
    return _table_scene(model, robot, position, rotation, arm_servos)


def _arm_servos(robot: RobotModel) -> list[int]:
    """The actuator id of each arm joint's servo (the actuator whose transmission is that joint), arm joint order."""
    m = robot.mj_model
    driven = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.actuator_trnid[a, 0])): a for a in range(m.nu)
              if int(m.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT)}
    servos = []
    for name in robot.chain_joints(robot.palm_site):
        if name not in driven:
            raise ModelError(f"{robot.name}: arm joint {name!r} has no joint actuator")
        servos.append(driven[name])
    return servos


def _table_scene(model: mujoco.MjModel, robot: RobotModel, position: np.ndarray, rotation: np.ndarray,
                 arm_servos: list[int]) -> TableScene:
    ids = lambda kind, name: mujoco.mj_name2id(model, kind, name)  # noqa: E731
    joint = lambda name: ids(mujoco.mjtObj.mjOBJ_JOINT, name)  # noqa: E731
    arm_joints = robot.chain_joints(robot.palm_site)
    hand_servos = [a for a in range(len(robot.actuator_names)) if a not in arm_servos]  # the robot's actuators keep
    hand_actuators = [robot.actuator_names[a] for a in hand_servos]  # their ids in the scene, which appends its own
    motor_names = tuple(n.removeprefix(robot.hand_prefix) for n in hand_actuators)
    object_body = ids(mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
    object_joint = int(model.body_jntadr[object_body])
    root = ids(mujoco.mjtObj.mjOBJ_BODY, robot.root_body)
    robot_bodies = [b for b in range(model.nbody) if body_descends_from(model, b, root)]
    return TableScene(
        model=model,
        robot=robot,
        arm_joints=arm_joints,
        arm_qpos=np.array([model.jnt_qposadr[joint(n)] for n in arm_joints]),
        arm_dof=np.array([model.jnt_dofadr[joint(n)] for n in arm_joints]),
        arm_servos=np.array(arm_servos),
        arm_feedforward=np.array([ids(mujoco.mjtObj.mjOBJ_ACTUATOR, n + FEEDFORWARD_SUFFIX) for n in arm_joints]),
        hand_servos=np.array(hand_servos),
        motor_names=motor_names,
        posture_motors=tuple(n.removeprefix(robot.hand_prefix) for n in robot.posture_actuators
                             if n in hand_actuators),
        hand_qpos=np.array([model.jnt_qposadr[joint(n)] for n in robot.joint_names if n not in arm_joints]),
        palm_site=ids(mujoco.mjtObj.mjOBJ_SITE, robot.palm_site),
        object_body=object_body,
        object_qpos=int(model.jnt_qposadr[object_joint]),
        object_dof=int(model.jnt_dofadr[object_joint]),
        object_geoms=np.flatnonzero(model.geom_bodyid == object_body),
        robot_geoms=np.flatnonzero(np.isin(model.geom_bodyid, robot_bodies)),
        table_geom=ids(mujoco.mjtObj.mjOBJ_GEOM, TABLE_GEOM),
        object_position=position,
        object_rotation=rotation,
    )

