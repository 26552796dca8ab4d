"""``synergrasp ros``: paper 1's reach-to-grasp as ROS 1 nodes, the experiment over a real master, bags for ROS 2."""

from __future__ import annotations

import argparse

from synergrasp.cli.output import progress
from synergrasp.errors import InvalidParameterError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "ros", help="paper 1's planner, controllers and robot as ROS 1 nodes; the experiment over them; bag export",
        description="ROS 1 (Debian's ros-core and python3-rospy; docs/ros.md has the topics and message layouts). "
        "'ros experiment MODEL' starts a master on loopback (or uses ROS_MASTER_URI), the planner and each robot's "
        "nodes, and runs paper 1's ten grasps over the topics, with the records of 'synergrasp experiment'. "
        "'ros NODE' runs one node; 'ros package' writes them as a package for roslaunch.")
    commands = parser.add_subparsers(dest="ros_command", metavar="NODE|experiment|record|package|export",
                                     required=True)
    for node, help_text in (("planner", "the networks: grasp requests -> synergy coefficients and palm pose"),
                            ("hand_controller", "the synergy-space closing on the measured efforts"),
                            ("arm_controller", "the reach's phases and the CLIK along the planned path"),
                            ("sim", "the MuJoCo LWR 4+ and SVH as the robot, in lock step with /clock")):
        node_parser = commands.add_parser(node, help=help_text)
        if node in ("planner", "hand_controller"):
            node_parser.add_argument("--model", required=True, help="model file written by 'synergrasp mnn train'")
        node_parser.add_argument("remappings", nargs="*", metavar="NAME:=VALUE",
                                 help="ROS remapping arguments, as rosrun takes them: __ns:=/robot1 puts the node in "
                                 "a robot's namespace, synergrasp/state:=/lwr/state renames a topic")
        node_parser.set_defaults(handler=run_node, node=node)
    experiment = commands.add_parser("experiment", help="paper 1's ten grasps over the ROS nodes")
    experiment.add_argument("model", help="model file written by 'synergrasp mnn train'")
    experiment.add_argument("--grasps", metavar="ROBOT_GRASPS.h5",
                            help="the robot grasp file the model was trained on (tells which objects were seen)")
    experiment.add_argument("--bag", metavar="FILE.bag", help="record every topic into this ROS 1 bag")
    experiment.add_argument("--robots", type=int, default=1,
                            help="robots taking runs at once, each its nodes in a namespace robot1, robot2... "
                            "(the outcomes are the same; default 1)")
    experiment.add_argument("--json", action="store_true")
    experiment.add_argument("--quiet", action="store_true", help="no progress bar")
    experiment.set_defaults(handler=run_experiment)
    record = commands.add_parser(
        "record", help="record topics into a ROS 1 bag, dropping nothing (Ctrl-C stops)",
        description="Subscribes to each TOPIC with no queue limit and writes the messages' bytes as they came into "
        "FILE.bag.partial, renamed to FILE.bag when stopped (Ctrl-C or SIGTERM) and the topics have gone quiet. "
        "Prints 'recording ...' once connected to every publisher the master lists.")
    record.add_argument("bag", metavar="FILE.bag")
    record.add_argument("topics", nargs="+", metavar="TOPIC", help="topic names (relative ones in the root namespace)")
    record.add_argument("--wait", action="store_true", help="start only once every topic has a publisher")
    record.set_defaults(handler=run_record)
    package = commands.add_parser("package", help="write the nodes as a ROS package for roslaunch (no catkin)",
                                  description="Writes FOLDER/synergrasp_ros: package.xml, the node executable (this "
                                  "Python) and launch/paper1.launch, launch/robot.launch. Then: "
                                  "ROS_PACKAGE_PATH=FOLDER roslaunch synergrasp_ros paper1.launch model:=/abs/mnn.h5")
    package.add_argument("folder", help="an existing folder (e.g. a folder on ROS_PACKAGE_PATH)")
    package.set_defaults(handler=run_package)
    export = commands.add_parser("export", help="a ROS 1 bag as a ROS 2 bag or an MCAP file (rosbags)")
    export.add_argument("source", metavar="BAG", help="ROS 1 bag")
    export.add_argument("--to", choices=("ros2", "mcap"), required=True)
    export.add_argument("--out", required=True, help="the ROS 2 bag folder, or the .mcap file")
    export.set_defaults(handler=run_export)


def run_node(args: argparse.Namespace) -> int:
    """One node; rospy reads the remapping arguments from the process's own command line."""
    from synergrasp.ros import nodes

    bad = [argument for argument in args.remappings if ":=" not in argument]
    if bad:
        raise InvalidParameterError(f"unrecognized argument {bad[0]!r}: a remapping is NAME:=VALUE")

    runner = {"planner": lambda: nodes.run_planner(args.model), "arm_controller": nodes.run_arm_controller,
              "hand_controller": lambda: nodes.run_hand_controller(args.model), "sim": nodes.run_sim}[args.node]
    runner()
    return 0


def run_experiment(args: argparse.Namespace) -> int:
    from synergrasp.cli.experiment import database_specs, print_experiment
    from synergrasp.experiment import PAPER1_GRASPS
    from synergrasp.ros.experiment import run_ros_experiment

    with progress("ros experiment", 2 * len(PAPER1_GRASPS), quiet=args.quiet or args.json) as bar:
        result, _ = run_ros_experiment(args.model, PAPER1_GRASPS, database_specs=database_specs(args.grasps),
                                       bag=args.bag, progress=bar, robots=args.robots)
    print_experiment(result, args.json)
    return 0


def run_export(args: argparse.Namespace) -> int:
    from synergrasp.ros.bags import export_bag

    count = export_bag(args.source, args.out, args.to)
    print(f"{args.out}: {count} messages")
    return 0


def run_record(args: argparse.Namespace) -> int:
    from synergrasp.ros.recorder import record

    topics = [name if name.startswith("/") else f"/{name}" for name in args.topics]
    count = record(args.bag, topics, wait_for_publishers=args.wait,
                   ready=lambda: print(f"recording {len(topics)} topics into {args.bag}", flush=True))
    print(f"{args.bag}: {count} messages")
    return 0


def run_package(args: argparse.Namespace) -> int:
    from synergrasp.ros.package import write_package

    print(write_package(args.folder))
    return 0
