"""``synergrasp inspect FILE``: what a recording holds (MVNX: frames, frame rate, segments; hand HDF5: grasps)."""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from synergrasp.cli.output import print_json


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("inspect", help="what a recording (MVNX or hand demonstration HDF5) holds")
    parser.add_argument("file", help="an .mvnx arm recording or a hand demonstration .h5 file")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.set_defaults(handler=run_inspect)


def summary(path: str) -> dict:
    from synergrasp.demonstration.mvnx import read_mvnx
    from synergrasp.io.demonstration import read_hand_recording

    """A recording's summary as plain data."""
    if Path(path).suffix.lower() == ".mvnx":
        rec = read_mvnx(path)
        return {"format": "mvnx", "frames": rec.frames, "frame_rate": rec.frame_rate, "segments": list(rec.segments),
                "duration": float(rec.time[-1] - rec.time[0]) / 1000.0, "subject": rec.subject, "comment": rec.comment}
    rec = read_hand_recording(path)
    return {"format": "hand_demonstrations", "grasps": len(rec), "subjects": sorted(set(rec.subject.tolist())),
            "grasp_types": dict(Counter(rec.grasp_type)), "object_families": dict(Counter(rec.object_family))}


def run_inspect(args: argparse.Namespace) -> int:
    data = summary(args.file)
    if args.json:
        print_json(data)
    else:
        for key, value in data.items():
            print(f"{key}: {value}")
    return 0
