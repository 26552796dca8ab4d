"""``synergrasp track FRAMES_DIR --out hand.h5``: fingertips and palm from RGB-D frames of a hand wearing coloured
markers, as a hand demonstration file (paper 1's Kinect step)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from synergrasp.cli.output import print_json
from synergrasp.errors import InvalidParameterError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "track",
        help="fingertips and palm from RGB-D frames of a marked hand, as a hand demonstration file",
        description="Read a frames folder (color/NNNNNN.png, 16-bit depth/NNNNNN.png, intrinsics.json with fx, fy, "
        "cx, cy, width, height and depth_scale [m per unit], scene.json with the grasp's object, family, dimensions, "
        "grasp type, hand length and camera_to_object), or a folder of such folders (one grasp each), find the eight "
        "coloured markers (five fingertips, three on the palm) in every frame, place their centres in 3-D, and write "
        "the hand demonstration file with a confidence per fingertip and for the palm. Grasps with a marker seen in "
        "no frame are left out and named.",
    )
    parser.add_argument("frames", metavar="FRAMES_DIR", help="a frames folder, or a folder of them")
    parser.add_argument("--out", required=True, metavar="HAND.h5", help="hand demonstration file to write")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(handler=run_track)


def run_track(args: argparse.Namespace) -> int:
    from synergrasp.demonstration.tracking import tracked_recording
    from synergrasp.io.demonstration import write_hand_recording

    root = Path(args.frames)
    if not root.is_dir():
        raise InvalidParameterError(f"The frames folder must exist. Got {str(root)!r} instead.")
    folders = [root] if (root / "color").is_dir() else sorted(p for p in root.iterdir() if (p / "color").is_dir())
    if not folders:
        raise InvalidParameterError(f"The frames folder must hold color/ (or folders that do). Got {str(root)!r}.")
    out = Path(args.out)
    recording, left_out = tracked_recording(folders, out.parent.absolute())
    write_hand_recording(out, recording)
    for folder, unseen in left_out.items():
        print(f"synergrasp track: left out {folder}: {', '.join(unseen)} seen in no frame", file=sys.stderr)
    confidence = recording.tracking_confidence
    summary = {"file": str(out), "grasps": len(recording), "left_out": [str(f) for f in left_out],
               "mean_fingertip_confidence": float(confidence[:, :5].mean()),
               "mean_palm_confidence": float(confidence[:, 5].mean())}
    if args.json:
        print_json(summary)
    else:
        print(f"{len(recording)} grasps tracked ({len(left_out)} left out), mean confidence "
              f"{summary['mean_fingertip_confidence']:.2f} (fingertips), {summary['mean_palm_confidence']:.2f} "
              f"(palm); wrote {out}")
    return 0
