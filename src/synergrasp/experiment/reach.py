"""One reach-to-grasp of paper 1, section 4, in MuJoCo: reach, approach, close, lift 10 cm, hold 2 s.

1. The networks predict the grasp of the object (:func:`synergrasp.ensemble.predict_grasp`); the planner
   (:mod:`synergrasp.experiment.planner`) turns it into the palm's reach, approach and lift segments.
2. The arm follows each segment by CLIK (:class:`synergrasp.control.ArmController`); its joint reference goes to the
   LWR's position servos, with a torque feed-forward (servo damping times the reference velocity, plus the joint-space
   inertia times the reference acceleration) so that the servos track without lag. The hand stays open, its
   posture motors (thumb opposition, finger spread) at the planned value; the guarded approach runs on past the
   planned pose (the planner's ``overreach``) until the hand presses on the object or the table with 2 N.
3. On arrival the palm's pose error (position [m], angle [rad]) against the plan is measured.
4. The hand closes, either *with correction*, the synergy-space controller with per-motor effort thresholds
   (:class:`synergrasp.control.SynergyHandController`, the posture motors held), or *without*: its servo targets
   ramp straight to the networks' motor target.
5. The palm lifts by ``lift`` and holds for ``hold_time``. Success: at the end the object has risen by at least
   ``lift - drop_tolerance`` and touches the table no more.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from synergrasp._validation import check_positive
from synergrasp.control.arm import ArmControlSettings, ArmController, JointLimits, SiteKinematics
from synergrasp.control.hand import HandControlSettings, SynergyHandController
from synergrasp.control.trajectory import PoseTrajectory
from synergrasp.ensemble.grasp_networks import GraspNetworks, GraspPrediction, predict_grasp
from synergrasp.errors import InvalidParameterError, NotFoundError
from synergrasp.experiment.planner import PlanSettings, lift_trajectory, plan_grasp
from synergrasp.experiment.scene import TableScene, table_scene
from synergrasp.objects import parse_spec
from synergrasp.robots import load_robot
from synergrasp.robots.model import RobotModel
from synergrasp.spatial import rotation_angle

ROBOT = "kuka_lwr4_svh"
"""The experiment's robot by default: an arm_hand model; the reach starts at its sidecar's ``home`` posture (palm in
front of the base, about 0.4 m up), also the CLIK's null-space rest posture."""
OBJECT_XY = (0.70, 0.0)
"""[m] where the object stands on the table, world (arm base) frame."""


@dataclass(frozen=True)
class ReachOptions:
    """How a reach-to-grasp runs.

    Attributes:
        plan: the planner's distances and speeds (lift height included).
        arm: CLIK gains (its ``dt`` must divide the physics step).
        hand: the synergy-space hand controller's gains; its closing target lies ``overshoot`` (0.3) beyond the
            networks' target (the robot grasps of the database touch the object without pressing: closing to them
            exactly leaves no grip; 0.3 did best of 0.15, 0.3, 0.45 and 0.6 on the demonstrations of seeds 0 and 1:
            17 of 20 grasps, against 15, 16 and 14).
        threshold_fraction: each hand motor's effort threshold as a fraction of its servo's force limit.
        close_time: time given to the closing [s]; without correction the targets ramp over ``ramp_fraction`` of it.
        ramp_fraction: see ``close_time``.
        settle_time: time at rest before the reach [s] (the object settles on the table).
        hold_time: time the lifted object is held [s].
        drop_tolerance: how much less than ``lift`` the object may have risen at the end [m].
        object_xy: (2,) [m] the object's place on the table; object_yaw: its turn about z [rad].
        guarded: the approach stops where the hand first presses on the object or the table with ``guard_force``
            (the LWR senses the contact through its joint torque sensors), instead of pushing on to the planned pose.
        guard_force: [N] total normal force of the hand on the object and the table that stops a guarded approach
            (a finger brushing the object does not).
        posture: the motors that hold the planned grasp's value from the start; None: the robot sidecar's posture
            actuators (the SVH's thumb opposition and finger spread, as in the physics execution of
            :mod:`synergrasp.sim.execute`); the others start open (at their lower limits) and close. An opposed
            thumb stands in front of the object, not inside it.
        preshape: overrides of the start posture: (motor name, fraction of its range from its lower limit) pairs.
    """

    plan: PlanSettings = field(default_factory=PlanSettings)
    arm: ArmControlSettings = field(default_factory=ArmControlSettings)
    hand: HandControlSettings = field(default_factory=lambda: HandControlSettings(overshoot=0.3))
    threshold_fraction: float = 0.5
    close_time: float = 3.0
    ramp_fraction: float = 0.75
    settle_time: float = 0.3
    hold_time: float = 2.0
    drop_tolerance: float = 0.02
    object_xy: tuple[float, float] = OBJECT_XY
    object_yaw: float = 0.0
    guarded: bool = True
    guard_force: float = 2.0
    posture: tuple[str, ...] | None = None
    preshape: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        check_positive("threshold_fraction", self.threshold_fraction)
        for motor, fraction in self.preshape:
            if not 0.0 <= fraction <= 1.0:
                raise InvalidParameterError(f"The 'preshape' fraction of motor {motor!r} must lie in [0, 1]. "
                                            f"Got {fraction!r} instead.")
        check_positive("ramp_fraction", self.ramp_fraction)
        for name in ("close_time", "settle_time", "hold_time", "drop_tolerance", "guard_force"):
            check_positive(name, getattr(self, name), allow_zero=True)


