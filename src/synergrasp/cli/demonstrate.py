"""``synergrasp demonstrate --out DIR``: synthetic human demonstrations (hand HDF5 + one MVNX per reach, and with
``--rgbd`` the RGB-D frames of each grasp)."""

from __future__ import annotations

import argparse

def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("demonstrate", help="synthetic human demonstrations: hand HDF5 + MVNX arm files")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--subjects", type=int, default=5, help="number of subjects (default %(default)s)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default %(default)s)")
    parser.add_argument("--demonstrations", type=int, default=None, metavar="N",
                        help="keep only the first N demonstrations of the plan (default: all)")
    parser.add_argument("--rgbd", action="store_true",
                        help="also render each grasp as RGB-D frames of the hand wearing coloured markers "
                        "(DIR/rgbd/NNN: color/, depth/, intrinsics.json, scene.json with the truth), for synergrasp "
                        "track")
    parser.add_argument("--quiet", action="store_true", help="no summary line")
    parser.set_defaults(handler=run_demonstrate)


def run_demonstrate(args: argparse.Namespace) -> int:
    from synergrasp.demonstration.synthetic import synthesize_demonstrations

    path, recording = synthesize_demonstrations(args.out, args.subjects, args.seed, args.demonstrations, rgbd=args.rgbd)
    if not args.quiet:
        frames = f", {len(recording)} RGB-D frames folders in {args.out}/rgbd" if args.rgbd else ""
        print(f"{len(recording)} hand postures in {path}, {len(recording)} MVNX arm recordings in {args.out}{frames}")
    return 0
