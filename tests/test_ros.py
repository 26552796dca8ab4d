"""Paper 1 over ROS 1: a real master on loopback (never a mock), the four nodes as processes, the experiment over the
topics against the in-process experiment grasp by grasp; bags for ROS 2; ROS missing said in one line."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from synergrasp.errors import DependencyError
from synergrasp.ros.runtime import INSTALL, import_rospy


def _ros_or_skip() -> None:
    try:
        import_rospy()
    except DependencyError:
        pytest.skip("ROS 1 is not installed (the README's test command installs it)")


def test_a_ros_command_without_ros_says_how_to_install_it_in_one_line(tmp_path):
    """A process in which rospy cannot be imported (on the system Python, Debian's folder is on the path whatever
    ``SYNERGRASP_ROS_PYTHONPATH`` says, so the import is blocked instead)."""
    blocked = "import sys; sys.modules['rospy'] = None; from synergrasp.cli import main; sys.exit(main(['ros', 'sim']))"
    environment = {**os.environ, "SYNERGRASP_ROS_PYTHONPATH": str(tmp_path / "nowhere")}
    done = subprocess.run([sys.executable, "-c", blocked], capture_output=True, text=True, env=environment,
                          timeout=120, cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.strip() == f"synergrasp ros: error: ROS 1 is not installed; on Debian 12: {INSTALL}"


def test_our_messages_round_trip_through_a_ros1_bag_and_its_ros2_and_mcap_exports(tmp_path, capsys):
    """Messages of our genpy-built types and standard ones, written to a ROS 1 bag by rosbag, exported by
    ``synergrasp ros export`` and read back by rosbags with the definitions the exported bag carries."""
    _ros_or_skip()
    rospy = import_rospy()
    import rosbag
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg
    from sensor_msgs.msg import JointState

    from synergrasp.cli import main
    from synergrasp.ros.messages import message_types, pose_message

    types = message_types()
    rng = np.random.default_rng(0)
    written = []
    with rosbag.Bag(str(tmp_path / "run.bag"), "w") as bag:
        for step in range(5):
            state = types["ReachState"](run=3, step=step, contact_force=float(rng.normal()),
                                        object_on_table=bool(step % 2))
            state.joints = JointState(name=["a1", "a2"], position=list(rng.normal(size=2)), velocity=[0.0, 1.0],
                                      effort=[2.0, 3.0])
            state.object = pose_message(rng.normal(size=3), [1.0, 0.0, 0.0, 0.0])
            bag.write("/synergrasp/state", state, t=rospy.Time(1000 + step))
            bag.write("/joint_states", state.joints, t=rospy.Time(1000 + step))
            written.append(state)
    for kind in ("ros2", "mcap"):
        out = tmp_path / f"run_{kind}"
        assert main(["ros", "export", str(tmp_path / "run.bag"), "--to", kind, "--out", str(out)]) == 0
        assert capsys.readouterr().out.strip() == f"{out}: 10 messages"
        typestore = get_typestore(Stores.ROS2_HUMBLE)
        states = []
        with Reader(out) as reader:
            assert reader.connections[0].msgtype in ("synergrasp_msgs/msg/ReachState", "sensor_msgs/msg/JointState")
            for connection in reader.connections:
                if connection.msgtype not in typestore.types:
                    typestore.register(get_types_from_msg(connection.msgdef.data.split("=" * 80)[0],
                                                          connection.msgtype))
            for connection, stamp, raw in reader.messages():
                if connection.topic == "/synergrasp/state":
                    states.append((stamp, typestore.deserialize_cdr(raw, connection.msgtype)))
        assert [stamp for stamp, _ in states] == [(1000 + k) * 10**9 for k in range(5)]
        for (_, read), state in zip(states, written):
            assert (read.run, read.step, read.object_on_table) == (3, state.step, state.object_on_table)
            assert read.contact_force == state.contact_force
            np.testing.assert_array_equal(read.joints.position, state.joints.position)
            assert read.object.position.z == state.object.position.z
    assert main(["ros", "export", str(tmp_path / "run.bag"), "--to", "mcap", "--out", str(tmp_path / "run_mcap")]) == 2
    assert "exists" in capsys.readouterr().err


def test_a_master_of_our_own_starts_on_loopback_and_stops(monkeypatch):
    _ros_or_skip()
    from synergrasp.ros.runtime import Master, master_online

    monkeypatch.delenv("ROS_MASTER_URI", raising=False)
    with Master() as master:
        assert master.own and master.uri.startswith("http://127.0.0.1:") and master_online(master.uri)
        process = master.process
    assert process.poll() is not None and not master_online(master.uri)


# Publishes ``argv[1]`` states on robot1's topic and as many joint states, as fast as it can, once the recorder is
# connected to both.
_PUBLISHER = """
import sys
from synergrasp.ros.messages import message_types
from synergrasp.ros.nodes import publisher
from synergrasp.ros.runtime import import_rospy
rospy, State = import_rospy(), message_types()["ReachState"]
from sensor_msgs.msg import JointState
rospy.init_node("synergrasp_test_publisher", disable_signals=True)
states, joints = publisher("state", "robot1"), publisher("joint_states", data_class=JointState)
while states.get_num_connections() < 1 or joints.get_num_connections() < 1:
    rospy.sleep(0.02)
