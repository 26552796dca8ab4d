"""The four nodes of paper 1's reach-to-grasp over ROS 1: ``planner``, ``arm_controller``, ``hand_controller``, ``sim``.

They run the code of :mod:`synergrasp.experiment.reach` split where a robot splits it: the planner runs the networks
(:func:`~synergrasp.ensemble.predict_grasp`); the arm controller runs the phases and the CLIK
(:class:`~synergrasp.experiment.reach.ArmSequencer`) and tells the hand when to close; the hand controller runs the
synergy-space closing on the efforts the robot measures (:class:`~synergrasp.experiment.reach.HandSequencer`); the
sim is the robot (:class:`~synergrasp.experiment.reach.ReachSimulation`: the LWR 4+ and SVH drivers and an object
tracker). The sim steps in lock step: after publishing the state of step k it steps only once the arm's and the
hand's commands answering step k have come, so the physics, the controllers and their results are those of
``synergrasp experiment`` to the bit whatever the messages' latency (tested), and sim time (``/clock``) runs as fast
as the machine allows. Facing a real robot's drivers, the controllers read the same topics (remapped) in real time.

Each node keeps the messages of the run and step it waits for (:class:`Inbox`); topics and layouts are in
``docs/ros.md``. The planner's topics are global; a robot's are relative, so the nodes of one robot started in a
namespace (``__ns:=/robot1``, or roslaunch's ``ns``) talk among themselves: one planner serves several robots.
"""

from __future__ import annotations

import threading
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from synergrasp.ros.messages import message_types, pose_arrays, pose_message
from synergrasp.ros.runtime import import_rospy

TOPICS = {
    "request": "/synergrasp/grasp_request",
    "plan": "/synergrasp/grasp_plan",
    "run": "synergrasp/run",
    "state": "synergrasp/state",
    "arm_command": "synergrasp/arm/command",
    "hand_command": "synergrasp/hand/command",
    "outcome": "synergrasp/arm/outcome",
    "joint_states": "joint_states",
    "clock": "clock",
}
"""The topics, by role (see ``docs/ros.md``): the planner's global, a robot's relative to its namespace."""
WAIT = 120.0
"""[s] the longest a node waits for a message it needs before it gives up on the run."""


def topic(role: str, robot: str = "") -> str:
    """The name of topic ``role`` (a key of :data:`TOPICS`) for the robot in namespace ``robot`` ("": the node's
    own), as a node outside that namespace names it."""
    name = TOPICS[role]
    return name if name.startswith("/") or not robot else f"/{robot.strip('/')}/{name}"


class Inbox:
    """Messages by (topic role, run, step), kept until taken; a role's messages of other runs are dropped as a new
    run starts (:meth:`start_run`). Run and request numbers are the sender's: ``ros experiment`` numbers them from
    a base of its own (:func:`synergrasp.ros.experiment.run_ros_experiment`), so two experiments against the same
    nodes do not mix."""

    def __init__(self) -> None:
        self._messages: dict[tuple[str, int, int], object] = {}
        self._ready = threading.Condition()

    def callback(self, role: str) -> Callable[[object], None]:
        """The subscriber callback that keeps the messages of topic ``role``."""
        def put(message: object) -> None:
            step = int(getattr(message, "step", getattr(message, "request", 0)))
            key = (role, int(getattr(message, "run", 0)), step)
            with self._ready:
                self._messages[key] = message
                self._ready.notify_all()
        return put

    def start_run(self, run: int) -> None:
        """Drop the messages of other runs (but runs and plans)."""
        with self._ready:
            for key in [k for k in self._messages if k[0] not in ("run", "plan") and k[1] != run]:
                del self._messages[key]

    def take(self, role: str, run: int, step: int, timeout: float = WAIT, unless: str | None = None,
             keep: bool = False) -> object:
        """The message of ``role`` for ``run`` and ``step`` (for a plan: the request number), once it has come (and
        left for the next take if ``keep``); None if a message of role ``unless`` for ``run`` comes first (it is left
        for a later take)."""
        rospy = import_rospy()
        deadline = time.monotonic() + timeout
        with self._ready:
            while (role, run, step) not in self._messages:
                if unless is not None and (unless, run, 0) in self._messages:
                    return None
                left = deadline - time.monotonic()
                if left <= 0 or rospy.is_shutdown():
                    raise TimeoutError(f"no {role} message for run {run} step {step} within {timeout:g} s")
                self._ready.wait(min(left, 0.5))
            return self._messages[(role, run, step)] if keep else self._messages.pop((role, run, step))

    def next(self, role: str, timeout: float | None = None) -> object | None:
        """The earliest come message of ``role`` still here, whatever its numbers, or None at shutdown (waiting at
        most ``timeout`` [s] if given, then TimeoutError)."""
        rospy = import_rospy()
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._ready:
            while not rospy.is_shutdown():
                key = next((k for k in self._messages if k[0] == role), None)
                if key is not None:
                    return self._messages.pop(key)
                if deadline is not None and time.monotonic() > deadline:
                    raise TimeoutError(f"no {role} message within {timeout:g} s")
                self._ready.wait(0.5)
        return None


