"""``synergrasp import`` and ``export``: grasp datasets of other tools as our grasp files and back (DexGraspBench's
records, object folders and hand config)."""

from __future__ import annotations

import argparse
from pathlib import Path

from synergrasp.cli.output import add_sidecar_argument, print_json, progress
from synergrasp.errors import InvalidParameterError

FORMATS = ("dexgraspbench",)


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "import",
        help="a DexGraspBench / BODex grasp dataset of one object as a grasp file",
        description="Read the .npy grasp records under DIR (DexGraspBench's format: pregrasp, grasp and squeeze "
        "qpos of the hand, the object's folder, scale and pose; BODex and DexGraspNet data converted by the "
        "benchmark), all of one object, into a grasp file with the pregrasp and squeeze postures, the object as "
        "its folder with ?scale=S, and our exact checks (feasible, quality, penetration) computed. Then validate "
        "--protocol dexgraspbench, learn and synthesize read it like any grasp file.",
    )
    parser.add_argument("folder", metavar="DIR", help="folder of .npy records (searched recursively)")
    parser.add_argument("--format", choices=FORMATS, default="dexgraspbench", help="the dataset's format")
    parser.add_argument("--hand", required=True, help="the hand the records are of: its MJCF path (the benchmark's "
                        "hand XML) or a built-in name")
    add_sidecar_argument(parser)
    parser.add_argument("--root", metavar="ROOT", help="folder the records' relative object paths start from "
                        "(default: the nearest folder above DIR where they exist)")
    parser.add_argument("--no-check", action="store_true", help="skip our exact checks (feasible stays False)")
    parser.add_argument("--out", required=True, metavar="FILE.h5", help="grasp file to write")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run_import)

    parser = subparsers.add_parser(
        "export",
        help="a grasp file as a DexGraspBench dataset (records, object folder, hand config)",
        description="Write DIR/graspdata/<object>/<row>.npy (one DexGraspBench record per grasp, with the file's "
        "pregrasp and squeeze postures, or the ones validate --protocol dexgraspbench derives), DIR/objects/<object> "
        "(its surface and one convex piece per MuJoCo geom) and DIR/hand.yaml (a hand config for the benchmark: "
        "the MJCF path, the hand's bodies and fingertip bodies), so that the benchmark's own evaluation runs on "
        "our grasps.",
    )
    parser.add_argument("file", metavar="FILE.h5", help="grasp file")
    parser.add_argument("--format", choices=FORMATS, default="dexgraspbench", help="the dataset's format")
    parser.add_argument("--out", required=True, metavar="DIR", help="folder to write (made if missing)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.set_defaults(handler=run_export)


def _record_order(path: Path) -> tuple:
    """Records in folder order, numbered names by number (2.npy before 10.npy)."""
    return (str(path.parent), int(path.stem) if path.stem.isdigit() else float("inf"), path.name)


def _root(folder: Path, obj_path: str) -> Path:
    """The nearest of ``folder`` and its parents from which the relative ``obj_path`` exists."""
    for candidate in (folder, *folder.parents):
        if (candidate / obj_path).is_dir():
            return candidate
    raise InvalidParameterError(f"The records' object folder {obj_path!r} is not below {folder} or any folder "
                                "above it; give --root")


def run_import(args: argparse.Namespace) -> int:
    from synergrasp.graspable.tables import recheck_grasps
    from synergrasp.io import write_grasps
    from synergrasp.io.dexgraspbench import load_record, read_records
    from synergrasp.objects import get_object
    from synergrasp.robots import load_robot

    folder = Path(args.folder)
    if not folder.is_dir():
        raise InvalidParameterError(f"The dataset folder must exist. Got {str(folder)!r} instead.")
    paths = sorted(folder.rglob("*.npy"), key=_record_order)
    if not paths:
        raise InvalidParameterError(f"The dataset folder must hold .npy records. Got none in {str(folder)!r}.")
    hand = load_robot(args.hand)
    obj_path = str(load_record(paths[0])["obj_path"])
    root = Path(args.root) if args.root else (Path("/") if Path(obj_path).is_absolute() else
                                              _root(folder.resolve(), obj_path))
    grasps = read_records(paths, hand, args.hand, root)
    if not args.no_check:
        obj = get_object(grasps.object)
        with progress("exact checks", len(grasps), quiet=args.quiet or args.json) as bar:
            grasps = recheck_grasps(grasps, hand, obj, on_checked=bar.update)
    write_grasps(args.out, grasps)
    summary = {"file": args.out, "grasps": len(grasps), "object": grasps.object,
               "feasible": None if args.no_check else int(grasps.feasible.sum())}
    if args.json:
        print_json(summary)
    else:
        print(f"{len(grasps)} grasps of {grasps.object}"
              + ("" if args.no_check else f", {summary['feasible']} feasible in our exact checks"))
        print(f"wrote {args.out}")
    return 0


def _hand_config(hand) -> str:
    """The benchmark's hand config (its ``config/hand/*.yaml``) for ``hand``, as YAML text."""
    bodies = list(hand.tree.body_names)
    tips = [hand.tree.body_names[hand.tree.site_body[hand.site_index(site)]] for site in hand.fingertip_sites]
    quoted = lambda names: "[" + ", ".join(f"'{name}'" for name in names) + "]"  # noqa: E731
    return (f"xml_path: {hand.mjcf_path}\nmocap: True\nexclude_table_contact:\ncolor: [0.5, 0.5, 0.5, 1.0]\n"
            f"finger_prefix: {quoted(tips)}\nvalid_body_name: {quoted(bodies)}\ntip_body_name: {quoted(tips)}\n")


def run_export(args: argparse.Namespace) -> int:
    from synergrasp.atomic import atomic_open
    from synergrasp.io import read_grasps
    from synergrasp.io.dexgraspbench import write_records
    from synergrasp.objects import get_object
    from synergrasp.objects.folder import write_object_folder
    from synergrasp.robots import load_robot
    from synergrasp.sim.dexgraspbench import with_postures

    grasps = read_grasps(args.file)
    hand = load_robot(grasps.hand)
    if hand.mjcf_path is None:
        raise InvalidParameterError(f"The hand must come from an MJCF file to be exported. Got {grasps.hand!r}.")
    name = "".join(c if c.isalnum() or c in "._-" else "_" for c in Path(grasps.object.split("?")[0]).name) or "object"
    out = Path(args.out)
    folder = write_object_folder(get_object(grasps.object), out / "objects" / name)
    posed, stored = with_postures(grasps, hand)
    paths = write_records(out / "graspdata" / name, posed, hand, str(folder.resolve()), 1.0)
    with atomic_open(out / "hand.yaml") as handle:
        handle.write(_hand_config(hand))
    summary = {"folder": str(out), "records": len(paths), "object": str(folder), "postures":
               "stored" if stored else "derived"}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {len(paths)} records, the object folder {folder} and {out / 'hand.yaml'}")
    return 0
