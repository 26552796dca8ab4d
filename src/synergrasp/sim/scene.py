"""MuJoCo scenes of a hand (or arm and hand) and an object, composed with ``mujoco.MjSpec``.

The object frame is the world frame: the object's body sits at the world origin, and the hand's root body is placed
at a grasp pose ``T_object_root`` (position (3,) [m], rotation (3, 3)). The hand's own MJCF file is loaded as it is
(its meshes and defaults resolve relative to that file) and the object's geoms are added to it.

Collision scheme of the built-in models: hand geoms have contype 0 / conaffinity 1 (they never collide with each
other), object geoms contype 1 / conaffinity 1, so hands collide with objects only.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from synergrasp._validation import check_choice, check_int, check_positive
from synergrasp.errors import ModelError, NotFoundError
from synergrasp.objects.base import GraspObject
from synergrasp.objects.mujoco_geometry import GeomRecord
from synergrasp.robots.model import RobotModel, add_sidecar_sites, body_descends_from
from synergrasp.sim.options import (DEFAULT_CONDIM, DEFAULT_DENSITY, DEFAULT_FRICTION, DEFAULT_NOSLIP_ITERATIONS,
                                    DEFAULT_TIMESTEP)
from synergrasp.spatial import matrix_to_quat

OBJECT_BODY = "object"
"""Name of the object's body in every scene."""

OBJECT_RGBA = (0.85, 0.45, 0.25, 1.0)

_GEOM_TYPES = {
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "mesh": mujoco.mjtGeom.mjGEOM_MESH,
}


@dataclass(frozen=True)
class Scene:
    """A compiled scene and how to address its parts.

    Attributes:
        model: the compiled MuJoCo model.
        hand: the robot description the scene was built from.
        qpos_address: (nj,) index into ``qpos`` of each of the hand's joints (``hand.joint_names`` order).
        object_geoms: ids of the object's geoms.
        hand_geoms: ids of the hand's geoms.
    """

    model: mujoco.MjModel
    hand: RobotModel
    qpos_address: np.ndarray
    object_geoms: np.ndarray
    hand_geoms: np.ndarray

    def set_joints(self, data: mujoco.MjData, joints: np.ndarray) -> None:
        """Write the hand's joint values (nj,) [rad] into ``data.qpos``."""
        data.qpos[self.qpos_address] = joints


def hand_spec(hand: RobotModel) -> mujoco.MjSpec:
    """A fresh, editable ``MjSpec`` of the hand's MJCF file, with the sites its sidecar adds, every joint, actuator
    and body named as the hand model names them (MuJoCo's unnamed ones as ``joint3``, ...), and the mount held: the
    joints on the root body or above it (a wrist) and their actuators removed, so the bodies above the root are
    rigid with it at the MJCF's rest pose (qpos0), as the kinematic model has them."""
    if hand.mjcf_path is None:
        raise ModelError(f"{hand.name}: a scene needs a robot loaded from an MJCF file")
    spec = mujoco.MjSpec.from_file(str(hand.mjcf_path))
    for kind, elements in (("body", spec.bodies), ("joint", spec.joints), ("actuator", spec.actuators)):
        for index, element in enumerate(elements):
            if not element.name and not (kind == "body" and index == 0):
                element.name = f"{kind}{index}"
    add_sidecar_sites(spec, hand.sidecar_sites, hand.name)
    for joint in hand.mount_joints:
        for actuator in [a for a in spec.actuators if a.target == joint]:
            spec.delete(actuator)
        for equality in [e for e in spec.equalities if joint in (e.name1, e.name2)]:
            spec.delete(equality)
        spec.delete(spec.joint(joint))
    return spec


def mount_pose(hand: RobotModel, position: np.ndarray | None, rotation: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray]:
    """The pose ``T_world_top`` (position (3,) [m], rotation (3, 3)) of the hand's top body (``hand.mount.top``, a
    child of the world) that puts the root body at ``T_world_root`` = (``position``, ``rotation``); a None keeps
    the root's MJCF position or orientation. The top body is the root itself unless the MJCF starts above the palm."""
    mount = hand.mount
    p = mount.root_position if position is None else np.asarray(position, dtype=np.float64)
    R = mount.root_rotation if rotation is None else np.asarray(rotation, dtype=np.float64)
    if not mount.bodies:
        return p, R
    return p + R @ mount.position[-1], R @ mount.rotation[-1]


