"""``synergrasp mnn train | evaluate | predict``: paper 1's multiple neural networks (object -> synergy coefficients)."""

from __future__ import annotations

import argparse

from synergrasp.cli.output import print_json, print_table, require_png
from synergrasp.ensemble import (ACTIVATIONS, PAPER_RATIO, STOP_REASONS, evaluate_grasp_networks, predict_grasp,
                                 train_grasp_networks)
from synergrasp.ensemble.grasp_networks import HELD_OUT_FRACTION


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("mnn", help="paper 1's multiple neural networks: object size -> synergies")
    commands = parser.add_subparsers(dest="mnn_command", metavar="SUBCOMMAND", parser_class=type(parser))
    parser.set_defaults(handler=lambda args: parser.error("choose a subcommand: train, evaluate, predict"))

    train = commands.add_parser("train", help="train the hand and arm ensembles on a robot grasp file or a dataset")
    train.add_argument("grasps", help="robot grasp file written by 'synergrasp map', or a dataset folder written by "
                                      "'synergrasp dataset' (one row per object: its strongest held grasp)")
    train.add_argument("--out", required=True, help="model file to write (.h5)")
    train.add_argument("--nets", type=int, default=50, help="networks per ensemble (default %(default)s)")
    train.add_argument("--activation", choices=ACTIVATIONS, default="tansig", help="hidden transfer function")
    train.add_argument("--held-out", type=float, default=HELD_OUT_FRACTION,
                       help=f"share of each family's objects kept out of training (default {HELD_OUT_FRACTION})")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument("--json", action="store_true")
    train.set_defaults(handler=run_train)

    evaluate = commands.add_parser("evaluate", help="each network's and the ensemble's MSE on the held-out objects")
    evaluate.add_argument("model", help="model file written by 'synergrasp mnn train'")
    evaluate.add_argument("--json", action="store_true")
    evaluate.add_argument("--figure", help="write paper 1's figure 3 (PNG) here")
    evaluate.set_defaults(handler=run_evaluate)

    predict = commands.add_parser("predict", help="synergy coefficients, SVH joints and palm pose for an object")
    predict.add_argument("model", help="model file written by 'synergrasp mnn train'")
    predict.add_argument("--object", required=True, help="object spec, e.g. cylinder:diameter=0.05,height=0.2")
    predict.add_argument("--grasp", required=True,
                         help="grasp type: power, precision (sphere, cylinder), lateral (box)")
    predict.add_argument("--json", action="store_true")
    predict.set_defaults(handler=run_predict)


def run_train(args: argparse.Namespace) -> int:
    from pathlib import Path

    from synergrasp.ensemble import HandCoupling
    from synergrasp.ensemble.files import write_mnn
    from synergrasp.robots import load_robot

    if Path(args.grasps).is_dir():
        from synergrasp.pipeline.dataset_networks import dataset_coupling, dataset_robot_grasps

        grasps = dataset_robot_grasps(args.grasps)
        coupling = dataset_coupling(grasps)
    else:
        from synergrasp.io.robot_grasps import read_robot_grasps

        grasps = read_robot_grasps(args.grasps)
        coupling = HandCoupling.from_robot(load_robot(str(grasps.attrs.get("hand", "schunk_svh"))))
    networks = train_grasp_networks(grasps, coupling, args.nets, held_out_fraction=args.held_out,
                                    random_state=args.seed, activation=args.activation)
    write_mnn(args.out, networks)
    usable = len(grasps.held())  # rows whose placed grasp held in physics: the only ones trained on or held out
    summary = {"out": args.out, "networks": args.nets, "training_rows": usable - len(networks.held_out.features),
               "rows_not_holding": len(grasps) - usable,
               "held_out_objects": sorted(set(networks.held_out.object_spec))}
    for name, ensemble in (("hand", networks.hand), ("arm", networks.arm)):
        summary[f"epochs_{name}"] = ensemble.epochs_
        summary[f"stop_reasons_{name}"] = {r: int((ensemble.stop_reason_ == k).sum()) for k, r in
                                           enumerate(STOP_REASONS) if (ensemble.stop_reason_ == k).any()}
    if args.json:
        print_json(summary)
    else:
        print(f"{args.nets} hand and {args.nets} arm networks trained on {summary['training_rows']} grasps "
              f"({len(summary['held_out_objects'])} objects held out; {summary['rows_not_holding']} grasps left out "
              f"that do not hold in physics) -> {args.out}")
    return 0


def run_evaluate(args: argparse.Namespace) -> int:
    from synergrasp.ensemble.files import read_mnn

    require_png("figure", args.figure)
    evaluation = evaluate_grasp_networks(read_mnn(args.model))
    if args.figure:
        from synergrasp.report.figures import save_figure
        from synergrasp.report.paper1_figures import network_mse_figure

        save_figure(network_mse_figure(evaluation), args.figure)
    result = {"held_out_rows": evaluation.n_rows, "held_out_objects": evaluation.objects}
    for part in ("hand", "arm"):
        ratio = getattr(evaluation, f"ratio_{part}")
        result |= {f"mse_individual_{part}": getattr(evaluation, f"mse_individual_{part}"),
                   f"mse_ensemble_{part}": getattr(evaluation, f"mse_ensemble_{part}"),
                   f"ratio_best_network_to_ensemble_{part}": ratio,
                   f"ensemble_10x_better_{part}": bool(ratio >= PAPER_RATIO)}
    if args.json:
        print_json(result)
        return 0
    rows = []
    for part in ("hand", "arm"):
        individual = getattr(evaluation, f"mse_individual_{part}")
        rows.append((part, f"{individual.min():.4g}", f"{individual.mean():.4g}", f"{individual.max():.4g}",
                     f"{getattr(evaluation, f'mse_ensemble_{part}'):.4g}",
                     f"{getattr(evaluation, f'ratio_{part}'):.3g}"))
    print(f"MSE on {evaluation.n_rows} held-out grasps of {len(evaluation.objects)} objects")
    print_table(rows, ("network", "best", "mean", "worst", "ensemble", "best/ensemble"))
    return 0


def run_predict(args: argparse.Namespace) -> int:
    from synergrasp.ensemble.files import read_mnn

    networks = read_mnn(args.model)
    prediction = predict_grasp(networks, args.object, args.grasp)
    result = {"object": args.object, "grasp": args.grasp, "features": prediction.features,
              "hand_synergies": prediction.hand_synergies, "hand_synergies_spread": prediction.hand_spread,
              "motors": dict(zip(networks.coupling.motor_names, prediction.motors)),
              "joints": dict(zip(networks.coupling.joint_names, prediction.joints)),
              "arm_synergies": {"alpha_p": prediction.arm_synergies[0], "alpha_eps": prediction.arm_synergies[1]},
              "arm_synergies_spread": prediction.arm_spread,
              "palm_position": prediction.palm_position, "palm_quaternion": prediction.palm_quaternion}
    if args.json:
        print_json(result)
        return 0
    print(f"{args.grasp} grasp of {args.object}")
    print(f"  hand synergies: {' '.join(f'{v:.4f}' for v in prediction.hand_synergies)}")
    print(f"  palm position in the object frame [m]: {' '.join(f'{v:.4f}' for v in prediction.palm_position)}")
    print(f"  palm quaternion (w, x, y, z): {' '.join(f'{v:.4f}' for v in prediction.palm_quaternion)}")
    print_table([(n, f"{v:.4f}") for n, v in zip(networks.coupling.joint_names, prediction.joints)],
                ("joint", "angle [rad]"))
    return 0