@dataclass(frozen=True)
class ReachResult:
    """What one reach-to-grasp did.

    Attributes:
        object: the object spec; grasp: the grasp type; correction: whether the synergy-space control closed the hand.
        palm_error_m: palm position error on arrival [m]; palm_error_rad: its orientation error [rad].
        tracking_error_m: largest palm position error against the reference during reach and approach [m].
        success: the object was lifted and held.
        object_rise: the object's rise at the end of the hold [m].
        motors: (nu,) final hand motor references [rad]; stopped: (nu,) bool, motors stopped by their threshold.
        target_motors: (nu,) [rad] the networks' motor target.
        motor_names: (nu,) names.
    """

    object: str
    grasp: str
    correction: bool
    palm_error_m: float
    palm_error_rad: float
    tracking_error_m: float
    success: bool
    object_rise: float
    motors: np.ndarray
    stopped: np.ndarray
    target_motors: np.ndarray
    motor_names: tuple[str, ...]


class ReachSimulation:
    """One reach in the table scene: the MuJoCo state, the arm's CLIK controller and its joint reference.

    Every physics step, the CLIK controller advances the joint reference ``q`` (7,) [rad] (``substeps`` CLIK steps
    of ``options.arm.dt``), the arm servos get ``q`` as target and their torque feed-forward channels
    ``kv qdot + M(q) qddot`` (the servos' damping kv and the arm's block of the joint-space inertia M), and the hand
    servos get ``hand_ctrl`` (nu,) [rad].

    Args:
        scene: the table scene.
        options: the run's options (the CLIK settings are used).
    """

    def __init__(self, scene: TableScene, options: ReachOptions):
        self.scene, self.options = scene, options
        model = scene.model
        self.model, self.data = model, mujoco.MjData(model)
        robot = scene.robot
        self.home = robot.home[[robot.joint_index(n) for n in scene.arm_joints]]
        self.controller = ArmController(SiteKinematics(robot, robot.palm_site, scene.arm_joints),
                                        JointLimits.of(robot, scene.arm_joints), self.home, options.arm)
        self.substeps = int(round(model.opt.timestep / options.arm.dt))
        if self.substeps < 1 or abs(self.substeps * options.arm.dt - model.opt.timestep) > 1e-12:
            raise InvalidParameterError(f"The CLIK step dt must divide the physics step {model.opt.timestep}. "
                                        f"Got {options.arm.dt} instead.")
        self.damping = -model.actuator_biasprm[scene.arm_servos, 2]  # kv of each arm servo [N m s/rad]
        self.q = self.home.copy()
        self.qdot = np.zeros(len(scene.arm_joints))
        self.hand_ctrl = np.zeros(len(scene.hand_servos))
        self._mass_work = np.zeros(model.nv)
        self._mass_out = np.zeros(model.nv)

    def reset(self, hand_motors: np.ndarray, hand_joints: np.ndarray) -> None:
        """Reset the state: the arm at the robot's home posture, the hand at ``hand_joints`` (nj_hand,) [rad] with
        servo targets ``hand_motors`` (nu,) [rad], the object at rest on the table."""
        s, d = self.scene, self.data
        mujoco.mj_resetData(self.model, d)
        self.q, self.qdot = self.home.copy(), np.zeros(len(s.arm_joints))
        d.qpos[s.arm_qpos] = self.q
        d.qpos[s.hand_qpos] = hand_joints
        self.hand_ctrl = np.array(hand_motors, dtype=np.float64)
        self._apply(np.zeros_like(self.qdot))
        mujoco.mj_forward(self.model, d)

    def _apply(self, acceleration: np.ndarray) -> None:
        s, d = self.scene, self.data
        d.ctrl[s.arm_servos] = self.q
        self._mass_work[:] = 0.0
        self._mass_work[s.arm_dof] = acceleration
        mujoco.mj_mulM(self.model, d, self._mass_out, self._mass_work)
        d.ctrl[s.arm_feedforward] = self.damping * self.qdot + self._mass_out[s.arm_dof]
        d.ctrl[s.hand_servos] = self.hand_ctrl

    def follow(self, trajectory: PoseTrajectory, duration: float | None = None,
               hand: Callable[[float], None] | None = None, until: Callable[[], bool] | None = None) -> float:
        """Track ``trajectory`` for ``duration`` [s] (default: its own), calling ``hand(t)`` ([s] since the start)
        before each physics step; stop early once ``until()`` is true (the arm then keeps its reference).

        Returns the largest palm position error against the reference [m].
        """
        dt = self.model.opt.timestep
        steps = int(np.ceil((trajectory.duration if duration is None else duration) / dt - 1e-9))
        times = (np.arange(steps)[:, None] * dt + (np.arange(self.substeps) + 1) * self.options.arm.dt).ravel()
        reference = trajectory.sample(times)
        worst = 0.0
        for k in range(steps):
            previous = self.qdot
            for i in range(self.substeps):
                step = self.controller.step(self.q, reference, k * self.substeps + i)
                self.q, self.qdot = step.q, step.qdot
            if hand is not None:
                hand(k * dt)
            self._apply((self.qdot - previous) / dt)
            mujoco.mj_step(self.model, self.data)
            target = reference.position[(k + 1) * self.substeps - 1]
            worst = max(worst, float(np.linalg.norm(self.data.site_xpos[self.scene.palm_site] - target)))
            if until is not None and until():
                break
        return worst

    def hold(self, position: np.ndarray, rotation: np.ndarray, duration: float,
             hand: Callable[[float], None] | None = None) -> None:
        """Keep the palm at ``T_world_palm`` (position (3,) [m], rotation (3, 3)) for ``duration`` [s]."""
        rest = PoseTrajectory.between(position, rotation, position, rotation, max(duration, self.model.opt.timestep))
        self.follow(rest, duration, hand)