def add_object(
    spec: mujoco.MjSpec,
    geoms: tuple[GeomRecord, ...],
    *,
    friction: float = DEFAULT_FRICTION,
    rgba: tuple[float, float, float, float] = OBJECT_RGBA,
    free: bool = False,
    density: float = DEFAULT_DENSITY,
    condim: int = 3,
    priority: int = 0,
) -> mujoco.MjsBody:
    """Add the object as a body named :data:`OBJECT_BODY` at the world origin (a free body if ``free``).

    ``density`` [kg/m^3] gives the object's mass from its geoms when it is free. ``condim`` is MuJoCo's contact
    dimensionality (3: sliding friction, 4: + torsional, 6: + rolling); ``priority`` > 0 makes the object's
    ``friction`` and ``condim`` the ones used in its contacts (MuJoCo otherwise takes the maximum of both geoms').
    """
    body = spec.worldbody.add_body(name=OBJECT_BODY)
    if free:
        body.add_freejoint(name=f"{OBJECT_BODY}_free")
    for index, record in enumerate(geoms):
        kwargs = {}
        if record.type == "mesh":
            mesh_name = f"{OBJECT_BODY}_mesh{index}"
            spec.add_mesh(
                name=mesh_name,
                uservert=np.asarray(record.vertices, dtype=np.float64).ravel().tolist(),
                userface=np.asarray(record.faces, dtype=np.int64).ravel().tolist(),
            )
            kwargs["meshname"] = mesh_name
        body.add_geom(
            name=f"{OBJECT_BODY}_geom{index}",
            type=_GEOM_TYPES[record.type],
            size=list(record.size),
            pos=list(record.pos),
            quat=list(record.quat),
            friction=[friction, 0.005, 0.0001],
            rgba=list(rgba),
            contype=1,
            conaffinity=1,
            density=density,
            condim=condim,
            priority=priority,
            **kwargs,
        )
    return body


STUDIO_SHADOW_SIZE = 2048
"""[px] shadow map size of render scenes (MuJoCo's default 4096 costs 0.19 s per 320 x 240 image with a software
GL, this 0.12 s, for shadows that look the same at figure sizes)."""


def _add_studio(spec: mujoco.MjSpec) -> None:
    """A light-grey gradient background and two lights, for renders."""
    spec.visual.quality.shadowsize = STUDIO_SHADOW_SIZE
    spec.add_texture(
        name="synergrasp_sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[1.0, 1.0, 1.0],
        rgb2=[0.78, 0.82, 0.88],
        width=256,
        height=256,
    )
    spec.worldbody.add_light(name="key", pos=[0.6, -0.6, 1.2], dir=[-0.5, 0.5, -1.0], diffuse=[0.7, 0.7, 0.7])
    spec.worldbody.add_light(name="fill", pos=[-0.8, 0.4, 0.6], dir=[0.8, -0.4, -0.6], diffuse=[0.35, 0.35, 0.35])


def build_scene(
    hand: RobotModel,
    obj: GraspObject | None = None,
    *,
    base_position: np.ndarray | None = None,
    base_rotation: np.ndarray | None = None,
    studio: bool = False,
) -> Scene:
    """Compile a static scene: the hand's root body fixed at ``T_object_root`` and the object at the origin.

    Args:
        hand: the hand (its MJCF file is loaded anew).
        obj: the object, or None for the hand alone.
        base_position: (3,) [m] root body origin in the object frame (default: the origin).
        base_rotation: (3, 3) root body orientation in the object frame (default: identity).
        studio: add a background and lights for rendering.
    """
    spec = hand_spec(hand)
    if base_position is not None or base_rotation is not None:
        position, rotation = mount_pose(hand, base_position, base_rotation)
        spec.body(hand.mount.top).pos = position
        spec.body(hand.mount.top).quat = matrix_to_quat(rotation)
    if obj is not None:
        add_object(spec, obj.mujoco_geoms())
    if studio:
        _add_studio(spec)
    try:
        model = spec.compile()
    except ValueError as error:
        raise ModelError(f"scene of {hand.name} does not compile: {' '.join(str(error).split())}") from None
    return _scene(model, hand)


