"""``synergrasp dataset``: a grasp dataset over many objects (generate, then validate, per object), resumable."""

from __future__ import annotations

import argparse
import sys
from collections import Counter

from synergrasp.cli.output import add_sidecar_argument, print_json, print_table, progress
from synergrasp.errors import InvalidParameterError


def register(subparsers: argparse._SubParsersAction) -> None:
    # the library's defaults, typed here (the help loads no MuJoCo; a test compares them)
    parser = subparsers.add_parser(
        "dataset",
        help="a grasp dataset over many objects: per object generate -> validate -> learn -> synthesize, one shard "
        "each, an index",
        description="OBJECTS: built-in names or specs, object files (OBJ, STL, PLY, MJCF, URDF; PATH?scale=S), "
        "globs, folders of them (or a DexGraspBench object folder) and manifests (.toml [[object]] tables or .csv "
        "with a header; fields object, scale, count). Each object's stages run in a worker process and write "
        "DIR/objects/KEY/STAGE.h5; DIR/index.h5 has a row per object and stage. A re-run keeps the shards whose "
        "settings are unchanged and resumes an interrupted object from its finished trials; an object that fails "
        "(a broken mesh) is recorded with its error and the others go on. The learn stage runs once every object is "
        "validated: one synergy basis over all objects' rows (the hand's), then each object's graspable space in it. "
        "'dataset --status DIR' shows a run's index; DIR/summary.html shows the dataset.",
    )
    parser.add_argument("objects", nargs="*", metavar="OBJECTS")
    parser.add_argument("--hand", default="barrett",
                        help="built-in hand, MJCF path or menagerie:NAME[/ENTRY] (default barrett)")
    add_sidecar_argument(parser)
    parser.add_argument("--out", metavar="DIR", help="the dataset folder")
    parser.add_argument("--status", metavar="DIR", help="show the index of the dataset in DIR (a run under way too)")
    parser.add_argument("--summary", action="store_true",
                        help="with --status: also write DIR/summary.html (a run writes it when it ends)")
    parser.add_argument("--stages", default="generate,validate",
                        help="comma-separated leading stages of generate,validate,learn,synthesize "
                        "(default %(default)s)")
    parser.add_argument("--trials", type=int, default=200,
                        help="trials per object unless its manifest row gives a count (default %(default)s)")
    parser.add_argument("--positions", type=int, default=5, help="start positions per object (default %(default)s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--restarts", type=int, default=7, help="re-tries of a failed trial (default %(default)s)")
    parser.add_argument("--synergies", type=int, default=3, help="synergies of the hand's basis (default %(default)s)")
    parser.add_argument("--learn-rows", choices=("held", "feasible"), default="held",
                        help="each object's validated rows its graspable space learns from (default %(default)s)")
    parser.add_argument("--synthesis-trials", type=int, default=100,
                        help="synthesized grasps per object (default %(default)s)")
    parser.add_argument("--workers", type=int, default=None, help="processes, one object each (default: all cores)")
    parser.add_argument("--ray", metavar="auto|HOST:PORT",
                        help="run the objects as tasks on this Ray cluster instead of local processes "
                        "(pip install 'synergrasp[ray]'; DIR must be a path every node writes to)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run)


def _summary(index) -> dict:
    statuses = Counter(row.status for row in index.rows)
    objects = {row.key for row in index.rows}
    done = [row for row in index.rows if row.status == "done"]
    stages = {}
    for row in done:
        stage = stages.setdefault(row.stage, {"objects": 0, "grasps": 0, "feasible": 0, "held": 0, "seconds": 0.0})
        stage["objects"] += 1
        stage["grasps"] += row.grasps
        stage["feasible"] += row.feasible
        stage["held"] += max(row.held, 0)
        stage["seconds"] += row.seconds
    return {"hand": index.hand, "objects": len(objects), "statuses": dict(statuses), "stages": stages,
            "failed": [{"object": r.object, "stage": r.stage, "error": r.error} for r in index.rows
                       if r.status == "failed"]}


def print_summary(index, folder: str, as_json: bool) -> None:
    summary = _summary(index)
    if as_json:
        print_json({"folder": folder, **summary})
        return
    counts = ", ".join(f"{count} {status}" for status, count in sorted(summary["statuses"].items()))
    print(f"{folder}: {summary['objects']} objects of {index.hand}; stages {counts}")
    print_table([[name, s["objects"], s["grasps"], s["feasible"] if name != "learn" else "",
                  s["held"] if name == "validate" else "",
                  f"{s['grasps'] / s['seconds']:.1f}" if s["seconds"] > 0 and name != "learn" else ""]
                 for name, s in summary["stages"].items()],
                ["stage", "objects", "grasps", "feasible", "held", "grasps/s"])
    for failure in summary["failed"]:
        print(f"failed: {failure['object']} ({failure['stage']}): {failure['error']}")


def _write_page(folder: str, index, quiet: bool) -> None:
    from synergrasp.report.dataset import write_dataset_summary

    path = write_dataset_summary(folder, index)
    if not quiet:
        print(f"summary: {path}")


def run(args: argparse.Namespace) -> int:
    from synergrasp.io.dataset_index import index_path, read_index

    if args.status is not None:
        if args.objects or args.out:
            raise InvalidParameterError("--status DIR shows a dataset; it takes no OBJECTS or --out")
        if not index_path(args.status).is_file():
            raise InvalidParameterError(f"{args.status} has no dataset index (index.h5)")
        index = read_index(index_path(args.status))
        print_summary(index, args.status, args.json)
        if args.summary:
            _write_page(args.status, index, args.json)
        return 0
    if args.summary:
        raise InvalidParameterError("--summary goes with --status DIR (a run writes DIR/summary.html when it ends)")
    from synergrasp.objects.collection import collect_objects
    from synergrasp.pipeline.dataset import DatasetSettings, LearnSettings, build_dataset
    from synergrasp.robots import load_robot

    if not args.out:
        raise InvalidParameterError("--out DIR is required (the dataset folder)")
    if not args.objects:
        raise InvalidParameterError("give the OBJECTS of the dataset (names, files, globs, folders or a manifest)")
    stages = tuple(stage.strip() for stage in args.stages.split(",") if stage.strip())
    learning = LearnSettings(synergies=args.synergies, rows=args.learn_rows, seed=args.seed,
                             synthesis_trials=args.synthesis_trials)
    settings = DatasetSettings(hand=args.hand, stages=stages, trials=args.trials, positions=args.positions,
                               seed=args.seed, restarts=args.restarts, learning=learning)
    entries = collect_objects(args.objects)
    load_robot(args.hand)  # an unknown or broken hand is refused before any work
    with progress("dataset objects", len(entries), quiet=args.quiet or args.json) as bar:
        made = [0]

        def report(row) -> None:  # grasps made (generated or synthesized) per second of the run
            if row.status == "done" and row.stage in ("generate", "synthesize"):
                made[0] += row.grasps
                bar.note = f"{made[0] / bar.elapsed:.1f} grasps/s"

        result = build_dataset(entries, args.out, settings, workers=args.workers, ray=args.ray, progress=bar,
                               report=report)
    print_summary(result.index, args.out, args.json)
    _write_page(args.out, result.index, args.json)
    if result.interrupted:
        print("synergrasp dataset: interrupted; the index and the shards keep what finished (run it again to "
              "go on)", file=sys.stderr)
        from synergrasp.cli.main import EXIT_INTERRUPTED

        return EXIT_INTERRUPTED
    return 0
