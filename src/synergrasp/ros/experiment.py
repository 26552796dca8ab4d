"""Paper 1's experiment over ROS 1: a master (ours on loopback, or the one ``ROS_MASTER_URI`` names), the four nodes of
:mod:`synergrasp.ros.nodes` as processes, and the ten grasps run through the topics, each with and without the
synergy-space correction, with the records of ``synergrasp experiment`` (:func:`run_ros_experiment`).

Per grasp: a ``GraspRequest`` to the planner, its ``GraspPlan``; per run: a ``Run`` message (the approach posture
from the plan, as ``synergrasp experiment`` takes it), then the nodes go in lock step until the arm controller's
``ArmOutcome``; success is judged from the object's pose and table contact at that last step, as the sim's state
showed them to the arm (the object risen by the lift less the tolerance, off the table). Runs are
:data:`RUN_SPACING` seconds apart in sim time; requests and runs are numbered from a base taken from the clock, so
two experiments against the same running nodes do not mix. ``bag``: every topic
recorded by ``rosbag record`` into a ROS 1 bag.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synergrasp.progress import ProgressCallback
from synergrasp.ros.messages import message_types
from synergrasp.ros.nodes import NODES, TOPICS, Inbox, publisher, subscribe, prediction_of
from synergrasp.ros.runtime import Master, import_rospy

RUN_SPACING = 1000.0
"""[s] of sim time between the starts of two runs (a run lasts about 10 s)."""
RUN_TIMEOUT = 600.0
"""[s] the longest one run may take over the topics."""
CONNECT_TIMEOUT = 60.0
"""[s] the longest the nodes may take to start and connect."""


@dataclass(frozen=True)
class RosRunOutcome:
    """One run over ROS: what the arm controller measured and the sim's last state showed."""

    palm_error_m: float
    palm_error_rad: float
    tracking_error_m: float
    success: bool
    object_rise: float
    steps: int


def start_nodes(model: str | os.PathLike[str]) -> list[subprocess.Popen]:
    """The four nodes, each ``python -m synergrasp ros NODE`` in a process of its own (the master's address from
    this process's environment)."""
    arguments = {"planner": ["--model", str(model)], "hand_controller": ["--model", str(model)],
                 "arm_controller": [], "sim": []}
    return [subprocess.Popen([sys.executable, "-m", "synergrasp", "ros", node, *arguments[node]],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
            for node in NODES]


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


def run_ros_experiment(model: str | os.PathLike[str], grasps: Sequence[tuple[str, str]] | None = None, *,
                       database_specs: Sequence[str] | None = None, bag: str | os.PathLike[str] | None = None,
                       progress: ProgressCallback | None = None, start: bool = True):
    """Run ``grasps`` (default: paper 1's ten) through the ROS nodes; the records as
    :func:`synergrasp.experiment.run_experiment` gives them, and each run's :class:`RosRunOutcome` (with correction,
    then without, per grasp). ``start``: start the nodes (else they run already, on the master ``ROS_MASTER_URI``
    names, facing the sim or a robot's drivers)."""
    rospy = import_rospy()
    from synergrasp.ensemble.files import read_mnn
    from synergrasp.experiment.paper1 import PAPER1_GRASPS, experiment_result, training_objects
    from synergrasp.experiment.reach import ReachOptions, reach_scene, reach_start, reach_success

    grasps = tuple(PAPER1_GRASPS if grasps is None else grasps)
    networks = read_mnn(model)
    options = ReachOptions()
    types = message_types()
    with Master() as master:
        processes = start_nodes(Path(model).absolute()) if start else []
        recorder = None
        try:
            rospy.init_node("synergrasp_experiment", disable_signals=True)
            inbox = Inbox()
            subscribe(inbox, ("plan", "outcome"))
            requests, runs = publisher("request", "GraspRequest"), publisher("run", "Run")
            _wait_connected([(requests, 1), (runs, 3)], processes)
            if bag is not None:
                recorder = subprocess.Popen(["rosbag", "record", "-O", str(bag), *TOPICS.values()],
                                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                            start_new_session=True, env={**os.environ, "ROS_MASTER_URI": master.uri})
                time.sleep(2.0)  # rosbag subscribes to the topics
            outcomes: list[RosRunOutcome] = []
            base = (int(time.time()) % 2**21) << 10  # this experiment's numbers: 1024 of them, new every second
            for index, (spec, grasp_type) in enumerate(grasps):
                request = base + index
                requests.publish(types["GraspRequest"](request=request, object=spec, grasp=grasp_type))
                plan = inbox.take("plan", 0, request, timeout=RUN_TIMEOUT)
                prediction = prediction_of(plan)
                open_motors = reach_start(networks, reach_scene(spec, options), prediction, options)
                open_joints = networks.coupling.joints(open_motors)
                for correction in (True, False):
                    count = len(outcomes) + 1
                    number = base + count
                    inbox.start_run(number)
                    runs.publish(types["Run"](run=number, request=request, object=spec, grasp=grasp_type,
                                              correction=correction, open_motors=list(open_motors),
                                              open_joints=list(open_joints), start_time=count * RUN_SPACING))
                    outcome = inbox.take("outcome", number, 0, timeout=RUN_TIMEOUT)
                    success, rise = reach_success(np.array(outcome.start_object_position),
                                                  np.array(outcome.end_object_position),
                                                  bool(outcome.object_on_table), options)
                    outcomes.append(RosRunOutcome(outcome.palm_error_m, outcome.palm_error_rad,
                                                  outcome.tracking_error_m, success, rise, int(outcome.last_step)))
                    if progress is not None:
                        progress(count, 2 * len(grasps))
        finally:
            if recorder is not None:
                stop_processes([recorder])
            stop_processes(processes)
            if master.own:  # this process's node dies with our master (rospy keeps one node a process)
                rospy.signal_shutdown("experiment over")
    return experiment_result(grasps, outcomes, training_objects(networks, database_specs)), tuple(outcomes)
