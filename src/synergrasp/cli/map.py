"""``synergrasp map DIR --hand schunk_svh --arm kuka_lwr4 --out robot_grasps.h5``: the robot grasp database."""

from __future__ import annotations

import argparse

import numpy as np

from synergrasp.cli.output import add_sidecar_argument, print_json, progress


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("map", help="map human demonstrations onto a robot hand and arm")
    parser.add_argument("directory", help="folder written by 'synergrasp demonstrate' (hand_demonstrations.h5 + MVNX)")
    parser.add_argument("--hand", default="schunk_svh")
    add_sidecar_argument(parser)
    parser.add_argument("--arm", default="kuka_lwr4")
    parser.add_argument("--out", required=True, help="robot grasp file (.h5)")
    parser.add_argument("--workers", type=int, default=None, help="processes placing the grasps (default: all cores)")
    parser.add_argument("--json", action="store_true", help="print the mean errors as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    parser.set_defaults(handler=run_map)


def run_map(args: argparse.Namespace) -> int:
    from synergrasp.io.robot_grasps import write_robot_grasps
    from synergrasp.mapping.demonstrations import map_demonstrations

    with progress("grasps placed", 0, quiet=args.quiet or args.json) as bar:
        grasps = map_demonstrations(args.directory, args.hand, args.arm, workers=args.workers, progress=bar)
    write_robot_grasps(args.out, grasps)
    held = grasps.columns["physics_hold"]
    errors = {name: float(np.mean(value)) for name, value in grasps.columns.items() if name.endswith("error")
              or "_error_" in name}
    if args.json:
        print_json({"grasps": len(grasps), "physics_hold": int(held.sum()), "mean_errors": errors})
    else:
        print(f"{len(grasps)} grasps mapped to {args.out}; {int(held.sum())} hold in physics once placed")
        for name, value in errors.items():
            print(f"  mean {name}: {value:.4g}")
    return 0
