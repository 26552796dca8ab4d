"""``synergrasp synthesize``: paper 2's synthesis protocol from a model file, with the exact checks."""

from __future__ import annotations

import argparse

from synergrasp.cli.output import progress, print_json


def register(subparsers: argparse._SubParsersAction) -> None:
    from synergrasp.graspable.paper import PAPER_START_RADIUS, PAPER_TRIALS  # no scikit-learn: the numbers only

    parser = subparsers.add_parser(
        "synthesize",
        help="synthesize grasps from a model file (paper 2's protocol) into a grasp file",
        description="Start trials uniform in a ball around the object centre, palm toward the centre, and move "
        "them into the graspable space (synergy model: likelihood ascent; gmr model: projection + regression; the "
        "method is read from the model file). Every final grasp gets the exact checks on the model's object.",
    )
    parser.add_argument("model", metavar="MODEL.h5", help="model file (from synergrasp learn)")
    parser.add_argument("--trials", type=int, default=None, help=f"number of trials (default: paper 2's {PAPER_TRIALS})")
    parser.add_argument("--radius", type=float, default=None,
                        help=f"radius of the ball of start points [m] (default: paper 2's {PAPER_START_RADIUS:g})")
    parser.add_argument("--seed", type=int, default=0, help="seed of the start poses (default %(default)s)")
    parser.add_argument("--max-iterations", type=int, default=None,
                        help="ascent steps after which a trial stops (synergy method; default: AscentOptions')")
    parser.add_argument("--projection-radius", type=float, default=None,
                        help="Mahalanobis radius of the query projection (gmr method; default 0, the nearest centre)")
    parser.add_argument("--refine", action="store_true",
                        help="refine every synthesized preshape into a grasp in contact (back off, open, approach, "
                        "close; orientation and spread kept); the preshapes stay as preshape_* columns")
    parser.add_argument("--paths", action="store_true", help="also store each trial's hand-position path")
    parser.add_argument("--json", action="store_true", help="print the evaluation table as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--out", required=True, metavar="SYNTH.h5", help="grasp file to write")
    parser.set_defaults(handler=run_synthesize)


def run_synthesize(args: argparse.Namespace) -> int:
    from synergrasp.cli.evaluate import print_evaluation
    from synergrasp.errors import InvalidParameterError
    from synergrasp.graspable.files import model_from_data
    from synergrasp.graspable.paper import PAPER_START_RADIUS, PAPER_TRIALS
    from synergrasp.graspable.synthesis import AscentOptions, SynthesisOptions
    from synergrasp.graspable.synthesis_run import refine_run, synthesize_grasps, tolerances_from_attrs
    from synergrasp.graspable.tables import evaluation_table
    from synergrasp.io import read_model, write_grasps
    from synergrasp.objects import get_object
    from synergrasp.robots import load_robot

    data = read_model(args.model)
    model = model_from_data(data)
    if data.method == "gmr" and args.max_iterations is not None:
        raise InvalidParameterError("The '--max-iterations' option applies to synergy models. Got a gmr model.")
    if data.method == "synergy" and args.projection_radius is not None:
        raise InvalidParameterError("The '--projection-radius' option applies to gmr models. Got a synergy model.")
    ascent = AscentOptions() if args.max_iterations is None else AscentOptions(max_iterations=args.max_iterations)
    options = SynthesisOptions(ascent, 0.0 if args.projection_radius is None else args.projection_radius)
    hand = load_robot(data.hand)
    obj = get_object(data.object)
    trials = PAPER_TRIALS if args.trials is None else args.trials
    quiet = args.quiet or args.json
    with progress("exact checks", trials, quiet=quiet) as bar:
        run = synthesize_grasps(
            model, hand, obj, hand_name=data.hand, object_name=data.object, n_trials=trials,
            radius=PAPER_START_RADIUS if args.radius is None else args.radius, seed=args.seed, options=options,
            record_path=args.paths, on_checked=bar.update,
        )
    if args.refine:
        with progress("refine", 0, quiet=quiet) as bar:
            run = refine_run(run, hand, obj, tolerances=tolerances_from_attrs(run.grasps.attrs), progress=bar)
    write_grasps(args.out, run.grasps, {"model": str(args.model)})
    table = evaluation_table(run.grasps, hand)
    refined = {} if run.refined is None else {"refine": run.refined.summary()}
    if args.json:
        print_json({"grasps": str(args.out), **table, **refined})
    else:
        rows = [(f"refine_{name}", value) for name, value in refined.get("refine", {}).items()]
        print_evaluation(table, [("grasps", args.out), *rows])
    return 0
