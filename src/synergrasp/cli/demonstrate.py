"""``synergrasp demonstrate --out DIR``: synthetic human demonstrations (hand HDF5 + one MVNX per reach)."""

from __future__ import annotations

import argparse



def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("demonstrate", help="synthetic human demonstrations: hand HDF5 + MVNX arm files")
    parser.add_argument("--out", required=True, help="output folder")
    parser.add_argument("--subjects", type=int, default=5, help="number of subjects (default %(default)s)")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default %(default)s)")
    parser.add_argument("--quiet", action="store_true", help="no summary line")
    parser.set_defaults(handler=run_demonstrate)


def run_demonstrate(args: argparse.Namespace) -> int:
    from synergrasp.demonstration.synthetic import synthesize_demonstrations

    path, recording = synthesize_demonstrations(args.out, args.subjects, args.seed)
    if not args.quiet:
        print(f"{len(recording)} hand postures in {path}, {len(recording)} MVNX arm recordings in {args.out}")
    return 0
