"""``synergrasp robots``: the built-in robots."""

from __future__ import annotations

import argparse

from synergrasp.cli.output import print_json, print_table


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("robots", help="list the built-in hands and arms")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.set_defaults(handler=run_robots)


def robot_summary(name: str) -> dict:
    from synergrasp.robots import load_robot

    """Name, kind, joints, actuators and MJCF path of a built-in robot, as plain data."""
    model = load_robot(name)
    return {
        "name": name,
        "kind": model.kind,
        "joints": model.nj,
        "actuators": len(model.actuator_names),
        "joint_names": list(model.joint_names),
        "actuator_names": list(model.actuator_names),
        "mjcf": str(model.mjcf_path),
        "description": model.description,
    }


def run_robots(args: argparse.Namespace) -> int:
    from synergrasp.robots import builtin_robot_names

    summaries = [robot_summary(name) for name in builtin_robot_names()]
    if args.json:
        print_json(summaries)
    else:
        print_table(
            [(s["name"], s["kind"], s["joints"], s["actuators"], s["mjcf"]) for s in summaries],
            ("name", "kind", "joints", "actuators", "mjcf"),
        )
    return 0
