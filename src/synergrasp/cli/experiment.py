"""``synergrasp experiment``: paper 1's 10 reach-to-grasps in MuJoCo, with and without the synergy-space correction."""

from __future__ import annotations

import argparse

from synergrasp.cli.output import progress, print_json, print_table


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "experiment",
        help="paper 1's 10 grasps (5 cylinders, 5 spheres) with the LWR 4+ and the SVH in MuJoCo",
        description="Run each grasp of paper 1's experiment twice, with the synergy-space hand control (effort "
        "thresholds) and closing straight to the networks' target, then lift 10 cm and hold 2 s.",
    )
    parser.add_argument("model", help="model file written by 'synergrasp mnn train'")
    parser.add_argument("--grasps", metavar="ROBOT_GRASPS.h5",
                        help="the robot grasp file the model was trained on (tells which objects were seen; "
                        "default: the default demonstration plan)")
    parser.add_argument("--workers", type=int, default=None,
                        help="processes the 20 runs are spread over (default: all cores)")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.set_defaults(handler=run_experiment_command)


def run_experiment_command(args: argparse.Namespace) -> int:
    from synergrasp.experiment import PAPER1_GRASPS, run_experiment
    from synergrasp.ensemble.files import read_mnn

    networks = read_mnn(args.model)
    specs = database_specs(args.grasps)
    with progress("experiment", 2 * len(PAPER1_GRASPS), quiet=args.quiet or args.json) as bar:
        result = run_experiment(networks, PAPER1_GRASPS, database_specs=specs, progress=bar,
                                workers=args.workers)
    print_experiment(result, args.json)
    return 0


def database_specs(grasps: str | None) -> list[str] | None:
    """The object specs of the robot grasp file ``grasps`` (None: none given)."""
    if not grasps:
        return None
    from synergrasp.io.robot_grasps import read_robot_grasps

    return list(read_robot_grasps(grasps).columns["object_spec"])


def print_experiment(result, as_json: bool) -> None:
    """Print an :class:`~synergrasp.experiment.ExperimentResult` as JSON or as a table with the success rates."""
    if as_json:
        print_json(result.to_dict())
        return
    rows = [(g.object, g.grasp, "yes" if g.seen_in_training else "no", f"{g.palm_error_m * 1000:.1f}",
             f"{g.palm_error_rad:.3f}", "yes" if g.success else "no", "yes" if g.success_without_correction else "no")
            for g in result.grasps]
    print_table(rows, ("object", "grasp", "seen", "palm error [mm]", "[rad]", "held", "held without correction"))
    print(f"success_rate {result.success_rate:.2f} (without correction {result.success_rate_without_correction:.2f})")
