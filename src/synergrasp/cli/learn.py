"""``synergrasp learn``: fit paper 2's graspable-space model (or the GMM + GMR baseline) to a grasp file."""

from __future__ import annotations

import argparse

from synergrasp.cli.output import print_json, print_table, progress
from synergrasp.errors import InvalidParameterError


def _components(text: str) -> int | str:
    if text == "auto":
        return text
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be 'auto' or an integer, got {text!r}") from None


_FILE_ONLY = {"method": "synergy", "components": "auto", "criterion": "standard", "search": "grid"}
"""The defaults of the options that apply to a single grasp file's model, not to a dataset's (``learn DIR``)."""


def register(subparsers: argparse._SubParsersAction) -> None:
    from synergrasp.graspable.paper import (  # no scikit-learn: numbers only
        DEFAULT_COMPONENT_RANGE, PAPER_SYNERGIES, TRAINING_ROWS)

    low, high = DEFAULT_COMPONENT_RANGE
    parser = subparsers.add_parser(
        "learn",
        help="learn synergies and a graspable space (GMM) from a grasp file",
        description="Fit PCA synergies of the finger joints and a GMM over (o1, o2, h, s) (paper 2, section III), "
        "or the joint-space GMM + GMR baseline, to the rows of a grasp file --rows chooses (default: feasible by our "
        "exact checks); K by BIC unless given. Given a dataset folder (synergrasp dataset), fits one synergy basis "
        "to the training rows of every validated object (the hand's synergies, not an object's) and each object's "
        "graspable space in that basis, into DIR/objects/KEY/learn.h5 (--rows held by default there; --synergies, "
        "--rows, --seed, --workers and --ray apply).",
    )
    parser.add_argument("grasps", metavar="GRASPS.h5|DIR",
                        help="grasp file (from synergrasp generate or import), or a dataset folder")
    parser.add_argument("--method", choices=("synergy", "gmr"), default=_FILE_ONLY["method"],
                        help="synergy: paper 2's model (default); gmr: GMM over joints + GMR baseline")
    parser.add_argument("--synergies", type=int, default=None, metavar="NS",
                        help=f"synergies kept (synergy method; default: paper 2's {PAPER_SYNERGIES})")
    parser.add_argument("--components", type=_components, default=_FILE_ONLY["components"], metavar="auto|K",
                        help="number of Gaussians: auto (BIC over --component-range, default) or K")
    parser.add_argument("--component-range", type=int, nargs=2, default=None, metavar=("KMIN", "KMAX"),
                        help=f"inclusive range of K for the BIC sweep (default: {low} to {high})")
    parser.add_argument("--criterion", choices=("standard", "paper"), default=_FILE_ONLY["criterion"],
                        help="BIC that chooses K: standard (every free parameter, default) or paper (-2 ln L + K ln n)")
    parser.add_argument("--search", choices=("grid", "coarse-to-fine"), default=_FILE_ONLY["search"],
                        help="grid fits every K (the whole BIC curve); coarse-to-fine about half of them")
    parser.add_argument("--rows", choices=TRAINING_ROWS, default=None,
                        help="rows to learn from: feasible by our exact checks (default; a dataset: held), held in "
                        "the file's last "
                        "validate, or all (a dataset whose grasps are all good by its maker's word, e.g. imported "
                        "BODex grasps)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the k-means initialization (default %(default)s)")
    parser.add_argument("--workers", type=int, default=None,
                        help="processes of the BIC sweep, or a dataset's objects (default: all cores)")
    parser.add_argument("--ray", metavar="auto|HOST:PORT", help="a dataset's objects as tasks on this Ray cluster")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    parser.add_argument("--out", metavar="MODEL.h5", help="model file to write (a grasp file's; required)")
    parser.set_defaults(handler=run_learn)