def run_reach(scene: TableScene, networks: GraspNetworks, spec: str, grasp_type: str, *, correction: bool = True,
              options: ReachOptions | None = None, render: str | Path | None = None,
              prediction: GraspPrediction | None = None) -> ReachResult:
    """Run one reach-to-grasp of object ``spec`` (standing in ``scene``) with ``grasp_type`` (see module docstring).

    ``render``: write a PNG of the final state there. ``prediction``: execute this grasp instead of the networks'
    (e.g. a row of the robot grasp database); the networks still give the synergy basis and the hand coupling.
    """
    options = options or ReachOptions()
    run = ReachSimulation(scene, options)
    if prediction is None:
        prediction = predict_grasp(networks, spec, grasp_type)
    coupling = networks.coupling
    if tuple(coupling.motor_names) != scene.motor_names:
        raise InvalidParameterError(f"The networks' hand motors {coupling.motor_names} are not the scene's "
                                    f"{scene.motor_names}.")
    posture = scene.posture_motors if options.posture is None else options.posture
    open_motors = approach_posture(coupling.motor_lower, coupling.motor_upper, coupling.motor_names, options.preshape,
                                   planned=prediction.motors, posture=posture)
    run.reset(open_motors, coupling.joints(open_motors))
    run.hold(*run.controller.kinematics.pose(run.q), options.settle_time)
    start_object = scene.object_pose(run.data)
    plan = plan_grasp(prediction, *start_object, *run.controller.kinematics.pose(run.q),
                      scene.robot.approach_axis, options.plan)
    obstacles = np.append(scene.object_geoms, scene.table_geom)
    pressing = lambda: scene.contact_force(run.data, scene.robot_geoms, obstacles) >= options.guard_force  # noqa: E731
    tracking = max(run.follow(plan.reach), run.follow(plan.approach_path, until=pressing if options.guarded else None))
    palm = scene.palm_pose(run.data)
    grasp_pose = run.controller.kinematics.pose(run.q)  # where the arm holds the palm while the hand closes
    palm_error_m = float(np.linalg.norm(palm[0] - plan.palm_position))
    palm_error_rad = float(rotation_angle(palm[1], plan.palm_rotation))

    limits = scene.model.actuator_forcerange[scene.hand_servos]
    thresholds = options.threshold_fraction * np.max(np.abs(limits), axis=1)
    stopped = np.zeros(len(open_motors), dtype=bool)
    if correction:
        synergies = networks.hand_synergies
        hand = SynergyHandController(synergies.mean_, synergies.components_, coupling.motor_lower,
                                     coupling.motor_upper, thresholds, plan.synergies, open_motors, options.hand)
        state = hand.start(held=np.isin(coupling.motor_names, posture))

        def close(t: float) -> None:
            nonlocal state
            state = hand.step(state, run.data.actuator_force[scene.hand_servos], scene.model.opt.timestep)
            run.hand_ctrl = state.motors
    else:
        ramp = options.ramp_fraction * options.close_time

        def close(t: float) -> None:
            run.hand_ctrl = open_motors + min(1.0, t / ramp) * (plan.motors - open_motors)
    run.hold(*grasp_pose, options.close_time, close)
    if correction:
        stopped = state.stopped.copy()
    lift = lift_trajectory(*grasp_pose, options.plan)
    run.follow(lift)
    run.hold(lift.final_position, lift.final_rotation, options.hold_time)
    end_object = scene.object_pose(run.data)
    rise = float(end_object[0][2] - start_object[0][2])
    on_table = scene.touching(run.data, scene.object_geoms, np.array([scene.table_geom]))
    success = rise >= options.plan.lift - options.drop_tolerance and not on_table
    if render is not None:
        from synergrasp.experiment.render import render_reach

        render_reach(scene, run.data, render)
    return ReachResult(spec, grasp_type, correction, palm_error_m, palm_error_rad, tracking, bool(success), rise,
                       np.array(run.hand_ctrl), stopped, np.array(plan.motors), tuple(coupling.motor_names))