KINDS = {"request": "GraspRequest", "plan": "GraspPlan", "run": "Run", "state": "ReachState",
         "arm_command": "ArmCommand", "hand_command": "HandCommand", "outcome": "ArmOutcome"}
"""The message type of each of our topics (by role)."""


def subscribe(inbox: Inbox, roles: tuple[str, ...], robot: str = "") -> None:
    """Subscribe ``inbox`` to the topics of ``roles`` (keys of :data:`KINDS`) of the robot in namespace ``robot``."""
    rospy, types = import_rospy(), message_types()
    for role in roles:
        rospy.Subscriber(topic(role, robot), types[KINDS[role]], inbox.callback(role), queue_size=1000,
                         tcp_nodelay=True)


def publisher(role: str, robot: str = "", data_class: type | None = None):
    """A publisher of topic ``role`` of the robot in namespace ``robot`` (of ``data_class``; default: our type of
    the role, :data:`KINDS`), latched (a node that subscribes late, at start-up, still gets the last message) and
    synchronous (the message is on its sockets when ``publish`` returns: no queue thread in the lock step's path,
    and none that drops a message when it falls behind)."""
    rospy = import_rospy()
    with warnings.catch_warnings():  # rospy asks for a queue_size, which would put a thread in the path
        warnings.simplefilter("ignore", SyntaxWarning)
        return rospy.Publisher(topic(role, robot), data_class or message_types()[KINDS[role]], queue_size=None,
                               tcp_nodelay=True, latch=True)


def prediction_of(plan) -> object:
    """The :class:`~synergrasp.ensemble.grasp_networks.GraspPrediction` a ``GraspPlan`` message carries (the fields
    the reach uses; the others empty)."""
    from synergrasp.ensemble.grasp_networks import GraspPrediction

    position, quaternion = pose_arrays(plan.palm)
    empty = np.zeros(0)
    return GraspPrediction(empty, np.array(plan.hand_synergies), np.array(plan.motors), empty, empty,
                           np.array(position), np.array(quaternion), empty, empty)


class _Scenes:
    """The table scene of each object spec, built once per process."""

    def __init__(self, options) -> None:
        self.options, self._scenes = options, {}

    def __call__(self, spec: str):
        from synergrasp.experiment.reach import reach_scene

        if spec not in self._scenes:
            self._scenes[spec] = reach_scene(spec, self.options)
        return self._scenes[spec]


def _runs(inbox: Inbox, scenes: _Scenes) -> Iterator[tuple[object, object]]:
    """Each ``Run`` message in turn (the inbox moved on to it) with its object's table scene, until shutdown."""
    while (run := inbox.next("run")) is not None:
        inbox.start_run(run.run)
        yield run, scenes(run.object)