for step in range(int(sys.argv[1])):
    state = State(run=3, step=step, contact_force=0.5 * step)
    state.joints = JointState(name=["a", "b"], position=[step, -step])
    states.publish(state)
    joints.publish(state.joints)
"""


def test_the_recorder_keeps_every_message_of_a_publisher_faster_than_it_and_closes_the_bag(tmp_path, monkeypatch):
    """20,000 messages published back to back on two topics (one of our genpy-built types, one standard) by a
    publisher that connects after the recorder started: every one is in the bag, in order, with its content, and
    the bag is at its path only once closed."""
    _ros_or_skip()
    from synergrasp.ros.experiment import start_recorder, stop_recorder
    from synergrasp.ros.recorder import partial_path
    from synergrasp.ros.runtime import Master

    monkeypatch.delenv("ROS_MASTER_URI", raising=False)
    bag, count = tmp_path / "fast.bag", 10_000
    with Master():
        recorder = start_recorder(bag, ["/joint_states", "/robot1/synergrasp/state"], wait=False)
        try:
            assert partial_path(bag).exists() and not bag.exists()
            subprocess.run([sys.executable, "-c", _PUBLISHER, str(count)], check=True, timeout=300)
        finally:
            stop_recorder(recorder)
    assert recorder.returncode == 0 and recorder.stdout.read().decode().strip() == f"{bag}: {2 * count} messages"
    assert bag.exists() and not partial_path(bag).exists()
    import rosbag

    with rosbag.Bag(str(bag)) as recorded:
        states = [m for _, m, _ in recorded.read_messages(topics=["/robot1/synergrasp/state"])]
        joints = [m for _, m, _ in recorded.read_messages(topics=["/joint_states"])]
    assert [s.step for s in states] == list(range(count)) == [int(j.position[0]) for j in joints]
    assert [s.contact_force for s in states] == [0.5 * k for k in range(count)]
    assert all(list(s.joints.position) == [k, -k] for k, s in enumerate(states))


@pytest.fixture(scope="module")
def model_file(tmp_path_factory) -> Path:
    """A model of three networks trained on the synthetic robot grasp database."""
    from synergrasp.ensemble import HandCoupling, train_grasp_networks
    from synergrasp.ensemble.files import write_mnn
    from synergrasp.robots import load_robot

    from _mnn_data import synthetic_robot_grasps

    model = tmp_path_factory.mktemp("ros_model") / "mnn.h5"
    coupling = HandCoupling.from_robot(load_robot("schunk_svh"))
    write_mnn(model, train_grasp_networks(synthetic_robot_grasps(), coupling, 3))
    return model


# A ROS client in a process of its own (rospy keeps one node a process, and the experiment test's ends with it):
# asks the planner for a plan, starts a run on robot1 and prints the plan and the sim's first state.
_CLIENT = """
import json, sys
from synergrasp.ros.messages import message_types
from synergrasp.ros.nodes import Inbox, publisher, subscribe
from synergrasp.ros.runtime import import_rospy
rospy, types = import_rospy(), message_types()
rospy.init_node("synergrasp_test_client", disable_signals=True)
inbox = Inbox()
subscribe(inbox, ("plan",))
subscribe(inbox, ("state",), "robot1")
requests, runs = publisher("request"), publisher("run", "robot1")
while requests.get_num_connections() < 1 or runs.get_num_connections() < 3:
    rospy.sleep(0.1)
