"""A dataset's summary page, ``DIR/summary.html``: per object its trials, feasible and held rates, what the learn and
synthesize stages made, failures with their error, and a grid of renders (each object's best grasp)."""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from synergrasp.errors import FileFormatError
from synergrasp.io import read_grasps
from synergrasp.io.dataset_index import DatasetIndex, IndexRow
from synergrasp.report.html import Section, Table, write_report

MAX_RENDERS = 48
"""Objects rendered on the page (the first ones of the index; the table lists them all)."""
RENDER_SIZE = (240, 180)
"""[px] width and height of each render."""
SUMMARY_FILE = "summary.html"


@dataclass(frozen=True)
class ObjectSummary:
    """One object's rows of the index, by stage (None where it has none)."""

    object: str
    key: str
    stages: dict[str, IndexRow]

    @property
    def generated(self) -> IndexRow | None:
        return self.done("generate")

    @property
    def validated(self) -> IndexRow | None:
        return self.done("validate")

    def done(self, stage: str) -> IndexRow | None:
        """The row of ``stage`` if it is done."""
        row = self.stages.get(stage)
        return row if row is not None and row.status == "done" else None

    @property
    def feasible_rate(self) -> float | None:
        """Feasible trials over generated ones."""
        row = self.generated
        return row.feasible / row.grasps if row is not None and row.grasps else None

    @property
    def held_rate(self) -> float | None:
        """Grasps held in physics over feasible ones."""
        row = self.validated
        return row.held / row.grasps if row is not None and row.grasps else None


def object_summaries(index: DatasetIndex) -> list[ObjectSummary]:
    """The index's rows grouped by object, in the index's order."""
    grouped: dict[str, ObjectSummary] = {}
    for row in index.rows:
        grouped.setdefault(row.key, ObjectSummary(row.object, row.key, {})).stages[row.stage] = row
    return list(grouped.values())


def _percent(value: float | None) -> str:
    return "" if value is None else f"{100 * value:.0f} %"


def _counts(row: IndexRow | None, column: str) -> str:
    """``column`` of ``row`` over its grasps ("" without a row)."""
    return "" if row is None else f"{getattr(row, column)}/{row.grasps}"


def _object_rows(objects: list[ObjectSummary]) -> list[list[object]]:
    rows = []
    for summary in objects:
        generated, validated = summary.generated, summary.validated
        learned, synthesized = summary.done("learn"), summary.done("synthesize")
        failures = "; ".join(f"{r.stage}: {r.error}" for r in summary.stages.values() if r.status == "failed")
        statuses = ", ".join(f"{stage} {row.status}" for stage, row in summary.stages.items() if row.status != "done")
        rows.append([summary.object, _counts(generated, "feasible"), _percent(summary.feasible_rate),
                     _counts(validated, "held"), _percent(summary.held_rate), learned.grasps if learned else "",
                     _counts(synthesized, "feasible"),
                     f"{sum(r.seconds for r in summary.stages.values()):.1f}", failures or statuses])
    return rows


def _best_grasp(folder: Path, summary: ObjectSummary):
    """The object's grasp to show, with its caption: the held grasp of the largest epsilon, else the feasible one
    of the largest epsilon, else None."""
    for row, verdict in ((summary.validated, "held"), (summary.generated, "feasible")):
        if row is None:
            continue
        try:
            grasps = read_grasps(folder / row.file)
        except FileFormatError:
            continue
        good = grasps.success if verdict == "held" else grasps.feasible
        if good is None or not np.any(good):
            continue
        chosen = np.flatnonzero(good)[np.argmax(grasps.epsilon[good])]
        return grasps, int(chosen), f"{verdict}, \u03b5 = {grasps.epsilon[chosen]:.3f}"
    return None


def _renders(folder: Path, hand_spec: str, objects: list[ObjectSummary], out: Path) -> tuple[list, str]:
    """PNG files in ``out`` of the first :data:`MAX_RENDERS` objects' best grasps, as report figures, and a note
    of what was left out."""
    from synergrasp.objects import get_object
    from synergrasp.robots import load_robot
    from synergrasp.sim.render import GraspRenderer, save_png

    hand, figures, skipped = load_robot(hand_spec), [], 0
    for number, summary in enumerate(objects[:MAX_RENDERS]):
        best = _best_grasp(folder, summary)
        if best is None:
            skipped += 1
            continue
        grasps, row, caption = best
        with GraspRenderer(hand, get_object(summary.object), width=RENDER_SIZE[0], height=RENDER_SIZE[1]) as renderer:
            image = renderer.render(grasps.joints[row], grasps.position[row], grasps.rotation[row])
        name = Path(summary.object.split("?")[0]).name if "/" in summary.object else summary.object
        figures.append((save_png(image, out / f"{number}.png"), f"{name}: {caption}", RENDER_SIZE[0]))
    notes = []
    if skipped:
        notes.append(f"{skipped} of the objects have no feasible grasp to show.")
    if len(objects) > MAX_RENDERS:
        notes.append(f"The first {MAX_RENDERS} of {len(objects)} objects are rendered.")
    return figures, " ".join(notes)


def write_dataset_summary(folder: str | os.PathLike[str], index: DatasetIndex, path: str | os.PathLike[str] | None
                          = None, *, renders: bool = True) -> Path:
    """Write the summary page of the dataset in ``folder`` (default ``DIR/summary.html``) and return its path.
    ``renders``: with the grid of renders (MuJoCo offscreen; without a GL context the page says so instead)."""
    folder = Path(folder)
    objects = object_summaries(index)
    generated = [s.generated for s in objects if s.generated is not None]
    validated = [s.validated for s in objects if s.validated is not None]
    trials, feasible = sum(r.grasps for r in generated), sum(r.feasible for r in generated)
    checked, held = sum(r.grasps for r in validated), sum(r.held for r in validated)
    overview = [f"{len(objects)} objects of hand {index.hand}; created {index.created}."]
    if trials:
        overview.append(f"{feasible} of {trials} trials feasible ({_percent(feasible / trials)}) over "
                        f"{len(generated)} generated objects.")
    if checked:
        overview.append(f"{held} of {checked} feasible grasps held in physics ({_percent(held / checked)}) over "
                        f"{len(validated)} validated objects.")
    table = Table(["object", "feasible / trials", "feasible", "held / feasible", "held", "learned from",
                   "synthesized feasible / trials", "time [s]", "status"], _object_rows(objects),
                  "Per object: the generate stage's feasible trials, the validate stage's grasps held in physics "
                  "(of the feasible ones), the rows the graspable space learned from and the synthesize stage's "
                  "feasible grasps; the time is that of all its stages.")
    sections = [Section("Objects", [" ".join(overview)], [table])]
    with tempfile.TemporaryDirectory() as scratch:
        if renders:
            from synergrasp.sim.render import RenderError

            try:
                figures, note = _renders(folder, index.hand, objects, Path(scratch))
            except RenderError as error:
                figures, note = [], f"No renders: {error}"
            sections.append(Section("Best grasp per object", [note] if note else [], figures=figures))
        return write_report(path or folder / SUMMARY_FILE, f"Dataset: {folder.name}",
                            f"synergrasp dataset summary, {len(objects)} objects, updated with the index", sections)
