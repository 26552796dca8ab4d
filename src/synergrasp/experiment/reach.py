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

The code is split where a robot splits it: :class:`ArmSequencer` (the phases and the CLIK, one :class:`ArmCommand`
per physics step, reading the robot through a :class:`RobotReadout`), :class:`HandSequencer` (the closing, from the
arm's phase and the measured efforts) and :class:`ReachSimulation` (the robot). :func:`run_reach` drives the three
in one process; :mod:`synergrasp.ros` runs them as nodes, with the same results.
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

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


PHASES = ("settle", "reach", "approach", "close", "lift", "hold")
"""The phases of a reach-to-grasp, in order: the hand's side closes during ``close`` and keeps its last command
after it."""


@dataclass(frozen=True)
class ArmCommand:
    """The arm's command for one physics step.

    Attributes:
        q: (na,) [rad] the joint reference (the position servos' targets); qdot: (na,) [rad/s] its velocity and
            qddot: (na,) [rad/s^2] its acceleration over the step (the robot's torque feed-forward: servo damping
            times qdot plus the joint-space inertia times qddot, computed with the robot's own dynamic model).
        phase: one of :data:`PHASES`; step: the step's index within its phase (from 0).
    """

    q: np.ndarray
    qdot: np.ndarray
    qddot: np.ndarray
    phase: str
    step: int


class RobotReadout(Protocol):
    """What the reach's two controllers read from the robot after each physics step (the simulation here, or the
    topics of :mod:`synergrasp.ros`)."""

    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """``T_world_palm``: position (3,) [m], rotation (3, 3)."""

    def contact_force(self) -> float:
        """[N] the hand's total normal force on the object and the table."""

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """``T_world_object``: position (3,) [m], rotation (3, 3)."""

    def hand_efforts(self) -> np.ndarray:
        """(nu,) [N m] the hand servos' measured efforts."""


@dataclass(frozen=True)
class ArmOutcome:
    """What the arm's side of a reach measured: the object's position after the settle (3,) [m], the palm's pose
    error on arrival (position [m], angle [rad]) and the largest palm tracking error of reach and approach [m]."""

    start_object_position: np.ndarray
    palm_error_m: float
    palm_error_rad: float
    tracking_error_m: float


class ArmSequencer:
    """The arm's side of a reach-to-grasp: the CLIK controller's joint reference, stepped through the phases.

    Every physics step it advances the joint reference ``q`` (7,) [rad] by ``substeps`` CLIK steps of
    ``options.arm.dt`` along the phase's trajectory, and yields it as an :class:`ArmCommand`; the one driving it
    applies the command, steps the physics and resumes it, whereupon it reads the robot (``readout``).

    Args:
        robot: the arm-with-hand model; arm_joints: the arm's joints (the palm site's chain).
        timestep: [s] the physics step; options: the run's options.
    """

    def __init__(self, robot: RobotModel, arm_joints: tuple[str, ...], timestep: float, options: ReachOptions):
        self.options, self.timestep = options, timestep
        self.home = robot.home[[robot.joint_index(n) for n in arm_joints]]
        self.approach_axis = robot.approach_axis
        self.controller = ArmController(SiteKinematics(robot, robot.palm_site, arm_joints),
                                        JointLimits.of(robot, arm_joints), self.home, options.arm)
        self.substeps = int(round(timestep / options.arm.dt))
        if self.substeps < 1 or abs(self.substeps * options.arm.dt - timestep) > 1e-12:
            raise InvalidParameterError(f"The CLIK step dt must divide the physics step {timestep}. "
                                        f"Got {options.arm.dt} instead.")
        self.q = self.home.copy()
        self.qdot = np.zeros(len(arm_joints))

    def reset(self) -> None:
        """The reference back at the home posture, at rest."""
        self.q, self.qdot = self.home.copy(), np.zeros(len(self.home))

    def follow(self, trajectory: PoseTrajectory, readout: RobotReadout, phase: str, duration: float | None = None,
               until: Callable[[], bool] | None = None) -> Generator[ArmCommand, None, float]:
        """Track ``trajectory`` for ``duration`` [s] (default: its own), stopping early once ``until()`` is true
        after a step (the reference then stays). Returns the largest palm position error against the reference
        [m]."""
        dt = self.timestep
        steps = int(np.ceil((trajectory.duration if duration is None else duration) / dt - 1e-9))
        times = (np.arange(steps)[:, None] * dt + (np.arange(self.substeps) + 1) * self.options.arm.dt).ravel()
        reference = trajectory.sample(times)
        worst = 0.0
        for k in range(steps):
            previous = self.qdot
            for i in range(self.substeps):
                step = self.controller.step(self.q, reference, k * self.substeps + i)
                self.q, self.qdot = step.q, step.qdot
            yield ArmCommand(self.q, self.qdot, (self.qdot - previous) / dt, phase, k)
            target = reference.position[(k + 1) * self.substeps - 1]
            worst = max(worst, float(np.linalg.norm(readout.palm_pose()[0] - target)))
            if until is not None and until():
                break
        return worst

    def hold(self, position: np.ndarray, rotation: np.ndarray, duration: float, readout: RobotReadout,
             phase: str) -> Generator[ArmCommand, None, float]:
        """Keep the palm at ``T_world_palm`` (position (3,) [m], rotation (3, 3)) for ``duration`` [s]."""
        rest = PoseTrajectory.between(position, rotation, position, rotation, max(duration, self.timestep))
        return (yield from self.follow(rest, readout, phase, duration))

    def run(self, prediction: GraspPrediction, readout: RobotReadout) -> Generator[ArmCommand, None, ArmOutcome]:
        """The phases of a reach from the home posture (the state just reset): settle, plan the grasp from the
        object's pose, reach, approach (guarded: until the hand presses with ``guard_force``), hold while the hand
        closes, lift, hold."""
        options = self.options
        kinematics = self.controller.kinematics
        yield from self.hold(*kinematics.pose(self.q), options.settle_time, readout, "settle")
        start_object = readout.object_pose()
        plan = plan_grasp(prediction, *start_object, *kinematics.pose(self.q), self.approach_axis, options.plan)
        pressing = lambda: readout.contact_force() >= options.guard_force  # noqa: E731
        tracking = max((yield from self.follow(plan.reach, readout, "reach")),
                       (yield from self.follow(plan.approach_path, readout, "approach",
                                               until=pressing if options.guarded else None)))
        palm = readout.palm_pose()
        grasp_pose = kinematics.pose(self.q)  # where the arm holds the palm while the hand closes
        palm_error_m = float(np.linalg.norm(palm[0] - plan.palm_position))
        palm_error_rad = float(rotation_angle(palm[1], plan.palm_rotation))
        yield from self.hold(*grasp_pose, options.close_time, readout, "close")
        lift = lift_trajectory(*grasp_pose, options.plan)
        yield from self.follow(lift, readout, "lift")
        yield from self.hold(lift.final_position, lift.final_rotation, options.hold_time, readout, "hold")
        return ArmOutcome(start_object[0], palm_error_m, palm_error_rad, tracking)


class HandSequencer:
    """The hand's side of a reach-to-grasp: its servo targets (nu,) [rad] for each of the arm's commands.

    Open (``open_motors``) until the arm's ``close`` phase; during it, either *with correction* the synergy-space
    controller with per-motor effort ``thresholds`` (nu,) [N m] (:class:`SynergyHandController`, the ``posture``
    motors held), or *without*: the targets ramp straight to the networks' motor target; after it, the last targets.

    Args:
        networks: the networks (their synergy basis and motor limits); prediction: the grasp (its synergy
            coefficients and motor target).
        open_motors: (nu,) [rad] the approach posture; thresholds: (nu,) [N m]; posture: the held motors' names.
        correction: which closing; timestep: [s] the physics step; options: the run's options.
    """

    def __init__(self, networks: GraspNetworks, prediction: GraspPrediction, open_motors: np.ndarray,
                 thresholds: np.ndarray, posture: tuple[str, ...], correction: bool, timestep: float,
                 options: ReachOptions):
        coupling = networks.coupling
        self.open_motors, self.target = np.asarray(open_motors), np.array(prediction.motors)
        self.correction, self.timestep, self.options = correction, timestep, options
        self.motors = np.array(self.open_motors, dtype=np.float64)
        self.stopped = np.zeros(len(self.open_motors), dtype=bool)
        if correction:
            synergies = networks.hand_synergies
            self.controller = SynergyHandController(synergies.mean_, synergies.components_, coupling.motor_lower,
                                                    coupling.motor_upper, thresholds,
                                                    np.array(prediction.hand_synergies), self.open_motors,
                                                    options.hand)
            self.state = self.controller.start(held=np.isin(coupling.motor_names, posture))

    def command(self, arm: ArmCommand, efforts: Callable[[], np.ndarray]) -> np.ndarray:
        """The servo targets (nu,) [rad] for the step of ``arm``; ``efforts()`` reads the servos' efforts (nu,)."""
        if arm.phase == "close":
            if self.correction:
                self.state = self.controller.step(self.state, efforts(), self.timestep)
                self.motors, self.stopped = self.state.motors, self.state.stopped.copy()
            else:
                t = arm.step * self.timestep
                ramp = self.options.ramp_fraction * self.options.close_time
                self.motors = self.open_motors + min(1.0, t / ramp) * (self.target - self.open_motors)
        return self.motors


class ReachSimulation:
    """The robot of a reach in MuJoCo: the table scene's state, commanded step by step (a :class:`RobotReadout`).

    Each step the arm servos get the command's ``q`` as target and their torque feed-forward channels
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
        self.arm = ArmSequencer(scene.robot, scene.arm_joints, model.opt.timestep, options)
        self.damping = -model.actuator_biasprm[scene.arm_servos, 2]  # kv of each arm servo [N m s/rad]
        self.hand_ctrl = np.zeros(len(scene.hand_servos))
        self._mass_work = np.zeros(model.nv)
        self._mass_out = np.zeros(model.nv)

    @property
    def controller(self) -> ArmController:
        return self.arm.controller

    def reset(self, hand_motors: np.ndarray, hand_joints: np.ndarray) -> None:
        """Reset the state: the arm at the robot's home posture, the hand at ``hand_joints`` (nj_hand,) [rad] with
        servo targets ``hand_motors`` (nu,) [rad], the object at rest on the table."""
        s, d = self.scene, self.data
        mujoco.mj_resetData(self.model, d)
        self.arm.reset()
        d.qpos[s.arm_qpos] = self.arm.q
        d.qpos[s.hand_qpos] = hand_joints
        self.hand_ctrl = np.array(hand_motors, dtype=np.float64)
        self.apply(ArmCommand(self.arm.q, self.arm.qdot, np.zeros_like(self.arm.qdot), PHASES[0], 0))
        mujoco.mj_forward(self.model, d)

    def apply(self, command: ArmCommand) -> None:
        """Set the controls of ``command`` and of ``hand_ctrl`` for the next step."""
        s, d = self.scene, self.data
        d.ctrl[s.arm_servos] = command.q
        self._mass_work[:] = 0.0
        self._mass_work[s.arm_dof] = command.qddot
        mujoco.mj_mulM(self.model, d, self._mass_out, self._mass_work)
        d.ctrl[s.arm_feedforward] = self.damping * command.qdot + self._mass_out[s.arm_dof]
        d.ctrl[s.hand_servos] = self.hand_ctrl

    def drive(self, commands: Generator[ArmCommand, None, object],
              hand: Callable[[ArmCommand], np.ndarray] | None = None) -> object:
        """Step the physics under each of the arm's ``commands`` (``hand(command)``, if given, sets the hand's
        targets first); returns the generator's result."""
        command = next(commands)
        while True:
            if hand is not None:
                self.hand_ctrl = hand(command)
            self.apply(command)
            mujoco.mj_step(self.model, self.data)
            try:
                command = next(commands)
            except StopIteration as end:
                return end.value

    def follow(self, trajectory: PoseTrajectory, duration: float | None = None,
               hand: Callable[[float], None] | None = None, until: Callable[[], bool] | None = None) -> float:
        """Track ``trajectory`` for ``duration`` [s] (default: its own), calling ``hand(t)`` ([s] since the start)
        before each physics step; stop early once ``until()`` is true. Returns the largest palm position error
        against the reference [m]."""
        def with_hand(command: ArmCommand) -> np.ndarray:
            hand(command.step * self.model.opt.timestep)
            return self.hand_ctrl
        return self.drive(self.arm.follow(trajectory, self, "reach", duration, until),
                          with_hand if hand is not None else None)

    # RobotReadout
    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return self.scene.palm_pose(self.data)

    def contact_force(self) -> float:
        s = self.scene
        return s.contact_force(self.data, s.robot_geoms, np.append(s.object_geoms, s.table_geom))

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return self.scene.object_pose(self.data)

    def hand_efforts(self) -> np.ndarray:
        return self.data.actuator_force[self.scene.hand_servos]

    def object_on_table(self) -> bool:
        s = self.scene
        return s.touching(self.data, s.object_geoms, np.array([s.table_geom]))


