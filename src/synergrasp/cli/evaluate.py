"""``synergrasp evaluate``: the paper-2 table of a synthesized grasp file, or the generation table."""

from __future__ import annotations

import argparse

from synergrasp.cli.output import progress, print_json, print_table


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "evaluate",
        help="the paper-2 table of a synthesized grasp file, or a generated file's table",
        description="A synthesized file (it has a log_likelihood column) gives paper 2's synthesis table: trials, "
        "reached, iterations, time per trial, kinematic feasibility, distances from the start to the final grasp "
        "and to the nearest GMM centre, and the exact-check fractions. A generated file gives the fraction "
        "feasible and the quality, contact and penetration statistics.",
    )
    parser.add_argument("grasps", metavar="FILE.h5", help="grasp file")
    parser.add_argument("--recheck", action="store_true",
                        help="recompute the exact checks on the file's hand and object instead of reading them")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run_evaluate)


def _cell(value: object) -> str:
    if isinstance(value, dict):
        if "min" in value:
            return "  ".join(f"{k} {_cell(value[k])}" for k in ("mean", "std", "min", "max"))
        return f"{_cell(value['mean'])} +- {_cell(value['std'])}"
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def print_evaluation(table: dict, first_rows: list[tuple[str, object]] = ()) -> None:
    """Print ``first_rows`` and an evaluation table (:func:`synergrasp.graspable.tables.evaluation_table`)."""
    rows = [*first_rows, *table.items()]
    print_table([(name, _cell(value)) for name, value in rows], ("metric", "value"))


def run_evaluate(args: argparse.Namespace) -> int:
    from synergrasp.cli.inputs import read_grasp_input
    from synergrasp.graspable.tables import evaluation_table, recheck_grasps

    grasps, hand, obj = read_grasp_input(args.grasps)
    if args.recheck:
        with progress("exact checks", len(grasps), quiet=args.quiet or args.json) as bar:
            grasps = recheck_grasps(grasps, hand, obj, on_checked=bar.update)
    table = evaluation_table(grasps, hand)
    if args.json:
        print_json(table)
    else:
        print_evaluation(table)
    return 0