def run_planner(model: str | Path) -> None:
    """The planner: each ``GraspRequest`` answered with the networks' ``GraspPlan``."""
    rospy = import_rospy()
    from synergrasp.ensemble import predict_grasp
    from synergrasp.ensemble.files import read_mnn

    networks = read_mnn(model)
    rospy.init_node("synergrasp_planner", disable_signals=True)
    inbox = Inbox()
    plans = publisher("plan")
    subscribe(inbox, ("request",))
    Plan = message_types()["GraspPlan"]
    while (request := inbox.next("request")) is not None:
        prediction = predict_grasp(networks, request.object, request.grasp)
        message = Plan(request=request.request, hand_synergies=list(prediction.hand_synergies),
                       motors=list(prediction.motors), motor_names=list(networks.coupling.motor_names),
                       palm=pose_message(prediction.palm_position, prediction.palm_quaternion))
        message.header.stamp = rospy.Time.now()
        message.header.frame_id = "object"
        plans.publish(message)


class _StateReadout:
    """A :class:`~synergrasp.experiment.reach.RobotReadout` of the latest ``ReachState`` message."""

    def __init__(self) -> None:
        self.state = None

    def palm_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return _pose(self.state.palm)

    def object_pose(self) -> tuple[np.ndarray, np.ndarray]:
        return _pose(self.state.object)

    def contact_force(self) -> float:
        return float(self.state.contact_force)

    def hand_efforts(self) -> np.ndarray:
        return np.array(self.state.motors.effort)


def _pose(pose) -> tuple[np.ndarray, np.ndarray]:
    """Position (3,) [m] and rotation (3, 3) of a ``geometry_msgs/Pose``, the rotation by MuJoCo's own
    quaternion-to-matrix (as it makes a body's ``xmat`` from its ``xquat``)."""
    import mujoco

    position, quaternion = pose_arrays(pose)
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, np.array(quaternion))
    return np.array(position), rotation.reshape(3, 3)


def run_arm_controller() -> None:
    """The arm controller: for each ``Run``, the phases of the reach (settle, plan from the tracked object, reach,
    guarded approach, hold while the hand closes, lift, hold), one ``ArmCommand`` per ``ReachState``; an
    ``ArmOutcome`` after the last."""
    rospy = import_rospy()
    from synergrasp.experiment.reach import ArmSequencer, ReachOptions

    rospy.init_node("synergrasp_arm_controller", disable_signals=True)
    options = ReachOptions()
    scenes, inbox, readout = _Scenes(options), Inbox(), _StateReadout()
    subscribe(inbox, ("run", "plan", "state"))
    commands, outcomes = publisher("arm_command"), publisher("outcome")
    Command, Outcome = message_types()["ArmCommand"], message_types()["ArmOutcome"]
    for run, scene in _runs(inbox, scenes):
        prediction = prediction_of(inbox.take("plan", 0, run.request, keep=True))
        arm = ArmSequencer(scene.robot, scene.arm_joints, scene.model.opt.timestep, options)
        sequence = arm.run(prediction, readout)
        step = 0
        readout.state = inbox.take("state", run.run, step)
        try:
            command = next(sequence)
            while True:
                commands.publish(Command(run=run.run, step=step, phase=command.phase, phase_step=command.step,
                                         q=list(command.q), qdot=list(command.qdot), qddot=list(command.qddot)))
                step += 1
                readout.state = inbox.take("state", run.run, step)
                command = next(sequence)
        except StopIteration as end:
            outcome = end.value
            final = readout.state
            outcomes.publish(Outcome(run=run.run, last_step=step,
                                     start_object_position=list(outcome.start_object_position),
                                     end_object_position=pose_arrays(final.object)[0],
                                     object_on_table=final.object_on_table,
                                     palm_error_m=outcome.palm_error_m, palm_error_rad=outcome.palm_error_rad,
                                     tracking_error_m=outcome.tracking_error_m))
        except TimeoutError as error:
            rospy.logerr(f"synergrasp arm_controller: run {run.run}: {error}")