def _scene(model: mujoco.MjModel, hand: RobotModel) -> Scene:
    joint_ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name) for name in hand.joint_names]
    object_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
    geom_body = model.geom_bodyid
    object_geoms = np.flatnonzero(geom_body == object_body) if object_body >= 0 else np.zeros(0, dtype=np.int64)
    top = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, hand.mount.top)
    hand_bodies = {b for b in range(model.nbody) if body_descends_from(model, b, top)}
    hand_geoms = np.array([g for g in range(model.ngeom) if int(geom_body[g]) in hand_bodies], dtype=np.int64)
    return Scene(
        model=model,
        hand=hand,
        qpos_address=np.array([model.jnt_qposadr[j] for j in joint_ids], dtype=np.int64),
        object_geoms=object_geoms,
        hand_geoms=hand_geoms,
    )



# --- physics scenes ---------------------------------------------------------------------------------------------

MOCAP_BODY = "hand_mocap"
"""Name of the mocap body that holds the hand's root body through a weld in a physics scene."""

BASE_WELD = "hand_base_weld"
"""Name of the 6-D weld equality between :data:`MOCAP_BODY` and the hand's root body."""

OBJECT_HOLD = "object_hold"
"""Name of the 6-D weld equality between the world and a free object, inactive unless an execution holds the object
at its start pose (a support, as the table under a real object) while the hand approaches and closes."""

JOINT_LOCK_PREFIX = "lock_"
"""Prefix of the inactive joint equalities (joint = constant) that lock each hand joint in a physics scene."""


@dataclass(frozen=True)
class TorqueSwitch:
    """One finger's clutch in a physics scene: a coupling equality that can be released.

    Attributes:
        coupling: id of the joint equality (distal = c1 x proximal) the clutch releases.
        proximal_dof: dof address of the proximal (leader) joint.
        proximal_body: id of the proximal link (the body of the proximal joint).
        proximal_actuator: id of the servo driving the proximal joint.
        distal_actuator: id of the motor (torque [N m]) added on the distal (follower) joint; its ctrl is 0 while
            the clutch is engaged, and the proximal servo's torque limit once it has released.
    """

    coupling: int
    proximal_dof: int
    proximal_body: int
    proximal_actuator: int
    distal_actuator: int