def _learn_dataset(args: argparse.Namespace) -> int:
    """``learn DIR``: the learn stage of a dataset."""
    from synergrasp.cli.dataset import print_summary
    from synergrasp.pipeline.dataset import LEARN_ROWS, LearnSettings, learn_dataset

    refused = [f"--{name.replace('_', '-')}" for name in ("out", "component_range") if getattr(args, name) is not None]
    refused += [f"--{name}" for name, default in _FILE_ONLY.items() if getattr(args, name) != default]
    if refused:
        raise InvalidParameterError(f"The '{refused[0]}' option applies to a grasp file. Got the dataset folder "
                                    f"{args.grasps} (its models are written into it).")
    rows = args.rows or "held"
    if rows not in LEARN_ROWS:
        raise InvalidParameterError(f"A dataset learns from its {' or '.join(LEARN_ROWS)} rows. Got --rows {rows}.")
    learning = LearnSettings(rows=rows, seed=args.seed,
                             **({} if args.synergies is None else {"synergies": args.synergies}))
    with progress("objects learned", 0, quiet=args.quiet or args.json) as bar:
        result = learn_dataset(args.grasps, learning, workers=args.workers, ray=args.ray, progress=bar)
    print_summary(result.index, args.grasps, args.json)
    return 0


def run_learn(args: argparse.Namespace) -> int:
    from pathlib import Path

    if Path(args.grasps).is_dir():
        return _learn_dataset(args)
    if args.out is None:
        raise InvalidParameterError("--out MODEL.h5 is required (the model file to write)")
    if args.ray is not None:
        raise InvalidParameterError("The '--ray' option applies to a dataset folder. Got the grasp file "
                                    f"{args.grasps}.")
    args.rows = args.rows or "feasible"
    from synergrasp.graspable.files import model_to_data
    from synergrasp.graspable.learning import learn_grasp_model, learn_summary, training_rows
    from synergrasp.graspable.paper import DEFAULT_COMPONENT_RANGE, PAPER_SYNERGIES
    from synergrasp.cli.inputs import read_grasp_input
    from synergrasp.io import write_model

    if args.method == "gmr" and args.synergies is not None:
        raise InvalidParameterError("The '--synergies' option applies to --method synergy only. Got --method gmr.")
    if args.components != "auto" and args.component_range is not None:
        raise InvalidParameterError("The '--component-range' option applies to --components auto only. "
                                    f"Got --components {args.components}.")
    grasps, _, _ = read_grasp_input(args.grasps)  # the model names the hand and object: they must load
    with progress("mixtures fitted", 0, quiet=args.quiet or args.json) as bar:
        model = learn_grasp_model(
            grasps,
            method=args.method,
            n_synergies=PAPER_SYNERGIES if args.synergies is None else args.synergies,
            n_components=args.components,
            criterion=args.criterion,
            component_range=tuple(args.component_range or DEFAULT_COMPONENT_RANGE),
            search=args.search,
            random_state=args.seed,
            workers=args.workers,
            progress=bar,
            rows=args.rows,
        )
    summary = learn_summary(model)
    training = len(training_rows(grasps, args.rows))
    data = model_to_data(model, hand=grasps.hand, object=grasps.object, joint_names=grasps.joint_names,
                         attrs={"source": str(args.grasps), "training_grasps": training, "training_rows": args.rows,
                                "seed": args.seed})
    write_model(args.out, data)
    report = {"model": str(args.out), "training_grasps": training, **summary.as_dict()}
    if args.json:
        print_json(report)
        return 0
    rows = [
        ("model", args.out),
        ("method", summary.method),
        ("training grasps", f"{training} {args.rows} of {len(grasps)}" if args.rows != "all" else str(training)),
        ("components K", f"{summary.n_components} (chosen by {summary.criterion})"),
    ]
    for criterion, count in summary.n_components_by_criterion.items():
        rows.append((f"  K by {criterion} BIC", count))
    if summary.explained_variance_ratio:
        ratios = ", ".join(f"{100 * r:.1f}" for r in summary.explained_variance_ratio)
        rows.append(("explained variance [%]", f"{ratios} (total {100 * sum(summary.explained_variance_ratio):.1f})"))
    rows.append(("threshold ln L", f"{summary.threshold:.4g}"))
    print_table(rows, ("learned", "value"))
    return 0