def run_hand_controller(model: str | Path) -> None:
    """The hand controller: for each ``Run``, one ``HandCommand`` per ``ArmCommand``, from the arm's phase and the
    efforts of the ``ReachState`` it answers (the thresholds act on the effort the robot measures)."""
    rospy = import_rospy()
    from synergrasp.ensemble.files import read_mnn
    from synergrasp.experiment.reach import ArmCommand, HandSequencer, ReachOptions, hand_thresholds, reach_posture

    networks = read_mnn(model)
    rospy.init_node("synergrasp_hand_controller", disable_signals=True)
    options = ReachOptions()
    scenes, inbox = _Scenes(options), Inbox()
    subscribe(inbox, ("run", "plan", "state", "arm_command", "outcome"))
    commands = publisher("hand_command")
    Command = message_types()["HandCommand"]
    for run, scene in _runs(inbox, scenes):
        prediction = prediction_of(inbox.take("plan", 0, run.request, keep=True))
        hand = HandSequencer(networks, prediction, np.array(run.open_motors), hand_thresholds(scene, options),
                             reach_posture(scene, options), run.correction, scene.model.opt.timestep, options)
        step = 0
        try:
            while (arm := inbox.take("arm_command", run.run, step, unless="outcome")) is not None:
                state = inbox.take("state", run.run, step)
                command = ArmCommand(np.array(arm.q), np.array(arm.qdot), np.array(arm.qddot), arm.phase,
                                     arm.phase_step)
                motors = hand.command(command, lambda: np.array(state.motors.effort))
                commands.publish(Command(run=run.run, step=step, motors=list(motors)))
                step += 1
        except TimeoutError as error:
            rospy.logerr(f"synergrasp hand_controller: run {run.run}: {error}")


def run_sim() -> None:
    """The robot: for each ``Run``, the table scene reset (arm at home, hand at the run's approach posture), then
    lock step: publish the ``ReachState`` of step k (and ``/joint_states``, ``/clock``), wait for the ``ArmCommand``
    and ``HandCommand`` of step k, apply them, step."""
    rospy = import_rospy()
    import mujoco
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    from synergrasp.experiment.reach import ArmCommand, ReachOptions, ReachSimulation

    rospy.init_node("synergrasp_sim", disable_signals=True)
    options = ReachOptions()
    scenes, inbox = _Scenes(options), Inbox()
    subscribe(inbox, ("run", "arm_command", "hand_command", "outcome"))
    states = publisher("state")
    joint_states, clock = publisher("joint_states", data_class=JointState), publisher("clock", data_class=Clock)
    State = message_types()["ReachState"]
    for run, scene in _runs(inbox, scenes):
        sim = ReachSimulation(scene, options)
        sim.reset(np.array(run.open_motors), np.array(run.open_joints))
        model, data = sim.model, sim.data
        joints = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in scene.robot.joint_names]
        qpos, dof = model.jnt_qposadr[joints], model.jnt_dofadr[joints]
        palm_quaternion = np.zeros(4)
        step = 0
        while True:
            stamp = rospy.Time.from_sec(run.start_time + step * model.opt.timestep)
            state = State(run=run.run, step=step, contact_force=sim.contact_force(),
                          object_on_table=sim.object_on_table())
            state.header.stamp = stamp
            state.joints = JointState(name=list(scene.robot.joint_names), position=list(data.qpos[qpos]),
                                      velocity=list(data.qvel[dof]), effort=list(data.qfrc_actuator[dof]))
            state.joints.header.stamp = stamp
            state.motors = JointState(name=list(scene.motor_names), position=list(data.ctrl[scene.hand_servos]),
                                      effort=list(sim.hand_efforts()))
            state.motors.header.stamp = stamp
            mujoco.mju_mat2Quat(palm_quaternion, data.site_xmat[scene.palm_site])
            state.palm = pose_message(data.site_xpos[scene.palm_site], palm_quaternion)
            state.object = pose_message(data.xpos[scene.object_body], data.xquat[scene.object_body])
            states.publish(state)
            if joint_states.get_num_connections():
                joint_states.publish(state.joints)
            if clock.get_num_connections():
                clock.publish(Clock(clock=stamp))
            try:
                arm = inbox.take("arm_command", run.run, step, unless="outcome")
                if arm is None:
                    break  # the run is over: the arm's outcome answers its last state
                hand = inbox.take("hand_command", run.run, step)
            except TimeoutError as error:
                rospy.logerr(f"synergrasp sim: run {run.run}: {error}")
                break
            sim.hand_ctrl = np.array(hand.motors)
            sim.apply(ArmCommand(np.array(arm.q), np.array(arm.qdot), np.array(arm.qddot), arm.phase,
                                 arm.phase_step))
            mujoco.mj_step(model, data)
            step += 1
