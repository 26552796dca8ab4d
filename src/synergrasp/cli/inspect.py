"""``synergrasp inspect FILE``: what a recording holds (MVNX: version, frames by type, frame rate, duration, segments,
finger segments; hand HDF5: grasps)."""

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
    """A recording's summary as plain data (MVNX: version, frames by type, duration [s], segments, fingers)."""
    from synergrasp.demonstration.mvnx import MOTION_FRAME, read_mvnx
    from synergrasp.io.demonstration import read_hand_recording

    if Path(path).suffix.lower() == ".mvnx":
        rec = read_mvnx(path)
        return {"format": "mvnx", "mvnx_version": rec.version, "mvn_version": rec.software, "frames": rec.frames,
                "frame_types": {MOTION_FRAME: rec.frames, **rec.calibration},
                "calibration_frames_skipped": sum(rec.calibration.values()), "frame_rate": rec.frame_rate,
                "duration": rec.duration, "segments": list(rec.segments),
                "finger_segments": {hand: list(track.segments) for hand, track in rec.fingers.items()},
                "subject": rec.subject, "comment": rec.comment}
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
