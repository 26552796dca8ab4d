"""``synergrasp validate``: physics validation of a grasp file (close in MuJoCo, gravity from 6 directions)."""

from __future__ import annotations

import argparse
import sys

import numpy as np

from synergrasp.cli.output import add_sidecar_argument, print_json, progress
from synergrasp.errors import InvalidParameterError


def register(subparsers: argparse._SubParsersAction) -> None:
    # no MuJoCo: the defaults the help quotes
    from synergrasp.sim.options import BENCHMARK_SQUEEZE, PROTOCOLS, ValidationOptions

    defaults = ValidationOptions()
    parser = subparsers.add_parser(
        "validate",
        help="execute grasps in MuJoCo and test them under gravity; write the success column",
        description="Place the hand at each grasp (backed off along its approach, fingers opened), approach and close "
        "to the grasp while the object is held, release it, squeeze it with force-limited actuators (Barrett: "
        "TorqueSwitch) and let it settle in the hand (Barrett: joints then locked, its drives are not "
        "back-drivable), then apply gravity along +-x, +-y, +-z of the object frame for --test-time seconds each. A grasp succeeds when the object stays within --max-translation and "
        "--max-rotation of its pose relative to the hand. Writes the 'success' column into FILE (atomically) or "
        "into a copy (--out).",
    )
    parser.add_argument("file", metavar="FILE", help="grasp file (HDF5)")
    parser.add_argument("--out", metavar="COPY.h5", help="write the validated copy here instead of into FILE")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    parser.add_argument("--hand", help="built-in hand name, MJCF path or menagerie:NAME[/ENTRY] "
                        "(default: the file's hand)")
    add_sidecar_argument(parser)
    parser.add_argument("--object", help="built-in object, spec or mesh path (default: the file's object)")
    parser.add_argument("--friction", type=float,
                        help=f"object friction coefficient (default {defaults.friction:g})")
    parser.add_argument("--mass", type=float,
                        help=f"object mass [kg] (default: from density {defaults.density:g} kg/m^3)")
    parser.add_argument("--condim", type=int, choices=(3, 4, 6),
                        help=f"contact dimensionality (default {defaults.condim})")
    parser.add_argument("--test-time", type=float,
                        help=f"seconds of gravity per direction (default {defaults.test_time:g})")
    parser.add_argument("--max-translation", type=float,
                        help=f"allowed object displacement [m] (default {defaults.max_translation:g})")
    parser.add_argument("--max-rotation", type=float,
                        help=f"allowed object rotation [deg] (default {np.rad2deg(defaults.max_rotation):g})")
    parser.add_argument("--no-hold", action="store_true",
                        help="leave the object free while the hand approaches and closes (default: held at its "
                        "start pose, as by a support, and released once the fingers rest at the grasp)")
    parser.add_argument("--squeeze-held", action="store_true",
                        help="squeeze the object while it is still held and release it only to settle (the "
                        "protocol before the release at the grasp: the servos' load on the held object lets go at "
                        "once)")
    parser.add_argument("--at-grasp", action="store_true",
                        help="start each grasp at its own pose and posture, then close (default: backed off "
                        f"{defaults.execution.retreat:g} m along the approach, closing coordinates opened by "
                        f"{defaults.execution.opening:g} rad, then approach and close)")
    parser.add_argument("--protocol", choices=PROTOCOLS, default="synergrasp",
                        help="'synergrasp': the test above (default); 'lift': the object stands free on a table "
                        "under gravity, the hand closes on it and lifts it 10 cm, then holds 1 s (--max-translation "
                        "and --max-rotation apply, --test-time does not); 'dexgraspbench': the DexGraspBench benchmark's "
                        "(0.1 kg object, friction 0.6, no gravity, pregrasp -> grasp -> squeeze with the object free, "
                        "then a 1 N push along +-x, +-y, +-z for 2 s each; fails beyond 5 cm or 15 degrees; at the "
                        "file's pregrasp and squeeze postures, or without them the grasp opened and closed by "
                        f"{BENCHMARK_SQUEEZE:g} rad in its closing coordinates); it writes the "
                        "benchmark's measures as columns sim_translation [m], sim_angle [deg], sim_penetration [m] "
                        "and sim_contacts. The synergrasp protocol's options do not apply to it")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run_validate)