requests.publish(types["GraspRequest"](request=7, object="sphere:diameter=0.06", grasp="power"))
plan = inbox.take("plan", 0, 7, timeout=60)
runs.publish(types["Run"](run=5, request=7, object="sphere:diameter=0.06", grasp="power", correction=True,
                          open_motors=[0.0] * len(plan.motors), open_joints=[0.0] * int(sys.argv[1]),
                          start_time=1000.0))
state = inbox.take("state", 5, 0, timeout=60)
print(json.dumps({"motors": len(plan.motors), "synergies": len(plan.hand_synergies), "run": state.run,
                  "stamp": state.header.stamp.to_sec(), "arm": list(state.joints.position[:7])}))
"""


def test_roslaunch_starts_the_written_package_s_nodes_in_a_robot_namespace(tmp_path, model_file, capsys):
    """``ros package`` writes a package roslaunch finds on ROS_PACKAGE_PATH; its paper1.launch starts the planner
    and robot1's nodes on our master: the planner answers a request, robot1's sim answers a run with its state at
    the run's start time, its arm at the home posture."""
    _ros_or_skip()
    import json
    import signal
    import xml.etree.ElementTree as ElementTree

    from synergrasp.cli import main
    from synergrasp.experiment.reach import ReachOptions, reach_scene
    from synergrasp.ros.runtime import Master

    assert main(["ros", "package", str(tmp_path)]) == 0
    package = Path(capsys.readouterr().out.strip())
    assert package == tmp_path / "synergrasp_ros"
    assert ElementTree.parse(package / "package.xml").getroot().findtext("name") == "synergrasp_ros"
    assert os.access(package / "nodes" / "synergrasp_node", os.X_OK)
    assert main(["ros", "package", str(tmp_path)]) == 2 and "exists" in capsys.readouterr().err
    scene = reach_scene("sphere:diameter=0.06", ReachOptions())
    with Master(use_existing=False) as master:
        environment = {**os.environ, "ROS_MASTER_URI": master.uri, "ROS_PACKAGE_PATH": str(tmp_path),
                       "ROS_HOME": str(tmp_path / "home")}
        launch = subprocess.Popen(["roslaunch", "--wait", "synergrasp_ros", "paper1.launch",
                                   f"model:={model_file}", "robot:=robot1"], env=environment,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        try:
            client = subprocess.run([sys.executable, "-c", _CLIENT, str(len(scene.hand_qpos))], env=environment,
                                    capture_output=True, text=True, timeout=180)
        finally:
            launch.send_signal(signal.SIGINT)  # roslaunch stops its nodes
            launch.wait(timeout=60)
    assert client.returncode == 0, client.stderr[-2000:]
    answer = json.loads(client.stdout.strip().splitlines()[-1])
    assert (answer["motors"], answer["synergies"], answer["run"]) == (len(scene.hand_servos), 3, 5)
    assert answer["stamp"] == 1000.0
    home = scene.robot.home[[scene.robot.joint_index(name) for name in scene.arm_joints]]
    np.testing.assert_allclose(answer["arm"], home, atol=1e-12)


@pytest.mark.slow
def test_the_experiment_over_ros_gives_the_in_process_outcomes_grasp_by_grasp(model_file, monkeypatch):
    """Paper 1's ten grasps (twenty runs) through a real master, the planner and two robots' nodes as processes, in
    lock step: every outcome equals ``run_experiment``'s, the physics to the bit (the palm's angle error to
    1e-9 rad: the palm pose travels as a quaternion)."""
    _ros_or_skip()
    from synergrasp.ensemble.files import read_mnn
    from synergrasp.experiment import PAPER1_GRASPS, run_experiment
    from synergrasp.ros.experiment import run_ros_experiment

    monkeypatch.delenv("ROS_MASTER_URI", raising=False)
    expected = run_experiment(read_mnn(model_file), PAPER1_GRASPS, workers=2)
    over_ros, runs = run_ros_experiment(model_file, PAPER1_GRASPS, robots=2)
    assert len(runs) == 20 and all(run.steps > 1000 for run in runs)
    assert len(over_ros.grasps) == len(expected.grasps) == 10
    for ours, theirs in zip(over_ros.grasps, expected.grasps):
        assert (ours.object, ours.grasp, ours.seen_in_training) == (theirs.object, theirs.grasp,
                                                                     theirs.seen_in_training)
        assert (ours.success, ours.success_without_correction) == (theirs.success, theirs.success_without_correction)
        assert (ours.object_rise, ours.object_rise_without_correction, ours.palm_error_m) == (
            theirs.object_rise, theirs.object_rise_without_correction, theirs.palm_error_m)
        assert ours.palm_error_rad == pytest.approx(theirs.palm_error_rad, abs=1e-9)


# The first of paper 1's grasps over ROS with a bag, in a process of its own (rospy keeps one node a process, and
# the ten-grasp test's ends with its master); prints each run's last step.
_ONE_RECORDED_GRASP = """
import sys
from synergrasp.experiment import PAPER1_GRASPS
from synergrasp.ros.experiment import run_ros_experiment
_, runs = run_ros_experiment(sys.argv[1], PAPER1_GRASPS[:1], bag=sys.argv[2])
print(" ".join(str(run.steps) for run in runs))
"""


@pytest.mark.slow
def test_a_recorded_grasp_has_every_message_of_its_runs_in_the_bag(tmp_path, model_file, monkeypatch):
    """One grasp (two runs) over one robot with ``--bag``: every run's outcome, and a state, joint state and clock
    tick per step and an arm command per step but the last, are in the bag (the ten grasps were recorded so too,
    dropping nothing, in 12.6 min instead of 9.6: the recording is tested here alone to keep CI short)."""
    _ros_or_skip()
    import rosbag

    monkeypatch.delenv("ROS_MASTER_URI", raising=False)
    bag = tmp_path / "experiment.bag"
    done = subprocess.run([sys.executable, "-c", _ONE_RECORDED_GRASP, str(model_file), str(bag)],
                          capture_output=True, text=True, timeout=900, check=True)
    steps = [int(step) for step in done.stdout.split()]
    with rosbag.Bag(str(bag)) as recorded:
        outcomes = [message for _, message, _ in recorded.read_messages(topics=["/synergrasp/arm/outcome"])]
        counts = {name: recorded.get_message_count([name]) for name in (
            "/synergrasp/state", "/joint_states", "/clock", "/synergrasp/arm/command", "/synergrasp/run",
            "/synergrasp/grasp_request", "/synergrasp/grasp_plan")}
    assert [o.last_step for o in sorted(outcomes, key=lambda o: o.run)] == steps and len(steps) == 2
    states = sum(step + 1 for step in steps)  # a state per step and one for the step the outcome answers
    assert counts == {"/synergrasp/state": states, "/joint_states": states, "/clock": states,
                      "/synergrasp/arm/command": states - len(steps), "/synergrasp/run": 2,
                      "/synergrasp/grasp_request": 1, "/synergrasp/grasp_plan": 1}