def approach_posture(lower: np.ndarray, upper: np.ndarray, motor_names: tuple[str, ...],
                     preshape: tuple[tuple[str, float], ...], *, planned: np.ndarray | None = None,
                     posture: tuple[str, ...] = ()) -> np.ndarray:
    """The hand's motors (nu,) [rad] for reach and approach: each motor at ``lower`` (nu,) [rad] (the open hand), the
    ``posture`` motors at their ``planned`` (nu,) [rad] value, and those named in ``preshape`` ((name, fraction)
    pairs) at ``lower + fraction (upper - lower)``."""
    lower = np.asarray(lower, dtype=np.float64)
    upper = np.asarray(upper, dtype=np.float64)
    motors = lower.copy()
    for motor in posture if planned is not None else ():
        if motor not in motor_names:
            raise NotFoundError("hand motor", motor, motor_names)
        k = motor_names.index(motor)
        motors[k] = np.clip(planned[k], lower[k], upper[k])
    for motor, fraction in preshape:
        if motor not in motor_names:
            raise NotFoundError("hand motor", motor, motor_names)
        k = motor_names.index(motor)
        motors[k] = lower[k] + fraction * (upper[k] - lower[k])
    return motors


def reach_scene(spec: str, options: ReachOptions | None = None, robot: RobotModel | None = None) -> TableScene:
    """The table scene of ``ROBOT`` with object ``spec`` standing at ``options.object_xy``."""
    options = options or ReachOptions()
    return table_scene(robot or load_robot(ROBOT), parse_spec(spec), options.object_xy, options.object_yaw)


def reach_to_grasp(networks: GraspNetworks, spec: str, grasp_type: str, *, correction: bool = True,
                   options: ReachOptions | None = None, render: str | Path | None = None) -> ReachResult:
    """Build the scene for ``spec`` and run one reach-to-grasp (see :func:`run_reach`)."""
    return run_reach(reach_scene(spec, options), networks, spec, grasp_type, correction=correction, options=options,
                     render=render)


__all__ = ["OBJECT_XY", "ROBOT", "ReachOptions", "ReachResult", "ReachSimulation", "approach_posture",
           "reach_scene",
           "reach_to_grasp", "run_reach"]