def _options(args: argparse.Namespace):
    from synergrasp.sim.options import ExecutionOptions, ValidationOptions

    given = {
        "friction": args.friction,
        "mass": args.mass,
        "condim": args.condim,
        "test_time": args.test_time,
        "max_translation": args.max_translation,
        "max_rotation": None if args.max_rotation is None else float(np.deg2rad(args.max_rotation)),
    }
    lift = args.protocol == "lift"  # the object stands on the table, free: nothing holds it while the hand closes
    return ValidationOptions(**{name: value for name, value in given.items() if value is not None},
                             test="lift" if lift else "gravity",
                             execution=ExecutionOptions(hold_object=not (args.no_hold or lift),
                                                        squeeze_held=args.squeeze_held,
                                                        **({"retreat": 0.0, "opening": 0.0} if args.at_grasp else {})))


_SYNERGRASP_ONLY = ("friction", "mass", "condim", "test_time", "max_translation", "max_rotation", "no_hold",
                    "at_grasp", "squeeze_held")


def run_validate(args: argparse.Namespace) -> int:
    from synergrasp.cli.inputs import read_grasp_input
    from synergrasp.io import write_grasps

    if args.protocol == "dexgraspbench":
        given = [f"--{name.replace('_', '-')}" for name in _SYNERGRASP_ONLY
                 if getattr(args, name) not in (None, False)]
        if given:
            raise InvalidParameterError(f"{', '.join(given)}: options of the synergrasp protocol; the "
                                        "dexgraspbench protocol has the benchmark's fixed settings")
    options = _options(args) if args.protocol != "dexgraspbench" else None  # checked before any file is read
    grasps, hand, obj = read_grasp_input(args.file, hand=args.hand, obj=args.object)
    interrupted, todo = False, None
    if args.protocol == "dexgraspbench":
        from synergrasp.sim.dexgraspbench import benchmark_grasp_set

        with progress("validate", len(grasps), quiet=args.quiet or args.json) as bar:
            validated, result = benchmark_grasp_set(grasps, hand, obj, workers=args.workers, progress=bar)
    else:
        from synergrasp.sim.validate import ValidationInterrupted, resumable_rows, validate_grasp_set, with_verdicts

        todo = resumable_rows(grasps, hand, options)  # an interrupted run's file: the rows it did not reach
        rows = grasps if todo is None else grasps.select(todo)
        with progress("validate", len(rows), quiet=args.quiet or args.json) as bar:
            try:
                validated, result = validate_grasp_set(rows, hand, obj, options=options, workers=args.workers,
                                                       progress=bar)
            except ValidationInterrupted as stop:
                (validated, result), interrupted = stop.partial, True
        if todo is not None:
            validated = with_verdicts(grasps, todo, validated)
    destination = args.out or args.file
    write_grasps(destination, validated)
    from synergrasp.grasp.record import TESTED_COLUMN

    tested = np.asarray(validated.extra.get(TESTED_COLUMN, np.ones(len(validated), dtype=bool)), dtype=bool)
    succeeded, count = int(validated.success.sum()), int(tested.sum())
    summary = {
        "file": str(destination),
        "grasps": len(validated),
        "tested": count,
        "succeeded": succeeded,
        "failed": count - succeeded,
        "success_rate": succeeded / count if count else float("nan"),
        "grasps_per_second": len(result) / result.seconds if result.seconds > 0 else None,
    }
    if args.json:
        print_json(summary)
    else:
        rate = "n/a" if not count else f"{succeeded / count:.3f}"
        resumed = f"; {len(todo)} tested now" if todo is not None else ""
        print(f"success_rate {rate} ({succeeded} of {count} grasps held{resumed})")
        print(f"wrote {destination}")
    if interrupted:
        from synergrasp.cli.main import EXIT_INTERRUPTED

        print(f"synergrasp validate: interrupted; kept the verdicts of {count} of {len(validated)} grasps "
              f"(run it again on {destination} for the others)", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0