@dataclass(frozen=True)
class PhysicsScene:
    """A compiled physics scene: the hand's root body on a free joint, welded to a mocap body; a free object.

    World frame = the object frame at the start of every run (the object's body starts at the origin).

    Attributes:
        model: the compiled MuJoCo model (zero gravity; tests set ``model.opt.gravity``).
        hand: the robot description.
        qpos_address: (nj,) ``qpos`` index of each hand joint (``hand.joint_names`` order).
        dof_address: (nj,) ``qvel`` index of each hand joint.
        actuators: (na,) id of the actuator driving each actuated coordinate (``hand.actuated_names`` order, which
            need not be the MJCF's actuator order); :meth:`set_servo_targets` sets them.
        servo_gain, servo_bias: (na,) each of those actuators' length as ``gain x coordinate + bias`` (1 and 0 for
            a joint servo; 2 and 0 for a tendon of two joints that the kinematic model splits evenly).
        root_body: id of the hand's root body.
        root_qpos: ``qpos`` index of the free joint of the hand's top body (the root body, or the body of the MJCF
            the root hangs from; 7 numbers: position [m], quaternion).
        mocap: mocap index (row of ``data.mocap_pos``) of :data:`MOCAP_BODY`.
        weld: id of the :data:`BASE_WELD` equality.
        hold: id of the :data:`OBJECT_HOLD` equality (inactive at reset), or -1 for a fixed object.
        locks: (nj,) id of each hand joint's lock equality (``joint = eq_data[lock, 0]``, inactive at reset).
        object_body: id of the object's body.
        object_qpos: ``qpos`` index of the object's free joint.
        object_dof: ``qvel`` index of the object's free joint (6 numbers).
        object_geoms: ids of the object's geoms.
        hand_geoms: ids of the hand's geoms.
        switches: the hand's clutches (empty for hands without a TorqueSwitch).
        object_mass: the object's mass [kg].
        friction: the object's Coulomb friction coefficient, used in every hand-object contact.
    """

    model: mujoco.MjModel
    hand: RobotModel
    qpos_address: np.ndarray
    dof_address: np.ndarray
    actuators: np.ndarray
    servo_gain: np.ndarray
    servo_bias: np.ndarray
    root_body: int
    root_qpos: int
    mocap: int
    weld: int
    hold: int
    locks: np.ndarray
    object_body: int
    object_qpos: int
    object_dof: int
    object_geoms: np.ndarray
    hand_geoms: np.ndarray
    switches: tuple[TorqueSwitch, ...]
    object_mass: float
    friction: float

    def set_joints(self, data: mujoco.MjData, joints: np.ndarray) -> None:
        """Write the hand's joint values (nj,) [rad] into ``data.qpos``."""
        data.qpos[self.qpos_address] = joints

    def set_base(self, data: mujoco.MjData, position: np.ndarray, rotation: np.ndarray) -> None:
        """Put the hand's root body and its mocap target at ``T_world_root``: position (3,) [m], rotation (3, 3)."""
        data.mocap_pos[self.mocap] = position
        data.mocap_quat[self.mocap] = matrix_to_quat(rotation)
        top_position, top_rotation = mount_pose(self.hand, position, rotation)
        data.qpos[self.root_qpos:self.root_qpos + 3] = top_position
        data.qpos[self.root_qpos + 3:self.root_qpos + 7] = matrix_to_quat(top_rotation)

    def set_servo_targets(self, data: mujoco.MjData, actuated: np.ndarray) -> None:
        """Set the servo of each actuated coordinate to hold it at ``actuated`` (na,) [rad or m]."""
        data.ctrl[self.actuators] = self.servo_gain * actuated + self.servo_bias

    def saturating_error(self, direction: np.ndarray) -> np.ndarray:
        """(na,) [rad or m] how far past a coordinate, in ``direction`` (na,) (+1 / -1 / 0), its servo's target must
        be for the servo to push with its whole force limit: the MJCF ``forcerange`` bound on that side over the
        servo's stiffness per unit of the coordinate (kp x its length per unit); 0 for a servo without a force limit
        or that is not a position servo."""
        m, a = self.model, self.actuators
        stiffness = -m.actuator_biasprm[a, 1] * np.abs(self.servo_gain)  # [N m / rad] or [N / m]
        position_servo = (m.actuator_biastype[a] == int(mujoco.mjtBias.mjBIAS_AFFINE)) & (stiffness > 0)
        limit = np.where(direction > 0, m.actuator_forcerange[a, 1], -m.actuator_forcerange[a, 0])
        usable = position_servo & (m.actuator_forcelimited[a] != 0) & (limit > 0) & (direction != 0)
        return np.divide(limit, stiffness, out=np.zeros(len(a)), where=usable)

    def lock_joints(self, data: mujoco.MjData) -> None:
        """Hold every hand joint at its current value (activate the lock equalities; they act from the next step)."""
        self.model.eq_data[self.locks, 0] = data.qpos[self.qpos_address]
        self.model.eq_data[self.locks, 1:5] = 0.0
        data.eq_active[self.locks] = 1

    def object_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """The object's ``T_world_object``: position (3,) [m] and rotation (3, 3) (kinematics must be current)."""
        return data.xpos[self.object_body].copy(), data.xmat[self.object_body].reshape(3, 3).copy()

    def root_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """The hand root body's ``T_world_root``: position (3,) [m] and rotation (3, 3)."""
        return data.xpos[self.root_body].copy(), data.xmat[self.root_body].reshape(3, 3).copy()


