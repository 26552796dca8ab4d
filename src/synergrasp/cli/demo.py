"""``synergrasp demo``: the main job, on the built-in defaults."""

from __future__ import annotations

import argparse
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="run the papers' pipelines on the defaults into a folder, with report.html",
        description="Paper 1 on the SCHUNK SVH and the KUKA LWR 4+: synthetic human demonstrations -> mapping onto "
        "the robot (hand and arm synergies) -> the 50-network ensembles -> the 10 reach-to-grasps in MuJoCo. Paper 2 "
        "on the Barrett hand and the spray flask: generate -> learn (and the GMR baseline) -> synthesize -> evaluate "
        "-> validate in physics. Then figures, metrics.json and report.html. Re-running with the same --out keeps the "
        "steps that finished.",
    )
    parser.add_argument("--out", default="synergrasp-demo", metavar="DIR", help="run folder (default synergrasp-demo)")
    parser.add_argument("--paper", type=int, choices=(1, 2), help="run one paper's pipeline only")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0], metavar="N",
                        help="paper 1's demonstration seeds (default 0): the pipeline runs once per seed, the first "
                        "into DIR, the others into DIR/seeds/seed<N>, and the report shows the experiment per seed "
                        "and the spread (1.5-2 min a seed on 2 cores)")
    parser.add_argument("--workers", type=int, default=None, help="processes (default: all cores)")
    parser.add_argument("--quiet", action="store_true", help="print nothing but errors")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from synergrasp.pipeline import run_demo
    from synergrasp.pipeline.paper1 import Paper1Settings
    from synergrasp.pipeline.paper2 import Paper2Settings
    from synergrasp.progress import Console

    if args.paper == 2 and args.seeds != [0]:
        from synergrasp.errors import InvalidParameterError

        raise InvalidParameterError("The '--seeds' option is paper 1's; '--paper 2' runs paper 2 only.")
    paper1 = Paper1Settings(seed=args.seeds[0], further_seeds=tuple(args.seeds[1:]), workers=args.workers)
    run_demo(args.out, paper=args.paper, paper1=paper1,
             paper2=Paper2Settings(workers=args.workers), console=Console(sys.stdout, quiet=args.quiet))
    return 0
