"""``synergrasp generate``: an optimization-based grasp dataset (paper 2, section II)."""

from __future__ import annotations

import argparse
import sys

from synergrasp.cli.output import add_sidecar_argument
from synergrasp.errors import InvalidParameterError

EXIT_INTERRUPTED = 130


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "generate",
        help="generate a grasp dataset by optimization (paper 2, section II)",
        description="Run positions x orientations optimization trials of the hand on the object, check every result "
        "exactly (penetration, contacts, Ferrari-Canny epsilon) and write the grasp file. Ctrl-C keeps the trials "
        "that finished, and the same command again goes on from them.",
    )
    parser.add_argument("--hand", default="barrett",
                        help="built-in hand, MJCF path or menagerie:NAME[/ENTRY] (default barrett)")
    add_sidecar_argument(parser)
    parser.add_argument("--object", default="spray_flask", help="built-in object, spec or mesh path (default spray_flask)")
    parser.add_argument("--positions", type=int, default=5, help="start positions (default %(default)s)")
    parser.add_argument("--orientations", type=int, default=637, help="start orientations (default %(default)s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--restarts", type=int, default=7,
                        help="re-tries of a failed trial from its start rolled 45 deg about the approach (default 7)")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--out", required=True, metavar="FILE.h5")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from synergrasp.cli.output import progress
    from synergrasp.generate import generate_grasps
    from synergrasp.io import GraspWriter, write_grasps
    from synergrasp.objects import get_object
    from synergrasp.robots import load_robot

    if not args.out.endswith((".h5", ".hdf5")):
        raise InvalidParameterError(f"The '--out' parameter must be an .h5 file. Got {args.out!r} instead.")
    hand = load_robot(args.hand)
    obj = get_object(args.object)
    for repair in getattr(obj, "repairs", ()):  # a scan's mesh: say what was done to it
        print(f"synergrasp generate: note: {args.object}: {repair}", file=sys.stderr)
    resume = _interrupted_run(args)
    if resume is not None:
        print(f"synergrasp generate: going on from the {len(resume)} trials of the interrupted run in {args.out}",
              file=sys.stderr)
    writer: GraspWriter | None = None

    def checkpoint(chunk) -> None:  # keeps the finished trials on disk while the run goes on
        nonlocal writer
        if writer is None:
            writer = GraspWriter(args.out, hand=chunk.hand, object=chunk.object, joint_names=chunk.joint_names,
                                 attrs=chunk.attrs, checkpoint_interval=10.0)
            if resume is not None:
                writer.append(resume)
        writer.append(chunk)

    total = args.positions * args.orientations
    with progress("generate", total, quiet=args.quiet) as bar:
        grasps = generate_grasps(hand, obj, positions=args.positions, orientations=args.orientations, seed=args.seed,
                                 restarts=args.restarts, workers=args.workers, progress=bar,
                                 checkpoint=checkpoint, hand_name=args.hand, object_name=args.object,
                                 resume=resume)
    interrupted = bool(grasps.attrs.get("interrupted", False))
    write_grasps(args.out, grasps, {"complete": not interrupted})  # the whole set, in trial order
    feasible = int(grasps.feasible.sum())
    print(f"{args.out}: {len(grasps)} trials, {feasible} feasible ({feasible / max(len(grasps), 1):.1%})")
    if interrupted:
        print(f"synergrasp generate: interrupted; kept the {len(grasps)} finished trials", file=sys.stderr)
        return EXIT_INTERRUPTED
    return 0


def _interrupted_run(args: argparse.Namespace):
    """The trials an interrupted ``generate`` of the same hand, object and settings left in ``--out`` (its file marked
    incomplete), for this run to go on from; None otherwise: the run starts anew and replaces the file."""
    from pathlib import Path

    from synergrasp.errors import SynergraspError
    from synergrasp.generate.engine import DEFAULT_ITERATIONS, TRIAL_COLUMN, run_attrs
    from synergrasp.grasp.contacts import Tolerances
    from synergrasp.grasp.record import differing_attrs
    from synergrasp.io import read_grasps
    from synergrasp.io.paths import resolved_spec, stored_spec

    path = Path(args.out)
    if not path.is_file():
        return None
    try:
        kept = read_grasps(path)
    except (SynergraspError, OSError):
        return None
    folder = path.parent

    def same(spec: str, label: str) -> bool:  # as the file would store it and read it back
        return resolved_spec(stored_spec(spec, folder), folder) == label

    settings = run_attrs(Tolerances(), seed=args.seed, positions=args.positions, orientations=args.orientations,
                         iterations=DEFAULT_ITERATIONS, restarts=args.restarts)
    if (kept.attrs.get("complete", True) or TRIAL_COLUMN not in kept.extra or not same(args.hand, kept.hand)
            or not same(args.object, kept.object) or differing_attrs(kept, settings)):
        return None
    return kept