def _torque_switch_sources(hand: RobotModel, couplings: tuple[str, ...]) -> list[tuple[str, str, str, float]]:
    """Per coupling name: (coupling, distal joint, proximal actuator, proximal torque limit [N m])."""
    m = hand.mj_model
    sources = []
    for name in couplings:
        eq = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_EQUALITY, name)
        if eq < 0 or m.eq_type[eq] != mujoco.mjtEq.mjEQ_JOINT:
            names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_EQUALITY, i) for i in range(m.neq)
                     if m.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT]
            raise NotFoundError("joint coupling", name, names)
        distal, proximal = int(m.eq_obj1id[eq]), int(m.eq_obj2id[eq])
        drivers = [a for a in range(m.nu) if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
                   and m.actuator_trnid[a, 0] == proximal]
        if not drivers:
            raise ModelError(f"{hand.name}: coupling {name!r} has no actuator on its proximal joint")
        limit = float(np.max(np.abs(m.actuator_forcerange[drivers[0]]))) if m.actuator_forcelimited[drivers[0]] \
            else float("inf")
        if not np.isfinite(limit) or limit <= 0:
            raise ModelError(f"{hand.name}: the actuator of coupling {name!r} needs a force limit (forcerange)")
        sources.append((name, mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, distal),
                        mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, drivers[0]), limit))
    return sources


def contacts_between(data: mujoco.MjData, geoms_a: np.ndarray, geoms_b: np.ndarray) -> np.ndarray:
    """(ncon,) bool: which active contacts of ``data`` join a geom of ``geoms_a`` to one of ``geoms_b`` (ids)."""
    g1, g2 = data.contact.geom1[:data.ncon], data.contact.geom2[:data.ncon]
    a, b = np.asarray(geoms_a, dtype=int).ravel(), np.asarray(geoms_b, dtype=int).ravel()
    size = 1 + max(g1.max(initial=0), g2.max(initial=0), a.max(initial=0), b.max(initial=0))
    in_a, in_b = np.zeros(size, bool), np.zeros(size, bool)  # membership by lookup (np.isin sorts: 8x slower here)
    in_a[a], in_b[b] = True, True
    return (in_a[g1] & in_b[g2]) | (in_a[g2] & in_b[g1])