def hand_thresholds(scene: TableScene, options: ReachOptions) -> np.ndarray:
    """(nu,) [N m] each hand servo's effort threshold: ``options.threshold_fraction`` of its force limit (the
    MJCF's ``forcerange``)."""
    limits = scene.model.actuator_forcerange[scene.hand_servos]
    return options.threshold_fraction * np.max(np.abs(limits), axis=1)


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
    open_motors = reach_start(networks, scene, prediction, options)
    run.reset(open_motors, networks.coupling.joints(open_motors))
    hand = HandSequencer(networks, prediction, open_motors, hand_thresholds(scene, options),
                         reach_posture(scene, options), correction, scene.model.opt.timestep, options)
    arm = run.drive(run.arm.run(prediction, run), lambda command: hand.command(command, run.hand_efforts))
    success, rise = reach_success(arm.start_object_position, run.object_pose()[0], run.object_on_table(), options)
    if render is not None:
        from synergrasp.experiment.render import render_reach

        render_reach(scene, run.data, render)
    return ReachResult(spec, grasp_type, correction, arm.palm_error_m, arm.palm_error_rad, arm.tracking_error_m,
                       success, rise, np.array(hand.motors), hand.stopped, np.array(prediction.motors),
                       tuple(networks.coupling.motor_names))


