"""The ``synergrasp demo`` run: the steps in order, their outputs in one run folder, resumable.

A step whose output file exists, is complete and was made with the same settings and code (the key recorded in
``RUN/steps.json``, :mod:`synergrasp.pipeline.ledger`) is not run again, so an interrupted demo picks up where it
stopped and a changed setting recomputes what depends on it. See :func:`run_demo`; each paper's pipeline is
:func:`run_paper1` (:class:`Paper1Settings`) and :func:`run_paper2` (:class:`Paper2Settings`).
"""

from synergrasp.pipeline.paper1 import Paper1Settings, run_paper1
from synergrasp.pipeline.paper2 import Paper2Settings, run_paper2
from synergrasp.pipeline.run import run_demo

__all__ = ["Paper1Settings", "Paper2Settings", "run_demo", "run_paper1", "run_paper2"]