def set_grasp_physics(spec: mujoco.MjSpec, *, timestep: float, gravity: float) -> None:
    """The solver options every grasping scene uses: time step [s], gravity along -z [m/s^2], elliptic friction
    cones with ``impratio`` 10 (no creep inside the cone) and implicit-fast integration (stiff servos)."""
    spec.option.timestep = timestep
    spec.option.gravity = [0.0, 0.0, -gravity]
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 10.0
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def physics_scene(
    hand: RobotModel,
    obj: GraspObject,
    *,
    friction: float = DEFAULT_FRICTION,
    density: float = DEFAULT_DENSITY,
    mass: float | None = None,
    condim: int = DEFAULT_CONDIM,
    timestep: float = DEFAULT_TIMESTEP,
    noslip_iterations: int = DEFAULT_NOSLIP_ITERATIONS,
    fixed_object: bool = False,
    floor: float | None = None,
    torque_switch: tuple[str, ...] | None = None,
    studio: bool = False,
) -> PhysicsScene:
    """Compile a scene for grasp execution: the hand on a mocap weld, the object a free body.

    * The hand's root body gets a free joint and is held by a 6-D weld (:data:`BASE_WELD`) to a mocap body
      (:data:`MOCAP_BODY`), as stiff as the time step allows (solref time constant 2 x ``timestep``; MuJoCo's
      default 0.02 s lets a blocked finger tilt the base by degrees); every hand body has gravity compensation,
      so the weld only carries contact forces.
    * The object (its primitives or convex pieces, so non-convex objects collide correctly) is a free body with
      ``density`` [kg/m^3] or a total ``mass`` [kg]; its geoms have priority, so every hand-object contact uses the
      object's ``friction`` and ``condim``.
    * Gravity is zero; a test sets ``model.opt.gravity``. Elliptic friction cones, ``impratio`` 10 and the
      implicit-fast integrator (stable, little slip for grasps).
    * For each coupling named in ``torque_switch`` (default: the hand's sidecar ``clutch_couplings``) a
      motor actuator is added on the coupling's distal joint, limited to the proximal actuator's torque limit; it
      stays idle (ctrl 0) until the clutch releases (see :mod:`synergrasp.sim.execute`).

    Args:
        hand: the hand (its MJCF file is loaded anew).
        obj: the object; its frame is the world frame.
        friction: the object's Coulomb friction coefficient (default :data:`DEFAULT_FRICTION`).
        density: the object's density [kg/m^3], unless ``mass`` is given.
        mass: the object's total mass [kg] (overrides ``density``).
        condim: contact dimensionality of the object's contacts: 1, 3, 4 or 6.
        timestep: simulation step [s]; the object's contacts have the stiffest time constant it allows
            (solref 2 x ``timestep``, MuJoCo's default 0.02 s lets a loaded object sink and roll in the fingers).
        noslip_iterations: iterations of MuJoCo's no-slip solver (:data:`DEFAULT_NOSLIP_ITERATIONS`; 0: off).
        fixed_object: the object is a static body (an obstacle) instead of a free one.
        floor: height [m] of a floor plane (normal +z) in the world frame; None for no floor.
        torque_switch: names of the coupling equalities with a clutch; () for none.
        studio: add a background and lights for rendering.
    """
    check_positive("friction", friction)
    check_positive("density", density)
    check_positive("timestep", timestep)
    noslip_iterations = check_int("noslip_iterations", noslip_iterations, minimum=0)
    if mass is not None:
        check_positive("mass", mass)
    check_choice("condim", condim, (1, 3, 4, 6))
    if torque_switch is None:
        torque_switch = hand.clutch_couplings
    switch_sources = _torque_switch_sources(hand, tuple(torque_switch))

    def compile_with(object_density: float) -> mujoco.MjModel:
        spec = hand_spec(hand)
        set_grasp_physics(spec, timestep=timestep, gravity=0.0)
        spec.option.noslip_iterations = noslip_iterations
        top = spec.body(hand.mount.top)
        top.add_freejoint(name=f"{top.name}_free")
        for body in (top, *top.find_all(mujoco.mjtObj.mjOBJ_BODY)):
            body.gravcomp = 1.0
        spec.worldbody.add_body(name=MOCAP_BODY, mocap=True)
        spec.add_equality(type=mujoco.mjtEq.mjEQ_WELD, name=BASE_WELD, name1=MOCAP_BODY, name2=hand.root_body,
                          objtype=mujoco.mjtObj.mjOBJ_BODY, solref=[2 * timestep, 1.0])
        for joint in hand.joint_names:
            spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name=f"{JOINT_LOCK_PREFIX}{joint}", name1=joint,
                              objtype=mujoco.mjtObj.mjOBJ_JOINT, active=False, solref=[2 * timestep, 1.0])
        for coupling, distal, _, limit in switch_sources:
            spec.add_actuator(name=f"{coupling}_switch", target=distal, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                              ctrllimited=True, ctrlrange=[-limit, limit])
        body = add_object(spec, obj.mujoco_geoms(), friction=friction, free=not fixed_object,
                          density=object_density, condim=condim, priority=1)
        for geom in body.geoms:
            geom.solref = [2 * timestep, 1.0]
        if not fixed_object:
            spec.add_equality(type=mujoco.mjtEq.mjEQ_WELD, name=OBJECT_HOLD, name1=OBJECT_BODY,
                              objtype=mujoco.mjtObj.mjOBJ_BODY, active=False, solref=[2 * timestep, 1.0])
        if floor is not None:
            spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                                    pos=[0, 0, floor], contype=1, conaffinity=1, rgba=[0.8, 0.8, 0.8, 1])
        if studio:
            _add_studio(spec)
        try:
            return spec.compile()
        except ValueError as error:
            raise ModelError(f"physics scene of {hand.name} does not compile: {' '.join(str(error).split())}") from None

    model = compile_with(density)
    object_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
    if mass is not None and not fixed_object:
        model = compile_with(density * mass / float(model.body_mass[object_body]))
    return _physics_scene(model, hand, switch_sources, friction)


