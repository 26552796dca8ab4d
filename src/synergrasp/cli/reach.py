"""``synergrasp reach``: one reach-to-grasp of paper 1 in MuJoCo (LWR 4+ with the SVH at a table)."""

from __future__ import annotations

import argparse

from synergrasp.cli.output import print_json, require_png


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "reach",
        help="reach, grasp, lift and hold one object with the LWR 4+ and the SVH in MuJoCo (paper 1)",
        description="The networks give the palm pose and the hand synergies for the object; the arm follows a "
        "straight quintic path to a pre-grasp and then to the grasp by CLIK (stopping where the hand first touches "
        "the object), the hand closes in the synergy subspace with per-motor effort thresholds (or, with "
        "--no-correction, straight to the networks' motor target), then the palm lifts 10 cm and holds 2 s.",
    )
    parser.add_argument("model", help="model file written by 'synergrasp mnn train'")
    parser.add_argument("--object", required=True, help="object spec, e.g. cylinder:diameter=0.05,height=0.2")
    parser.add_argument("--grasp", required=True, help="grasp type: power, precision (sphere, cylinder), lateral (box)")
    parser.add_argument("--no-correction", action="store_true",
                        help="close straight to the networks' motor target instead of the synergy-space control")
    parser.add_argument("--render", metavar="FILE.png", help="write a picture of the final state")
    parser.add_argument("--json", action="store_true")
    parser.set_defaults(handler=run_reach_command)


def run_reach_command(args: argparse.Namespace) -> int:
    from synergrasp.ensemble import grasp_type_bit
    from synergrasp.experiment import reach_to_grasp
    from synergrasp.ensemble.files import read_mnn
    from synergrasp.objects import parse_spec

    require_png("render", args.render)
    parse_spec(args.object)  # bad specs fail before the model is read
    grasp_type_bit(args.object.partition(":")[0].strip(), args.grasp)
    networks = read_mnn(args.model)
    result = reach_to_grasp(networks, args.object, args.grasp, correction=not args.no_correction, render=args.render)
    record = {"object": result.object, "grasp": result.grasp, "correction": result.correction,
              "success": result.success, "object_rise": result.object_rise, "palm_error_m": result.palm_error_m,
              "palm_error_rad": result.palm_error_rad, "tracking_error_m": result.tracking_error_m,
              "motors": dict(zip(result.motor_names, result.motors)),
              "target_motors": dict(zip(result.motor_names, result.target_motors)),
              "stopped_motors": [n for n, s in zip(result.motor_names, result.stopped) if s]}
    if args.render:
        record["render"] = args.render
    if args.json:
        print_json(record)
        return 0
    verdict = "held" if result.success else "not held"
    print(f"{args.grasp} grasp of {args.object}: {verdict} (object rose {result.object_rise * 100:.1f} cm)")
    print(f"  palm error on arrival: {result.palm_error_m * 1000:.1f} mm, {result.palm_error_rad:.4f} rad")
    print(f"  stopped motors: {', '.join(record['stopped_motors']) or 'none'}")
    if args.render:
        print(f"  wrote {args.render}")
    return 0