def reach_posture(scene: TableScene, options: ReachOptions) -> tuple[str, ...]:
    """The motors held at the planned value from the start (``options.posture``, else the scene's)."""
    return scene.posture_motors if options.posture is None else options.posture


def reach_start(networks: GraspNetworks, scene: TableScene, prediction: GraspPrediction,
                options: ReachOptions) -> np.ndarray:
    """The hand's motors (nu,) [rad] for reach and approach (:func:`approach_posture` of the networks' motors),
    after checking that the networks drive the scene's hand."""
    coupling = networks.coupling
    if tuple(coupling.motor_names) != scene.motor_names:
        raise InvalidParameterError(f"The networks' hand motors {coupling.motor_names} are not the scene's "
                                    f"{scene.motor_names}.")
    return approach_posture(coupling.motor_lower, coupling.motor_upper, coupling.motor_names, options.preshape,
                            planned=prediction.motors, posture=reach_posture(scene, options))


def reach_success(start_position: np.ndarray, end_position: np.ndarray, on_table: bool,
                  options: ReachOptions) -> tuple[bool, float]:
    """Whether the object was lifted and held (it rose by at least ``lift - drop_tolerance`` and no longer touches
    the table), and its rise [m]."""
    rise = float(end_position[2] - start_position[2])
    return bool(rise >= options.plan.lift - options.drop_tolerance and not on_table), rise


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


__all__ = ["OBJECT_XY", "PHASES", "ROBOT", "ArmCommand", "ArmOutcome", "ArmSequencer", "HandSequencer", "ReachOptions",
           "ReachResult", "ReachSimulation", "RobotReadout", "approach_posture", "hand_thresholds", "reach_posture",
           "reach_scene", "reach_start", "reach_success", "reach_to_grasp", "run_reach"]
