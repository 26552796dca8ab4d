"""Paper 1's experiment over ROS 1: a master (ours on loopback, or the one ``ROS_MASTER_URI`` names), the nodes of
:mod:`synergrasp.ros.nodes` as processes (a planner, and an arm controller, a hand controller and a sim per robot),
and the ten grasps run through the topics, each with and without the synergy-space correction, with the records of
``synergrasp experiment`` (:func:`run_ros_experiment`).

Per grasp: a ``GraspRequest`` to the planner, its ``GraspPlan``; per run: a ``Run`` message to a free robot (the
approach posture from the plan, as ``synergrasp experiment`` takes it), then that robot's nodes go in lock step
until its arm controller's ``ArmOutcome``; success is judged from the object's pose and table contact at that last
step, as the sim's state showed them to the arm (the object risen by the lift less the tolerance, off the table).
Runs are :data:`RUN_SPACING` seconds apart in sim time; requests and runs are numbered from a base taken from the
clock, so two experiments against the same running nodes do not mix. ``bag``: every topic recorded into a ROS 1
bag by ``synergrasp ros record`` (:mod:`synergrasp.ros.recorder`, which drops nothing).
"""

from __future__ import annotations

import os
import select
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synergrasp._validation import check_int
from synergrasp.progress import ProgressCallback
from synergrasp.ros.messages import message_types
from synergrasp.ros.nodes import TOPICS, Inbox, prediction_of, publisher, subscribe, topic
from synergrasp.ros.runtime import CONNECT_TIMEOUT, Master, import_rospy

RUN_SPACING = 1000.0
"""[s] of sim time between the starts of two runs (a run lasts about 10 s)."""
RUN_TIMEOUT = 600.0
"""[s] the longest one run may take over the topics."""


@dataclass(frozen=True)
class RosRunOutcome:
    """One run over ROS: what the arm controller measured and the sim's last state showed."""

    palm_error_m: float
    palm_error_rad: float
    tracking_error_m: float
    success: bool
    object_rise: float
    steps: int


def robot_namespaces(robots: int) -> list[str]:
    """The namespaces of ``robots`` robots: the root one for a single robot, else ``robot1``, ``robot2``..."""
    check_int("robots", robots, minimum=1)
    return [""] if robots == 1 else [f"robot{k}" for k in range(1, robots + 1)]


def start_nodes(model: str | os.PathLike[str], robots: int = 1) -> list[subprocess.Popen]:
    """The planner and, for each robot's namespace (:func:`robot_namespaces`), its arm controller, hand controller
    and sim: each ``python -m synergrasp ros NODE`` in a process of its own (the master's address from this
    process's environment)."""
    def node(name: str, namespace: str, *arguments: str) -> subprocess.Popen:
        remap = [f"__ns:=/{namespace}"] if namespace else []
        return subprocess.Popen([sys.executable, "-m", "synergrasp", "ros", name, *arguments, *remap],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)

    processes = [node("planner", "", "--model", str(model))]
    for namespace in robot_namespaces(robots):
        processes += [node("arm_controller", namespace), node("hand_controller", namespace, "--model", str(model)),
                      node("sim", namespace)]
    return processes


