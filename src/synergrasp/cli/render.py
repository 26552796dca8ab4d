"""``synergrasp render``: an offscreen picture of a hand, optionally with an object or a stored grasp."""

from __future__ import annotations

import argparse

import numpy as np

from synergrasp.cli.output import add_sidecar_argument, require_png
from synergrasp.errors import InvalidParameterError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "render",
        help="render a hand (and object, or a stored grasp) offscreen to a PNG",
        description="Render a hand with MuJoCo's offscreen renderer (EGL unless MUJOCO_GL says otherwise). "
        "The camera frames hand and object by itself.",
    )
    parser.add_argument("--hand", help="built-in hand name, MJCF path or menagerie:NAME[/ENTRY] "
                        "(default: the grasp file's hand)")
    add_sidecar_argument(parser)
    parser.add_argument("--object", help="built-in object, spec (sphere:diameter=0.06) or mesh path")
    parser.add_argument("--joints", type=float, nargs="+", metavar="Q",
                        help="joint values [rad], all joints in MJCF order, or the actuated ones only")
    parser.add_argument("--grasps", metavar="FILE", help="grasp file (HDF5) to take the pose from")
    parser.add_argument("--index", type=int, default=0, help="row of --grasps to render (default %(default)s)")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--azimuth", type=float, default=135.0, help="camera azimuth [deg]")
    parser.add_argument("--elevation", type=float, default=-25.0, help="camera elevation [deg]")
    parser.add_argument("--frames", action="store_true",
                        help="draw what the tool takes from the model and sidecar: the palm frame (x red, y green, "
                        "z blue), the approach axis (yellow), fingertip (magenta) and contact (cyan) sites")
    parser.add_argument("--out", required=True, metavar="FILE.png")
    parser.set_defaults(handler=run_render)


def run_render(args: argparse.Namespace) -> int:
    from synergrasp.io import read_grasps
    from synergrasp.objects import get_object
    from synergrasp.robots import load_robot
    from synergrasp.sim.render import render_grasp, save_png

    require_png("out", args.out)
    base_position = base_rotation = joints = None
    hand_name, object_name = args.hand, args.object
    if args.grasps:
        grasps = read_grasps(args.grasps)
        if not 0 <= args.index < len(grasps):
            raise InvalidParameterError(
                f"The '--index' parameter must be in [0, {len(grasps) - 1}] for {args.grasps}. Got {args.index} instead."
            )
        hand_name = hand_name or grasps.hand
        object_name = object_name or grasps.object
        base_position = grasps.position[args.index]
        base_rotation = grasps.rotation[args.index]
        joints = grasps.joints[args.index]
    if hand_name is None:
        raise InvalidParameterError("The '--hand' parameter is required without --grasps.")
    hand = load_robot(hand_name)
    obj = get_object(object_name) if object_name else None
    if args.joints is not None:
        values = np.asarray(args.joints, dtype=np.float64)
        if values.shape == (hand.na,) and hand.na != hand.nj:
            values = hand.joints_from_actuated(values)
        if values.shape != (hand.nj,):
            raise InvalidParameterError(
                f"The '--joints' parameter must have {hand.nj} values (every joint) or {hand.na} (actuated). "
                f"Got {values.size} instead."
            )
        joints = values
    image = render_grasp(hand, obj, joints, base_position=base_position, base_rotation=base_rotation,
                         width=args.width, height=args.height, azimuth=args.azimuth, elevation=args.elevation,
                         frames=args.frames)
    path = save_png(image, args.out)
    print(path)
    return 0
