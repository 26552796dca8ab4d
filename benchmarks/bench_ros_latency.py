"""Latency over ROS 1 on loopback (issue 16, item 5), on a master of our own with the real nodes as processes:

1. planner request -> plan received: this process publishes a ``GraspRequest`` and waits for the planner node's
   ``GraspPlan`` (as the hand controller receives it), one at a time;
2. command -> state: this process stands in for both controllers of a run (the arm held at home, the hand open) and
   measures from publishing the commands of step k to receiving the sim node's ``ReachState`` of step k + 1 (one
   physics step of the table scene included; the sim's time for that step is measured in one process beside it).

Median and 99th percentile over ``--messages`` each, and the same for a bare message round trip (a ``HandCommand``
echoed by a node of this file), the floor of any two hops.

    python benchmarks/bench_ros_latency.py --model synergrasp-demo/mnn.h5 --messages 1000
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np

from synergrasp.ros.messages import message_types
from synergrasp.ros.nodes import Inbox, publisher, subscribe
from synergrasp.ros.runtime import Master, import_rospy

ECHO = "/synergrasp/bench/echo"
BACK = "/synergrasp/bench/back"


def echo_node() -> None:
    """Publish every HandCommand of ECHO back on BACK."""
    rospy = import_rospy()
    kind = message_types()["HandCommand"]
    rospy.init_node("synergrasp_bench_echo", disable_signals=True)
    back = rospy.Publisher(BACK, kind, queue_size=None, tcp_nodelay=True)  # synchronous, as our publishers
    rospy.Subscriber(ECHO, kind, back.publish, queue_size=1000, tcp_nodelay=True)
    rospy.spin()


def _stats(seconds: list[float]) -> str:
    ms = np.array(seconds) * 1e3
    return f"{np.median(ms):.2f} | {np.percentile(ms, 99):.2f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", required=True, help="model file written by 'synergrasp mnn train'")
    parser.add_argument("--messages", type=int, default=1000)
    parser.add_argument("--echo", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.echo:
        echo_node()
        return
    rospy = import_rospy()
    import mujoco

    from synergrasp.experiment.reach import ArmCommand, ReachOptions, ReachSimulation, reach_scene

    types = message_types()
    spec = "sphere:diameter=0.07"
    with Master() as master:
        nodes = [subprocess.Popen([sys.executable, "-m", "synergrasp", "ros", *command], start_new_session=True)
                 for command in (["planner", "--model", args.model], ["sim"])]
        nodes.append(subprocess.Popen([sys.executable, __file__, "--model", args.model, "--echo"],
                                      start_new_session=True))
        try:
            rospy.init_node("synergrasp_bench", disable_signals=True)
            inbox = Inbox()
            subscribe(inbox, ("plan", "state"))
            requests, runs = publisher("request"), publisher("run")
            arm, hand = publisher("arm_command"), publisher("hand_command")
            echo = rospy.Publisher(ECHO, types["HandCommand"], queue_size=None, tcp_nodelay=True)
            back = Inbox()
            rospy.Subscriber(BACK, types["HandCommand"], back.callback("back"), queue_size=1000, tcp_nodelay=True)
            deadline = time.monotonic() + 60
            while (requests.get_num_connections() < 1 or runs.get_num_connections() < 1
                   or echo.get_num_connections() < 1 or arm.get_num_connections() < 1):
                if time.monotonic() > deadline:
                    raise SystemExit("the nodes did not connect")
                time.sleep(0.1)
            time.sleep(1.0)
            planned = []
            for request in range(1, args.messages + 1):
                start = time.perf_counter()
                requests.publish(types["GraspRequest"](request=request, object=spec, grasp="power"))
                inbox.take("plan", 0, request)
                planned.append(time.perf_counter() - start)
            round_trips = []
            for step in range(args.messages):
                start = time.perf_counter()
                echo.publish(types["HandCommand"](run=0, step=step, motors=[0.0] * 9))
                back.take("back", 0, step)
                round_trips.append(time.perf_counter() - start)
            options = ReachOptions()
            scene = reach_scene(spec, options)
            local = ReachSimulation(scene, options)
            nu, nj_hand = len(scene.hand_servos), len(scene.hand_qpos)
            local.reset(np.zeros(nu), np.zeros(nj_hand))
            runs.publish(types["Run"](run=1, request=1, object=spec, grasp="power", correction=True,
                                      open_motors=[0.0] * nu, open_joints=[0.0] * nj_hand, start_time=1000.0))
            state = inbox.take("state", 1, 0)
            q = list(state.joints.position[:7])
            commanded, stepped = [], []
            zeros = [0.0] * 7
            for step in range(args.messages):
                start = time.perf_counter()
                arm.publish(types["ArmCommand"](run=1, step=step, phase="settle", phase_step=step, q=q, qdot=zeros,
                                                qddot=zeros))
                hand.publish(types["HandCommand"](run=1, step=step, motors=[0.0] * nu))
                inbox.take("state", 1, step + 1)
                commanded.append(time.perf_counter() - start)
                start = time.perf_counter()
                local.apply(ArmCommand(np.array(q), np.zeros(7), np.zeros(7), "settle", step))
                mujoco.mj_step(local.model, local.data)
                stepped.append(time.perf_counter() - start)
        finally:
            for node in nodes:
                node.terminate()
                node.wait(timeout=10)
        print(f"master {master.uri}, {args.messages} messages each")
    print("| path | median [ms] | 99th percentile [ms] |")
    print("| --- | --- | --- |")
    print(f"| planner request -> plan received | {_stats(planned)} |")
    print(f"| command -> state of the next step (one physics step included) | {_stats(commanded)} |")
    print(f"| the physics step alone (one process) | {_stats(stepped)} |")
    print(f"| bare round trip (a message echoed by a node) | {_stats(round_trips)} |")


if __name__ == "__main__":
    main()
