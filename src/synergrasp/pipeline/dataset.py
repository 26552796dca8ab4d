"""A grasp dataset over many objects: every object's stages in worker processes, one shard per object and stage,
an index of them, re-runs that keep what is finished.

``DIR/objects/KEY/generate.h5`` holds an object's generated trials (a grasp file, its ``trial`` column included)
and ``DIR/objects/KEY/validate.h5`` its feasible grasps with the physics verdict (``success``); ``DIR/index.h5``
(:mod:`synergrasp.io.dataset_index`) has a row per object and stage. Each object is one task of
:func:`synergrasp.parallel.run_tasks` (its stages run in the worker, one process each; the worker writes the
object's shards, the driver the index), so ``workers`` processes, or the CPUs of a Ray cluster
(:func:`synergrasp.parallel.run_ray_tasks`), take objects as they come free, and the shards do not depend on the
worker count or on where they ran.

A stage's shard is kept when its index row is ``done`` with the settings hash the stage has now
(:func:`synergrasp.pipeline.ledger.step_key` of its settings, the object, the hand and the shard it reads). An
interrupted generate shard (its finished chunks, checkpointed every few seconds, with ``complete`` False and the
hash in its attributes) is resumed from those chunks. An object whose stage fails (a broken mesh) gets a ``failed``
row with the one-line error, and the others go on.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from synergrasp._validation import check_int, check_workers
from synergrasp.errors import FileFormatError, InvalidParameterError
from synergrasp.generate.engine import DEFAULT_RESTARTS
from synergrasp.generate.trials import DEFAULT_POSITIONS
from synergrasp.io import GraspWriter, read_grasps, write_grasps
from synergrasp.io.dataset_index import DatasetIndex, IndexRow, index_path, now_utc, read_index, write_index
from synergrasp.objects.collection import ObjectEntry
from synergrasp.parallel import ray_address, run_ray_tasks, run_tasks
from synergrasp.pipeline.ledger import step_key
from synergrasp.sim.options import ValidationOptions

STAGES = ("generate", "validate")
"""The stages of a dataset, in order; each reads the shard of the one before."""
SETTINGS_ATTR = "dataset_settings"
"""The attribute of a shard holding its settings hash."""
CHECKPOINT_INTERVAL = 5.0
"""[s] between checkpoints of a generate shard (an interrupted object resumes from its last one)."""


@dataclass(frozen=True)
class DatasetSettings:
    """What decides a dataset's shards (never the worker count).

    Attributes:
        hand: the hand (a built-in name, an MJCF path or ``menagerie:NAME``, with ``?sidecar=PATH``).
        stages: the stages to run, a leading part of :data:`STAGES`.
        trials: an object's trials unless its manifest row gives a count: ``positions`` start positions times
            ``ceil(trials / positions)`` orientations (so at least this many).
        positions: start positions per object (fewer if an object has fewer trials).
        seed: the start poses' jitter.
        restarts: re-tries of a failed trial (see ``synergrasp generate``).
        validation: the physics test of the validate stage (on each object's feasible grasps).
    """

    hand: str
    stages: tuple[str, ...] = STAGES
    trials: int = 200
    positions: int = DEFAULT_POSITIONS
    seed: int = 0
    restarts: int = DEFAULT_RESTARTS
    validation: ValidationOptions = field(default_factory=ValidationOptions)

    def __post_init__(self) -> None:
        check_int("trials", self.trials, minimum=1)
        check_int("positions", self.positions, minimum=1)
        check_int("seed", self.seed, minimum=0)
        check_int("restarts", self.restarts, minimum=0)
        if not self.stages or tuple(self.stages) != STAGES[:len(self.stages)]:
            raise InvalidParameterError(f"The 'stages' parameter must be a leading part of {', '.join(STAGES)} "
                                        f"(a stage reads the one before). Got {', '.join(self.stages) or 'none'}.")

    def grid(self, entry: ObjectEntry) -> tuple[int, int]:
        """(positions, orientations) of ``entry``'s trials."""
        count = entry.count or self.trials
        positions = min(self.positions, count)
        return positions, math.ceil(count / positions)

    def keys(self, entry: ObjectEntry) -> dict[str, str]:
        """The settings hash of each stage of ``entry`` (each includes the hash of the stage before)."""
        positions, orientations = self.grid(entry)
        generate = step_key("dataset.generate", {"hand": self.hand, "object": entry.spec, "positions": positions,
                                                 "orientations": orientations, "seed": self.seed,
                                                 "restarts": self.restarts})
        return {"generate": generate, "validate": step_key("dataset.validate", self.validation, generate)}


def shard_path(folder: Path, entry: ObjectEntry, stage: str) -> Path:
    """Where ``entry``'s shard of ``stage`` is, in dataset folder ``folder``."""
    return folder / "objects" / entry.key / f"{stage}.h5"


@dataclass(frozen=True)
class DatasetResult:
    """A dataset run: its index, and how many stages ran now, were kept and failed."""

    index: DatasetIndex
    ran: int
    kept: int
    failed: int
    interrupted: bool = False


def _unfinished(path: Path, key: str):
    """The rows of an interrupted generate shard made with settings hash ``key``, or None."""
    try:
        rows = read_grasps(path)
    except FileFormatError:
        return None
    if rows.attrs.get(SETTINGS_ATTR) != key or bool(rows.attrs.get("complete", True)):
        return None
    return rows


class _Worker:
    """A worker process's state: the hand, loaded once."""

    def __init__(self, settings: DatasetSettings, folder: Path):
        from synergrasp.robots import load_robot

        self.settings, self.folder = settings, folder
        self.hand = load_robot(settings.hand)


def _run_object(worker: _Worker, entry: ObjectEntry, stages: tuple[str, ...]) -> list[IndexRow]:
    """Run ``stages`` of ``entry`` (the others are done); the rows of the stages that ran (the first failure ends
    the object's stages: the later ones need its shard)."""
    from synergrasp.objects import get_object

    settings, rows = worker.settings, []
    keys = settings.keys(entry)
    obj = None
    for stage in stages:
        path = shard_path(worker.folder, entry, stage)
        start = time.perf_counter()
        try:
            if obj is None:
                obj = get_object(entry.spec)
            counts = (_generate if stage == "generate" else _validate)(worker, entry, obj, path, keys)
        except Exception as error:  # noqa: BLE001 - a failing object is recorded, the others go on (not Ctrl-C)
            message = " ".join(str(error).split()) or type(error).__name__
            rows.append(IndexRow(entry.spec, entry.key, stage, "", "failed", 0, 0, -1,
                                 time.perf_counter() - start, keys[stage], f"{type(error).__name__}: {message}"))
            break
        rows.append(IndexRow(entry.spec, entry.key, stage, path.relative_to(worker.folder).as_posix(), "done",
                             *counts, time.perf_counter() - start, keys[stage]))
    return rows


def _generate(worker: _Worker, entry: ObjectEntry, obj, path: Path, keys: dict[str, str]) -> tuple[int, int, int]:
    """Generate ``entry``'s shard at ``path`` (resumed from an interrupted one); (rows, feasible, -1)."""
    from synergrasp.generate import generate_grasps

    settings = worker.settings
    positions, orientations = settings.grid(entry)
    resume = _unfinished(path, keys["generate"]) if path.exists() else None
    path.parent.mkdir(parents=True, exist_ok=True)
    attrs = {SETTINGS_ATTR: keys["generate"]}
    writer: GraspWriter | None = None

    def checkpoint(chunk) -> None:
        nonlocal writer
        if writer is None:
            writer = GraspWriter(path, hand=chunk.hand, object=chunk.object, joint_names=chunk.joint_names,
                                 attrs={**chunk.attrs, **attrs}, checkpoint_interval=CHECKPOINT_INTERVAL)
            if resume is not None:
                writer.append(replace(resume, attrs=chunk.attrs))
        writer.append(chunk)

    grasps = generate_grasps(worker.hand, obj, positions=positions, orientations=orientations, seed=settings.seed,
                             restarts=settings.restarts, workers=1, checkpoint=checkpoint, hand_name=settings.hand,
                             object_name=entry.spec, resume=resume)
    interrupted = bool(grasps.attrs.get("interrupted", False))
    write_grasps(path, replace(grasps, attrs={**grasps.attrs, **attrs}), {"complete": not interrupted})
    if interrupted:
        raise KeyboardInterrupt
    return len(grasps), int(grasps.feasible.sum()), -1


def _validate(worker: _Worker, entry: ObjectEntry, obj, path: Path, keys: dict[str, str]) -> tuple[int, int, int]:
    """Validate ``entry``'s feasible generated grasps into the shard at ``path``; (rows, rows, held)."""
    from synergrasp.sim.validate import validate_grasp_set

    generated = read_grasps(shard_path(worker.folder, entry, "generate"))
    feasible = generated.select(np.flatnonzero(generated.feasible))
    validated, result = validate_grasp_set(feasible, worker.hand, obj, options=worker.settings.validation,
                                           workers=1)
    write_grasps(path, replace(validated, attrs={**validated.attrs, SETTINGS_ATTR: keys["validate"]}))
    return len(validated), len(validated), int(np.sum(result.success))


def _kept(index: DatasetIndex | None, folder: Path, entry: ObjectEntry, stage: str, key: str) -> IndexRow | None:
    """The index row of a finished shard that is still what the stage would make, or None."""
    row = None if index is None else index.row(entry.key, stage)
    if row is None or row.status != "done" or row.settings != key or not (folder / row.file).is_file():
        return None
    return row


def _waiting(folder: Path, entry: ObjectEntry, stage: str, key: str) -> IndexRow:
    """The row of a stage still to run: ``partial`` with the rows of its interrupted shard, or ``pending``."""
    path = shard_path(folder, entry, stage)
    rows = _unfinished(path, key) if stage == "generate" and path.exists() else None
    if rows is None:
        return IndexRow(entry.spec, entry.key, stage, "", "pending", 0, 0, -1, 0.0, key)
    return IndexRow(entry.spec, entry.key, stage, path.relative_to(folder).as_posix(), "partial", len(rows),
                    int(rows.feasible.sum()), -1, 0.0, key)


def build_dataset(entries: Sequence[ObjectEntry], folder: str | os.PathLike[str], settings: DatasetSettings, *,
                  workers: int | None = None, ray: str | None = None,
                  progress: Callable[[int, int], None] | None = None,
                  report: Callable[[IndexRow], None] | None = None) -> DatasetResult:
    """Run ``settings.stages`` on every object of ``entries`` into dataset folder ``folder`` (module docstring).

    Args:
        entries: the objects (:func:`synergrasp.objects.collection.collect_objects`).
        folder: the dataset folder (made if missing); an index of another hand there is refused.
        settings: what decides the shards.
        workers: processes (None: every core; 1: here).
        ray: run the objects as tasks on this Ray cluster instead (``auto`` or ``HOST:PORT``; ``workers`` does
            not apply: the cluster's CPUs decide). The shard folder must be one the cluster's workers write to.
        progress: called as ``progress(objects_done, objects_to_run)`` after each object.
        report: called with each stage's index row as it comes.

    Returns the index and the counts; on Ctrl-C the index keeps what finished (``interrupted``) and the objects
    under way keep their finished chunks for the next run.
    """
    workers = check_workers(workers)
    if ray is not None:
        ray = ray_address(ray)  # before anything is written
    folder = Path(folder).absolute()  # as the workers see it, wherever they run
    folder.mkdir(parents=True, exist_ok=True)
    path = index_path(folder)
    previous = read_index(path) if path.exists() else None
    if previous is not None and previous.hand != settings.hand:
        raise InvalidParameterError(f"{folder} is a dataset of hand {previous.hand!r}; give another folder for "
                                    f"{settings.hand!r}")
    index = DatasetIndex(settings.hand, (), previous.created if previous is not None else now_utc())
    tasks, kept = [], 0
    for entry in entries:
        keys, todo = settings.keys(entry), []
        for stage in settings.stages:
            row = None if todo else _kept(previous, folder, entry, stage, keys[stage])
            if row is None:
                todo.append(stage)
                row = _waiting(folder, entry, stage, keys[stage])
            else:
                kept += 1
            index = index.with_row(row)
        if todo:
            tasks.append((entry, tuple(todo)))
    write_index(path, index)
    ran = failed = 0

    def finished(_: int, rows: list[IndexRow]) -> None:
        nonlocal index, ran, failed
        for row in rows:
            index = index.with_row(row)
            ran += 1
            failed += row.status == "failed"
            if report is not None:
                report(row)
        write_index(path, index)

    interrupted = False
    try:
        if ray is None:
            run_tasks(_run_object, tasks, workers=workers, setup=_Worker, setup_args=(settings, folder),
                      on_result=finished, progress=progress)
        else:
            run_ray_tasks(_run_object, tasks, address=ray, setup=_Worker, setup_args=(settings, folder),
                          on_result=finished, progress=progress)
    except KeyboardInterrupt:
        interrupted = True
        for entry, stages in tasks:  # the objects under way: what their shards kept
            for stage in stages:
                if index.row(entry.key, stage).status == "pending":
                    index = index.with_row(_waiting(folder, entry, stage, settings.keys(entry)[stage]))
        write_index(path, index)
    return DatasetResult(index, ran, kept, failed, interrupted)