def stop_processes(processes: list[subprocess.Popen]) -> None:
    """Terminate ``processes`` (then kill those still there after 10 s)."""
    for process in processes:
        if process.poll() is None:
            process.terminate()
    for process in processes:
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def start_recorder(bag: str | os.PathLike[str], topics: Sequence[str], wait: bool) -> subprocess.Popen:
    """``synergrasp ros record`` of ``topics`` into ``bag`` in a process of its own, once it is connected to every
    publisher of them (``wait``: and every topic has one)."""
    command = [sys.executable, "-m", "synergrasp", "ros", "record", str(bag), *topics, *(["--wait"] if wait else [])]
    recorder = subprocess.Popen(command,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    ready, _, _ = select.select([recorder.stdout], [], [], 2 * CONNECT_TIMEOUT)  # its start-up, its own wait
    if not ready or not recorder.stdout.readline().startswith(b"recording"):
        stop_processes([recorder])
        message = recorder.stderr.read().decode(errors="replace").strip().splitlines()
        raise RuntimeError(f"the bag recorder did not start: {message[-1] if message else 'no connection'}")
    return recorder


def stop_recorder(recorder: subprocess.Popen) -> None:
    """Stop the recorder as Ctrl-C does: it writes what is still on its way to it, then closes the bag."""
    recorder.send_signal(signal.SIGINT)
    try:
        recorder.wait(timeout=60)
    except subprocess.TimeoutExpired:
        stop_processes([recorder])


def _wait_connected(publishers: list[tuple[object, int]], processes: list[subprocess.Popen]) -> None:
    """Wait until each publisher has its count of subscribers (a node that stops first is an error)."""
    deadline = time.monotonic() + CONNECT_TIMEOUT
    while any(publisher.get_num_connections() < count for publisher, count in publishers):
        for process in processes:
            if process.poll() is not None:
                message = process.stderr.read().decode(errors="replace").strip().splitlines()
                raise RuntimeError(f"a ROS node stopped at start-up: {message[-1] if message else process.args}")
        if time.monotonic() > deadline:
            raise TimeoutError(f"the ROS nodes did not connect within {CONNECT_TIMEOUT:g} s")
        time.sleep(0.1)


@dataclass(frozen=True)
class _RunOrder:
    """One run to send: its ``Run`` message's fields but the robot-independent numbering."""

    request: int
    spec: str
    grasp: str
    correction: bool
    open_motors: list[float]
    open_joints: list[float]


def run_ros_experiment(model: str | os.PathLike[str], grasps: Sequence[tuple[str, str]] | None = None, *,
                       database_specs: Sequence[str] | None = None, bag: str | os.PathLike[str] | None = None,
                       progress: ProgressCallback | None = None, start: bool = True, robots: int = 1):
    """Run ``grasps`` (default: paper 1's ten) through the ROS nodes; the records as
    :func:`synergrasp.experiment.run_experiment` gives them, and each run's :class:`RosRunOutcome` (with correction,
    then without, per grasp). ``start``: start the nodes (else they run already, on the master ``ROS_MASTER_URI``
    names, facing the sim or a robot's drivers). ``robots``: how many robots take runs at once, each the nodes of
    one namespace (:func:`robot_namespaces`); each run is the same whichever robot takes it (the sim is reset for
    every run), so the outcomes do not depend on the count."""
    rospy = import_rospy()
    from synergrasp.ensemble.files import read_mnn
    from synergrasp.experiment.paper1 import PAPER1_GRASPS, experiment_result, training_objects
    from synergrasp.experiment.reach import ReachOptions, reach_scene, reach_start, reach_success

    grasps = tuple(PAPER1_GRASPS if grasps is None else grasps)
    namespaces = robot_namespaces(robots)
    networks = read_mnn(model)
    options = ReachOptions()
    types = message_types()
    with Master() as master:
        processes = start_nodes(Path(model).absolute(), robots) if start else []
        recorder = None
        try:
            rospy.init_node("synergrasp_experiment", disable_signals=True)
            inbox = Inbox()
            subscribe(inbox, ("plan",))
            for namespace in namespaces:
                subscribe(inbox, ("outcome",), namespace)
            requests = publisher("request")
            runs = {namespace: publisher("run", namespace) for namespace in namespaces}
            _wait_connected([(requests, 1), *((runs[n], 3) for n in namespaces)], processes)
            if bag is not None:
                topics = {topic(role, n) for role in TOPICS for n in namespaces}
                recorder = start_recorder(bag, sorted(topics), wait=start)
            base = (int(time.time()) % 2**21) << 10  # this experiment's numbers: 1024 of them, new every second
            orders: list[_RunOrder] = []
            for index, (spec, grasp_type) in enumerate(grasps):
                request = base + index
                requests.publish(types["GraspRequest"](request=request, object=spec, grasp=grasp_type))
                prediction = prediction_of(inbox.take("plan", 0, request, timeout=RUN_TIMEOUT))
                open_motors = reach_start(networks, reach_scene(spec, options), prediction, options)
                open_joints = networks.coupling.joints(open_motors)
                orders += [_RunOrder(request, spec, grasp_type, correction, list(open_motors), list(open_joints))
                           for correction in (True, False)]
            results: dict[int, RosRunOutcome] = {}
            pending, free, waiting = list(enumerate(orders, start=1)), list(namespaces), {}
            while pending or waiting:
                while pending and free:  # each free robot takes the next run
                    count, order = pending.pop(0)
                    namespace = free.pop(0)
                    waiting[base + count] = namespace
                    runs[namespace].publish(types["Run"](
                        run=base + count, request=order.request, object=order.spec, grasp=order.grasp,
                        correction=order.correction, open_motors=order.open_motors,
                        open_joints=order.open_joints, start_time=count * RUN_SPACING))
                outcome = inbox.next("outcome", timeout=RUN_TIMEOUT)
                if outcome is None:
                    raise RuntimeError("the experiment's ROS node was shut down")
                if outcome.run not in waiting:
                    continue  # another experiment's run on the same nodes
                free.append(waiting.pop(outcome.run))
                success, rise = reach_success(np.array(outcome.start_object_position),
                                              np.array(outcome.end_object_position), bool(outcome.object_on_table),
                                              options)
                results[outcome.run] = RosRunOutcome(outcome.palm_error_m, outcome.palm_error_rad,
                                                     outcome.tracking_error_m, success, rise, int(outcome.last_step))
                if progress is not None:
                    progress(len(results), len(orders))
            outcomes = [results[base + count] for count in range(1, len(orders) + 1)]
        finally:
            if recorder is not None:
                stop_recorder(recorder)
            stop_processes(processes)
            if master.own:  # this process's node dies with our master (rospy keeps one node a process)
                rospy.signal_shutdown("experiment over")
    return experiment_result(grasps, outcomes, training_objects(networks, database_specs)), tuple(outcomes)
