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
        help="a grasp dataset over many objects: per object generate -> validate, one shard each, an index",
        description="OBJECTS: built-in names or specs, object files (OBJ, STL, PLY, MJCF, URDF; PATH?scale=S), "
        "globs, folders of them (or a DexGraspBench object folder) and manifests (.toml [[object]] tables or .csv "
        "with a header; fields object, scale, count). Each object's stages run in a worker process and write "
        "DIR/objects/KEY/STAGE.h5; DIR/index.h5 has a row per object and stage. A re-run keeps the shards whose "
        "settings are unchanged and resumes an interrupted object from its finished trials; an object that fails "
        "(a broken mesh) is recorded with its error and the others go on. 'dataset --status DIR' shows a run's index.",
    )
    parser.add_argument("objects", nargs="*", metavar="OBJECTS")
    parser.add_argument("--hand", default="barrett",
                        help="built-in hand, MJCF path or menagerie:NAME[/ENTRY] (default barrett)")
    add_sidecar_argument(parser)
    parser.add_argument("--out", metavar="DIR", help="the dataset folder")
    parser.add_argument("--status", metavar="DIR", help="show the index of the dataset in DIR (a run under way too)")
    parser.add_argument("--stages", default="generate,validate",
                        help="comma-separated leading stages of generate,validate (default %(default)s)")
    parser.add_argument("--trials", type=int, default=200,
                        help="trials per object unless its manifest row gives a count (default %(default)s)")
    parser.add_argument("--positions", type=int, default=5, help="start positions per object (default %(default)s)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--restarts", type=int, default=7, help="re-tries of a failed trial (default %(default)s)")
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


def _print_summary(index, folder: str, as_json: bool) -> None:
    summary = _summary(index)
    if as_json:
        print_json({"folder": folder, **summary})
        return
    counts = ", ".join(f"{count} {status}" for status, count in sorted(summary["statuses"].items()))
    print(f"{folder}: {summary['objects']} objects of {index.hand}; stages {counts}")
    print_table([[name, s["objects"], s["grasps"], s["feasible"], s["held"] if name == "validate" else "",
                  f"{s['grasps'] / s['seconds']:.1f}" if s["seconds"] > 0 else ""]
                 for name, s in summary["stages"].items()],
                ["stage", "objects", "grasps", "feasible", "held", "grasps/s"])
    for failure in summary["failed"]:
        print(f"failed: {failure['object']} ({failure['stage']}): {failure['error']}")


def run(args: argparse.Namespace) -> int:
    from synergrasp.io.dataset_index import index_path, read_index

    if args.status is not None:
        if args.objects or args.out:
            raise InvalidParameterError("--status DIR shows a dataset; it takes no OBJECTS or --out")
        if not index_path(args.status).is_file():
            raise InvalidParameterError(f"{args.status} has no dataset index (index.h5)")
        _print_summary(read_index(index_path(args.status)), args.status, args.json)
        return 0
    from synergrasp.objects.collection import collect_objects
    from synergrasp.pipeline.dataset import DatasetSettings, build_dataset
    from synergrasp.robots import load_robot

    if not args.out:
        raise InvalidParameterError("--out DIR is required (the dataset folder)")
    if not args.objects:
        raise InvalidParameterError("give the OBJECTS of the dataset (names, files, globs, folders or a manifest)")
    stages = tuple(stage.strip() for stage in args.stages.split(",") if stage.strip())
    settings = DatasetSettings(hand=args.hand, stages=stages, trials=args.trials, positions=args.positions,
                               seed=args.seed, restarts=args.restarts)
    entries = collect_objects(args.objects)
    load_robot(args.hand)  # an unknown or broken hand is refused before any work
    with progress("dataset objects", len(entries), quiet=args.quiet or args.json) as bar:
        result = build_dataset(entries, args.out, settings, workers=args.workers, ray=args.ray, progress=bar)
    _print_summary(result.index, args.out, args.json)
    if result.interrupted:
        print("synergrasp dataset: interrupted; the index and the shards keep what finished (run it again to "
              "go on)", file=sys.stderr)
        from synergrasp.cli.main import EXIT_INTERRUPTED

        return EXIT_INTERRUPTED
    return 0