def _coordinate_actuators(model: mujoco.MjModel, hand: RobotModel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per actuated coordinate of ``hand``: the id in ``model`` of the first actuator driving it, and the gain and
    bias of that actuator's length in it, (na,) each (:meth:`RobotModel.actuator_controls`)."""
    first: dict[int, int] = {}
    for index, k in enumerate(hand.actuator_coordinates):
        first.setdefault(int(k), index)
    missing = [hand.actuated_names[k] for k in range(hand.na) if k not in first]
    if missing:
        raise ModelError(f"{hand.name}: actuated joints {missing} have no actuator (a physics scene needs one)")
    index = np.array([first[k] for k in range(hand.na)], dtype=np.int64)
    ids = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, hand.actuator_names[i]) for i in index],
                   dtype=np.int64)
    return ids, hand.actuator_gain[index], hand.actuator_bias[index]


def _physics_scene(model: mujoco.MjModel, hand: RobotModel, switch_sources: list[tuple[str, str, str, float]],
                   friction: float) -> PhysicsScene:
    static = _scene(model, hand)
    ids = lambda kind, name: mujoco.mj_name2id(model, kind, name)  # noqa: E731
    joint_ids = [ids(mujoco.mjtObj.mjOBJ_JOINT, name) for name in hand.joint_names]
    root_body = ids(mujoco.mjtObj.mjOBJ_BODY, hand.root_body)
    object_body = ids(mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
    root_joint = int(model.body_jntadr[ids(mujoco.mjtObj.mjOBJ_BODY, hand.mount.top)])
    actuators, gain, bias = _coordinate_actuators(model, hand)
    object_joint = int(model.body_jntadr[object_body])
    weld = ids(mujoco.mjtObj.mjOBJ_EQUALITY, BASE_WELD)
    model.eq_data[weld, :10] = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0]  # anchor and relpose: root pose = mocap pose
    hold = ids(mujoco.mjtObj.mjOBJ_EQUALITY, OBJECT_HOLD)
    if hold >= 0:
        model.eq_data[hold, :10] = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0]  # the object at the world origin
    switches = tuple(
        TorqueSwitch(
            coupling=ids(mujoco.mjtObj.mjOBJ_EQUALITY, coupling),
            proximal_dof=int(model.jnt_dofadr[model.eq_obj2id[ids(mujoco.mjtObj.mjOBJ_EQUALITY, coupling)]]),
            proximal_body=int(model.jnt_bodyid[model.eq_obj2id[ids(mujoco.mjtObj.mjOBJ_EQUALITY, coupling)]]),
            proximal_actuator=ids(mujoco.mjtObj.mjOBJ_ACTUATOR, proximal_actuator),
            distal_actuator=ids(mujoco.mjtObj.mjOBJ_ACTUATOR, f"{coupling}_switch"),
        )
        for coupling, _, proximal_actuator, _ in switch_sources
    )
    return PhysicsScene(
        model=model,
        hand=hand,
        qpos_address=static.qpos_address,
        dof_address=np.array([model.jnt_dofadr[j] for j in joint_ids], dtype=np.int64),
        actuators=actuators,
        servo_gain=gain,
        servo_bias=bias,
        root_body=root_body,
        root_qpos=int(model.jnt_qposadr[root_joint]),
        mocap=int(model.body_mocapid[ids(mujoco.mjtObj.mjOBJ_BODY, MOCAP_BODY)]),
        weld=weld,
        hold=hold,
        locks=np.array([ids(mujoco.mjtObj.mjOBJ_EQUALITY, f"{JOINT_LOCK_PREFIX}{name}") for name in hand.joint_names],
                       dtype=np.int64),
        object_body=object_body,
        object_qpos=int(model.jnt_qposadr[object_joint]) if object_joint >= 0 else -1,
        object_dof=int(model.jnt_dofadr[object_joint]) if object_joint >= 0 else -1,
        object_geoms=static.object_geoms,
        hand_geoms=static.hand_geoms,
        switches=switches,
        object_mass=float(model.body_mass[object_body]),
        friction=friction,
    )
