"""The demo run: paper 1's and paper 2's pipelines, the foundation (robots), then metrics.json and report.html."""

from __future__ import annotations

import json
from pathlib import Path

from synergrasp import __version__
from synergrasp._validation import check_choice
from synergrasp.atomic import atomic_open
from synergrasp.environment import run_environment
from synergrasp.pipeline.foundation import robots_section
from synergrasp.pipeline.ledger import Ledger
from synergrasp.pipeline.paper1 import Paper1Settings, run_paper1
from synergrasp.pipeline.paper2 import Paper2Settings, run_paper2
from synergrasp.progress import Console
from synergrasp.report.html import Section, write_report

PAPERS = (1, 2)
EXPECTED_MINUTES = {None: 9, 1: 4, 2: 6}
"""[min] how long a fresh run takes on the 2-core reference machine of docs/benchmarks.md, by ``paper``, rounded up
(its step table: paper 1's steps 3.1 min, paper 2's 5.5 min, 8.6 min in all; that machine's speed drifts by 10 %
and more from hour to hour)."""


def run_demo(out: str | Path, *, paper: int | None = None, paper1: Paper1Settings | None = None,
             paper2: Paper2Settings | None = None, console: Console | None = None) -> dict:
    """Run the demo into folder ``out`` (created if needed) and return the metrics also written to metrics.json.

    Args:
        paper: 1 or 2 runs that paper's pipeline only; None runs both, then checks and renders the built-in robots.
        paper1: settings of paper 1's run (default: the paper's protocol, SVH on the LWR, its 10 grasps).
        paper2: settings of paper 2's run (default: the paper's protocol on the Barrett hand and the spray flask).
        console: where the run reports its steps and progress (default: standard output); the steps' wall times
            also go into the metrics (``step_seconds``).
    """
    if paper is not None:
        check_choice("paper", paper, PAPERS)
    out = Path(out)
    figures = out / "figures"
    figures.mkdir(parents=True, exist_ok=True)
    log = console or Console()
    log(f"synergrasp demo into {out}: about {EXPECTED_MINUTES[paper]} min on a 2-core machine (docs/benchmarks.md); "
        "the files this folder has from the same settings and code are reused")
    metrics: dict = {"synergrasp_version": __version__, "environment": run_environment()}
    sections: list[Section] = []
    ledger = Ledger(out)
    if paper in (None, 1):
        metrics["paper1"], p1_sections = run_paper1(out, figures, paper1 or Paper1Settings(), log, ledger)
        sections += p1_sections
    if paper in (None, 2):
        metrics["paper2"], p2_sections = run_paper2(out, figures, paper2 or Paper2Settings(), log, ledger)
        sections += p2_sections
    if paper is None:
        with log.step("robots"):
            checks, section = robots_section(figures, log, ledger)
        metrics["robots"] = checks
        sections.append(section)
    metrics["step_seconds"] = dict(log.steps)
    with atomic_open(out / "metrics.json", "w") as handle:
        json.dump(metrics, handle, indent=2, default=float)
    write_report(out / "report.html", "synergrasp demo",
                 f"synergrasp {__version__}: the papers' pipelines on the built-in defaults", sections)
    log("step times:")
    for line in log.step_table():
        log(line)
    log(f"done: {out / 'report.html'}")
    return metrics
