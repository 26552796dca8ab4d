"""Grasp execution in a :class:`~synergrasp.sim.scene.PhysicsScene`: approach, force-limited closing, TorqueSwitch.

One execution, from ``mj_resetData``:

1. **Pre-grasp.** The hand's base is put at the grasp pose ``T_object_root`` backed off by ``retreat`` along the
   approach axis (the palm site's approach axis of the hand's sidecar), with every closing actuator opened by
   ``opening`` from the grasp's value against its closing direction (clipped to its range;
   :func:`~synergrasp.robots.hand_closing.closing_directions`). Posture actuators (the Barrett spread, the SVH
   thumb opposition and finger spread: the sidecar's ``posture_actuators``) and the coordinates that hardly move
   the fingertips keep the grasp's value throughout.
2. **Approach.** The mocap target moves in a straight line to the grasp pose in ``approach_time``; the weld drags
   the base along. With ``hold_object`` (default) the object is held at its start pose, as by the support a real
   object rests on, until the fingers rest at the grasp; without, it is free and the first link to touch it pushes
   it away.
3. **Close.** Each closing actuator's servo target moves at constant speed (over ``ramp_fraction`` of
   ``close_time``) from the pre-grasp to ``closing`` past the grasp's value in its closing direction (clipped), so
   a finger that meets the object stalls against it and the servo's force limit (the MJCF ``forcerange``) sets the
   grip; a servo too soft to reach its force limit ``closing`` past the contact (kp x ``closing`` < the limit: the
   Shadow Hand's, kp 1 and 0.5 N m / rad for 1 N m) gets its target as far past as it needs
   (:meth:`~synergrasp.sim.scene.PhysicsScene.saturating_error`). With ``hold_object``, the targets first stop at
   the grasp's own values for ``close_time`` (the fingers come to rest on the held object, each at its contact),
   the object is released, and only then do they move on to
   ``closing`` past them over ``ramp_fraction`` of ``squeeze_time``: the squeeze builds up on a free object, which
   moves slowly to where the fingers balance. (``squeeze_held``: the squeeze builds up on the held object, which
   is released only for the settle; the servos' whole load on it then lets go at once, which throws many objects
   out of the hand: docs/benchmarks.md.)
4. **TorqueSwitch** (hands with clutches, :attr:`PhysicsScene.switches`): the coupling distal = proximal / 3 is a
   joint equality. A finger is *blocked* when its proximal link is in contact, its proximal servo is saturated
   (|force| >= ``switch_effort`` x its limit) and its proximal joint is slower than ``switch_speed``, over
   ``switch_checks`` consecutive checks (``check_interval`` apart). A finger stopped by its distal link alone (a
   fingertip contact) stays coupled, as the BH8's does: the breakaway needs the proximal link blocked, and a distal
   link that curled on past a fingertip contact would lever the object out of the hand. Then its coupling is
   deactivated (``data.eq_active``), the proximal servo keeps pushing toward its target (the real clutch holds the
   proximal link where it stopped, loaded), and the motor added on the distal joint applies the proximal motor's
   torque limit, so the distal link alone keeps closing until it meets the object or its joint limit. That models the
   BH8 breakaway: the proximal link stops, the distal closes.
5. **Settle** for ``settle_time`` with the targets held and the object free. Then, with ``lock`` (default for the
   Barrett's worm-gear drives), every hand joint is held where it is: a load on the object no longer back-drives
   the force-limited servos.

Gravity stays as the scene has it (zero), as in DexGraspNet's closing; tests (:mod:`synergrasp.sim.validate`) turn
it on afterwards.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from synergrasp.robots.hand_closing import closing_directions
from synergrasp.robots.kinematics import site_poses
from synergrasp.robots.model import RobotModel
from synergrasp.sim.options import ExecutionOptions
from synergrasp.sim.scene import PhysicsScene




@dataclass(frozen=True)
class Execution:
    """What one execution did.

    Attributes:
        joints: (nj,) hand joints after settling [rad].
        switched: (nswitch,) bool, which clutches released (:attr:`PhysicsScene.switches` order).
        object_position: (3,) object origin after settling, world (= initial object) frame [m].
        object_rotation: (3, 3) object orientation after settling, world frame.
    """

    joints: np.ndarray
    switched: np.ndarray
    object_position: np.ndarray
    object_rotation: np.ndarray


def approach_direction(hand: RobotModel, joints: np.ndarray) -> np.ndarray:
    """(..., 3) unit approach axis in the hand root frame: the palm site's approach axis at ``joints`` (..., nj)
    [rad] (one posture (nj,) or a batch (N, nj))."""
    joints = np.asarray(joints, dtype=np.float64)
    if hand.palm_site is None or hand.approach_axis is None:
        return np.broadcast_to(np.array([0.0, 0.0, 1.0]), (*joints.shape[:-1], 3)).copy()
    rotation = site_poses(hand, joints, [hand.palm_site]).rotation[..., 0, :, :]
    axis = rotation @ np.asarray(hand.approach_axis, dtype=np.float64)
    return axis / np.linalg.norm(axis, axis=-1, keepdims=True)


def _run(scene: PhysicsScene, data: mujoco.MjData, duration: float, interval: float,
         between: Callable[[float], None] | None = None) -> None:
    """Step for ``duration`` [s] in chunks of ``interval`` [s], calling ``between(fraction_done)`` before each."""
    steps_per_chunk = max(1, int(round(interval / scene.model.opt.timestep)))
    chunks = int(np.ceil(duration / (steps_per_chunk * scene.model.opt.timestep) - 1e-9))
    for chunk in range(chunks):
        if between is not None:
            between((chunk + 1) / chunks)
        mujoco.mj_step(scene.model, data, nstep=steps_per_chunk)


def execute_grasp(
    scene: PhysicsScene,
    data: mujoco.MjData,
    position: np.ndarray,
    rotation: np.ndarray,
    joints: np.ndarray,
    options: ExecutionOptions | None = None,
    *,
    close: bool = True,
) -> Execution:
    """Execute one grasp from a reset state; leave ``data`` in the closed, settled state.

    Args:
        scene: the physics scene (the object starts at the world origin).
        data: its data; reset here.
        position: (3,) grasp ``p_object_root`` [m].
        rotation: (3, 3) grasp ``R_object_root``.
        joints: (nj,) grasp joints [rad].
        options: timing and amounts (default :class:`ExecutionOptions`()).
        close: close the fingers; False keeps them at the pre-grasp opening (a reference that should fail).
    """
    options = options or ExecutionOptions()
    model, hand = scene.model, scene.hand
    position = np.asarray(position, dtype=np.float64)
    rotation = np.asarray(rotation, dtype=np.float64)
    joints = np.asarray(joints, dtype=np.float64)
    mujoco.mj_resetData(model, data)

    direction = closing_directions(hand)
    actuated = hand.actuated_from_joints(joints)
    opened = hand.clip_actuated(actuated - options.opening * direction)
    squeeze = np.maximum(options.closing, scene.saturating_error(direction))
    target = hand.clip_actuated(actuated + squeeze * direction)
    approach = rotation @ approach_direction(hand, joints)
    start = position - options.retreat * approach

    scene.set_joints(data, hand.joints_from_actuated(opened))
    scene.set_base(data, start, rotation)
    held = options.hold_object and scene.hold >= 0
    if held:
        data.eq_active[scene.hold] = 1
    scene.set_servo_targets(data, opened)
    mujoco.mj_forward(model, data)

    def move(fraction: float) -> None:
        data.mocap_pos[scene.mocap] = start + fraction * (position - start)

    _run(scene, data, options.approach_time, options.check_interval, move)
    data.mocap_pos[scene.mocap] = position

    switched = np.zeros(len(scene.switches), dtype=bool)
    blocked_checks = np.zeros(len(scene.switches), dtype=np.int64)
    limits = np.array([model.actuator_ctrlrange[s.distal_actuator, 1] for s in scene.switches])

    def close_to(begin: np.ndarray, end: np.ndarray, duration: float) -> None:
        """Ramp the servo targets from ``begin`` to ``end`` over ``ramp_fraction`` of ``duration`` [s], then hold
        them; every check, release the clutches of the fingers that are blocked."""

        def clutch(fraction: float) -> None:
            ramp = min(1.0, fraction / options.ramp_fraction)
            scene.set_servo_targets(data, begin + ramp * (end - begin))
            touching = set(model.geom_bodyid[data.contact.geom[:data.ncon]].ravel().tolist())
            for k, switch in enumerate(scene.switches):
                if switched[k]:
                    continue
                saturated = abs(data.actuator_force[switch.proximal_actuator]) >= options.switch_effort * limits[k]
                slow = abs(data.qvel[switch.proximal_dof]) < options.switch_speed
                blocked = saturated and slow and switch.proximal_body in touching
                blocked_checks[k] = blocked_checks[k] + 1 if blocked else 0
                if blocked_checks[k] >= options.switch_checks:
                    switched[k] = True
                    data.eq_active[switch.coupling] = 0
                    data.ctrl[switch.distal_actuator] = limits[k]

        _run(scene, data, duration, options.check_interval, clutch)

    if close and held and not options.squeeze_held:
        grasp = hand.clip_actuated(actuated)
        close_to(opened, grasp, options.close_time)  # held: the fingers come to rest on it at the grasp
        data.eq_active[scene.hold] = 0
        close_to(grasp, target, options.squeeze_time)  # free: the squeeze moves it to where the fingers balance
    elif close:
        close_to(opened, target, options.close_time)
    if held:
        data.eq_active[scene.hold] = 0
    _run(scene, data, options.settle_time, options.check_interval)
    if options.lock if options.lock is not None else not hand.backdrivable:
        scene.lock_joints(data)
    object_position, object_rotation = scene.object_pose(data)
    return Execution(
        joints=data.qpos[scene.qpos_address].copy(),
        switched=switched,
        object_position=object_position,
        object_rotation=object_rotation,
    )
