"""A grasp dataset over many objects: every object's stages in worker processes, one shard per object and stage,
an index of them, re-runs that keep what is finished.

``DIR/objects/KEY/generate.h5`` holds an object's generated trials (a grasp file, its ``trial`` column included),
``DIR/objects/KEY/validate.h5`` its feasible grasps with the physics verdict (``success``), ``learn.h5`` its
graspable-space model and ``synthesize.h5`` the grasps synthesized from that model; ``DIR/index.h5``
(:mod:`synergrasp.io.dataset_index`) has a row per object and stage. The synergies are the hand's, not an
object's: the learn stage (:func:`learn_dataset`) first fits one synergy basis to the training rows of every
validated object, then each object's graspable space in that basis, so it runs once the validate stage of every
object is over (``build_dataset`` runs it after the others). Each object is one task of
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

from synergrasp._validation import check_choice, check_int, check_workers
from synergrasp.errors import FileFormatError, InvalidParameterError
from synergrasp.generate.engine import DEFAULT_RESTARTS
from synergrasp.generate.trials import DEFAULT_POSITIONS
from synergrasp.graspable.paper import PAPER_SYNERGIES, PAPER_TRIALS
from synergrasp.io import GraspWriter, read_grasps, write_grasps
from synergrasp.io.dataset_index import (REWRITE_INTERVAL, DatasetIndex, IndexRow, append_journal, index_path, now_utc,
                                         read_index, write_index)
from synergrasp.objects.collection import ObjectEntry
from synergrasp.parallel import ray_address, run_ray_tasks, run_tasks
from synergrasp.pipeline.ledger import step_key
from synergrasp.sim.options import ValidationOptions

STAGES = ("generate", "validate", "learn", "synthesize")
"""The stages of a dataset, in order; each reads the shard of the one before."""
DEFAULT_STAGES = ("generate", "validate")
"""The stages a dataset runs unless told."""
LEARN_STAGES = ("learn", "synthesize")
"""The stages that run after every object's earlier stages (they use the synergy basis of all objects)."""
LEARN_ROWS = ("held", "feasible")
"""The rows of an object's validate shard its graspable space learns from."""
SETTINGS_ATTR = "dataset_settings"
"""The attribute of a shard holding its settings hash."""
CHECKPOINT_INTERVAL = 5.0
"""[s] between checkpoints of a generate shard (an interrupted object resumes from its last one)."""


@dataclass(frozen=True)
class LearnSettings:
    """What decides the learn and synthesize shards.

    Attributes:
        synergies: synergies of the hand's basis, fitted to every validated object's training rows.
        rows: the rows of each validate shard to learn from (:data:`LEARN_ROWS`: held in physics, or all of them,
            the feasible ones).
        seed: the k-means initialization of each object's mixtures and the synthesis start poses.
        synthesis_trials: trials of the synthesize stage per object (paper 2's protocol).
    """

    synergies: int = PAPER_SYNERGIES
    rows: str = "held"
    seed: int = 0
    synthesis_trials: int = PAPER_TRIALS

    def __post_init__(self) -> None:
        check_int("synergies", self.synergies, minimum=1)
        check_choice("rows", self.rows, LEARN_ROWS)
        check_int("seed", self.seed, minimum=0)
        check_int("synthesis_trials", self.synthesis_trials, minimum=1)

    def basis_key(self, sources: Sequence[str]) -> str:
        """The hash of the synergy basis fitted to the validate shards whose hashes are ``sources``."""
        return step_key("dataset.synergies", {"synergies": self.synergies, "rows": self.rows}, *sources)

    def keys(self, basis: str, validate: str) -> dict[str, str]:
        """The hash of the learn and synthesize stages of an object whose validate shard has hash ``validate``,
        in the basis of hash ``basis``."""
        learn = step_key("dataset.learn", {"rows": self.rows, "seed": self.seed}, basis, validate)
        return {"learn": learn, "synthesize": step_key("dataset.synthesize", {"trials": self.synthesis_trials,
                                                                              "seed": self.seed}, learn)}


@dataclass(frozen=True)
class DatasetSettings:
    """What decides a dataset's shards (never the worker count).

    Attributes:
        hand: the hand (a built-in name, an MJCF path or ``menagerie:NAME``, with ``?sidecar=PATH``).
        stages: the stages to run, a leading part of :data:`STAGES` (default :data:`DEFAULT_STAGES`).
        trials: an object's trials unless its manifest row gives a count: ``positions`` start positions times
            ``ceil(trials / positions)`` orientations (so at least this many).
        positions: start positions per object (fewer if an object has fewer trials).
        seed: the start poses' jitter.
        restarts: re-tries of a failed trial (see ``synergrasp generate``).
        validation: the physics test of the validate stage (on each object's feasible grasps).
        learning: the learn and synthesize stages.
    """

    hand: str
    stages: tuple[str, ...] = DEFAULT_STAGES
    trials: int = 200
    positions: int = DEFAULT_POSITIONS
    seed: int = 0
    restarts: int = DEFAULT_RESTARTS
    validation: ValidationOptions = field(default_factory=ValidationOptions)
    learning: LearnSettings = field(default_factory=LearnSettings)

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
        """The settings hash of the generate and validate stages of ``entry`` (each includes the hash of the stage
        before; the later stages' hashes come from :meth:`LearnSettings.keys`)."""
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
    """A worker process's state: the dataset's settings and folder, and the hand, loaded once."""

    def __init__(self, settings: DatasetSettings, folder: Path):
        from synergrasp.robots import load_robot

        self.settings, self.folder = settings, folder
        self.hand = load_robot(settings.hand)


@dataclass(frozen=True)
class _ObjectTask:
    """The stages of one object to run now, the hash of each of its stages, and the hand's synergy basis (the
    learn stage's; None before it)."""

    entry: ObjectEntry
    stages: tuple[str, ...]
    keys: dict[str, str]
    basis: object = None


def _run_object(worker: _Worker, task: _ObjectTask) -> list[IndexRow]:
    """Run ``task``'s stages (the others are done); the rows of the stages that ran (the first failure ends the
    object's stages: the later ones need its shard)."""
    from synergrasp.objects import get_object

    entry, rows, obj = task.entry, [], None
    for stage in task.stages:
        path = shard_path(worker.folder, entry, stage)
        start = time.perf_counter()
        try:
            if obj is None:
                obj = get_object(entry.spec)
            counts = _STAGE_RUNNERS[stage](worker, task, obj, path)
        except Exception as error:  # noqa: BLE001 - a failing object is recorded, the others go on (not Ctrl-C)
            rows.append(_failed(entry, stage, task.keys[stage], error, time.perf_counter() - start))
            break
        rows.append(IndexRow(entry.spec, entry.key, stage, path.relative_to(worker.folder).as_posix(), "done",
                             *counts, time.perf_counter() - start, task.keys[stage]))
    return rows


def _failed(entry: ObjectEntry, stage: str, key: str, error: Exception, seconds: float = 0.0) -> IndexRow:
    """The index row of a stage that failed with ``error`` (its one-line message)."""
    message = " ".join(str(error).split()) or type(error).__name__
    return IndexRow(entry.spec, entry.key, stage, "", "failed", 0, 0, -1, seconds, key,
                    f"{type(error).__name__}: {message}")


def _generate(worker: _Worker, task: _ObjectTask, obj, path: Path) -> tuple[int, int, int]:
    """Generate the object's shard at ``path`` (resumed from an interrupted one); (rows, feasible, -1)."""
    from synergrasp.generate import generate_grasps

    settings, entry, key = worker.settings, task.entry, task.keys["generate"]
    positions, orientations = settings.grid(entry)
    resume = _unfinished(path, key) if path.exists() else None
    path.parent.mkdir(parents=True, exist_ok=True)
    attrs = {SETTINGS_ATTR: key}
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


def _validate(worker: _Worker, task: _ObjectTask, obj, path: Path) -> tuple[int, int, int]:
    """Validate the object's feasible generated grasps into the shard at ``path``; (rows, rows, held)."""
    from synergrasp.sim.validate import validate_grasp_set

    generated = read_grasps(shard_path(worker.folder, task.entry, "generate"))
    feasible = generated.select(np.flatnonzero(generated.feasible))
    validated, result = validate_grasp_set(feasible, worker.hand, obj, options=worker.settings.validation,
                                           workers=1)
    write_grasps(path, replace(validated, attrs={**validated.attrs, SETTINGS_ATTR: task.keys["validate"]}))
    return len(validated), len(validated), int(np.sum(result.success))


def _training_rows(folder: Path, entry: ObjectEntry, rows: str):
    """The rows of ``entry``'s validate shard its graspable space learns from (InvalidParameterError if none)."""
    from synergrasp.graspable.learning import training_rows

    return training_rows(read_grasps(shard_path(folder, entry, "validate")), rows)


def _learn(worker: _Worker, task: _ObjectTask, obj, path: Path) -> tuple[int, int, int]:
    """Fit the object's graspable space in the hand's basis into the model file at ``path``; (rows, rows, -1)."""
    from synergrasp.graspable.files import model_to_data
    from synergrasp.graspable.learning import learn_grasp_model
    from synergrasp.io import write_model

    learning = worker.settings.learning
    training = _training_rows(worker.folder, task.entry, learning.rows)
    model = learn_grasp_model(training, rows="all", synergy_basis=task.basis, random_state=learning.seed, workers=1)
    write_model(path, model_to_data(model, hand=training.hand, object=training.object,
                                    joint_names=training.joint_names,
                                    attrs={"training_grasps": len(training), "training_rows": learning.rows,
                                           "seed": learning.seed, SETTINGS_ATTR: task.keys["learn"]}))
    return len(training), len(training), -1


def _synthesize(worker: _Worker, task: _ObjectTask, obj, path: Path) -> tuple[int, int, int]:
    """Paper 2's synthesis protocol on the object's model into the grasp file at ``path``; (trials, feasible, -1)."""
    from synergrasp.graspable.files import model_from_data
    from synergrasp.graspable.synthesis_run import synthesize_grasps
    from synergrasp.io import read_model

    learning = worker.settings.learning
    data = read_model(shard_path(worker.folder, task.entry, "learn"))
    run = synthesize_grasps(model_from_data(data), worker.hand, obj, hand_name=worker.settings.hand,
                            object_name=task.entry.spec, n_trials=learning.synthesis_trials, seed=learning.seed)
    write_grasps(path, replace(run.grasps, attrs={**run.grasps.attrs, SETTINGS_ATTR: task.keys["synthesize"]}))
    return len(run.grasps), int(run.grasps.feasible.sum()), -1


_STAGE_RUNNERS = {"generate": _generate, "validate": _validate, "learn": _learn, "synthesize": _synthesize}


def _kept(row: IndexRow | None, folder: Path, key: str) -> IndexRow | None:
    """``row`` (a stage's row in the index, if any) if its shard is finished and still what the stage would make
    with settings hash ``key``, else None."""
    if row is None or row.status != "done" or row.settings != key or not (folder / row.file).is_file():
        return None
    return row


def _pending(entry: ObjectEntry, stage: str, key: str = "") -> IndexRow:
    """The row of a stage not run yet (``key``: the hash it will have, "" while it is not known)."""
    return IndexRow(entry.spec, entry.key, stage, "", "pending", 0, 0, -1, 0.0, key)


def _waiting(folder: Path, entry: ObjectEntry, stage: str, key: str) -> IndexRow:
    """The row of a stage still to run: ``partial`` with the rows of its interrupted shard, or ``pending``."""
    path = shard_path(folder, entry, stage)
    rows = _unfinished(path, key) if stage == "generate" and path.exists() else None
    if rows is None:
        return _pending(entry, stage, key)
    return IndexRow(entry.spec, entry.key, stage, path.relative_to(folder).as_posix(), "partial", len(rows),
                    int(rows.feasible.sum()), -1, 0.0, key)


class _Run:
    """One run over a dataset folder: the index as it stands (rewritten after each object), the counts, and the
    tasks spread over local processes or a Ray cluster."""

    def __init__(self, folder: Path, settings: DatasetSettings, index: DatasetIndex, *, workers: int,
                 ray: str | None, progress: Callable[[int, int], None] | None,
                 report: Callable[[IndexRow], None] | None):
        self.folder, self.settings, self.hand, self.created = folder, settings, index.hand, index.created
        self._rows = {(row.key, row.stage): row for row in index.rows}  # a dict keeps the index's order
        self.workers, self.ray, self.progress, self.report = workers, ray, progress, report
        self.ran = self.kept = self.failed = 0
        self.objects_done = self.objects_total = 0
        self.interrupted = False
        self._written = time.monotonic()

    def put(self, rows: Sequence[IndexRow]) -> None:
        """Put ``rows`` in the index: in its journal at once, the whole index rewritten at most every
        :data:`~synergrasp.io.dataset_index.REWRITE_INTERVAL` seconds (and by :meth:`save`)."""
        for row in rows:
            self._rows[(row.key, row.stage)] = row
        append_journal(index_path(self.folder), rows)
        if time.monotonic() - self._written > REWRITE_INTERVAL:
            self.save()

    def row(self, key: str, stage: str) -> IndexRow | None:
        """The row of object ``key``'s ``stage``, if there is one."""
        return self._rows.get((key, stage))

    @property
    def index(self) -> DatasetIndex:
        """The index as it stands."""
        return DatasetIndex(self.hand, tuple(self._rows.values()), self.created)

    def save(self) -> None:
        """Rewrite the whole index (its journal is then empty)."""
        write_index(index_path(self.folder), self.index)
        self._written = time.monotonic()

    def run(self, tasks: list[_ObjectTask]) -> None:
        """Run ``tasks``, putting each object's rows in the index as it finishes; on Ctrl-C the objects under way
        keep what their shards hold (``interrupted``), and KeyboardInterrupt is raised on."""
        self.objects_total += len(tasks)
        first = self.objects_done

        def finished(_: int, rows: list[IndexRow]) -> None:
            self.ran += len(rows)
            self.failed += sum(row.status == "failed" for row in rows)
            if self.report is not None:
                for row in rows:
                    self.report(row)
            self.put(rows)

        def progress(done: int, _: int) -> None:
            self.objects_done = first + done
            if self.progress is not None:
                self.progress(self.objects_done, self.objects_total)

        options = dict(setup=_Worker, setup_args=(self.settings, self.folder), on_result=finished,
                       progress=progress)
        try:
            if self.ray is None:
                run_tasks(_run_object, [(task,) for task in tasks], workers=self.workers, **options)
            else:
                run_ray_tasks(_run_object, [(task,) for task in tasks], address=self.ray, **options)
        except KeyboardInterrupt:
            self.interrupted = True
            self.put([_waiting(self.folder, task.entry, stage, task.keys[stage]) for task in tasks
                      for stage in task.stages if self.row(task.entry.key, stage).status == "pending"])
            raise

    def result(self) -> DatasetResult:
        return DatasetResult(self.index, self.ran, self.kept, self.failed, self.interrupted)


def _open_index(folder: Path, hand: str) -> DatasetIndex | None:
    """The index already in ``folder`` (None if there is none); one of another hand is refused."""
    path = index_path(folder)
    previous = read_index(path) if path.exists() else None
    if previous is not None and previous.hand != hand:
        raise InvalidParameterError(f"{folder} is a dataset of hand {previous.hand!r}; give another folder for "
                                    f"{hand!r}")
    return previous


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
        progress: called as ``progress(objects_done, objects_to_run)`` after each object's stages (the learn
            stages of all objects come after the others, and add to the count when they start).
        report: called with each stage's index row as it comes.

    Returns the index and the counts; on Ctrl-C the index keeps what finished (``interrupted``) and the objects
    under way keep their finished chunks for the next run.
    """
    workers = check_workers(workers)
    if ray is not None:
        ray = ray_address(ray)  # before anything is written
    folder = Path(folder).absolute()  # as the workers see it, wherever they run
    folder.mkdir(parents=True, exist_ok=True)
    previous = _open_index(folder, settings.hand)
    first = tuple(stage for stage in settings.stages if stage not in LEARN_STAGES)
    rows, tasks, kept = [], [], 0
    for entry in entries:
        keys, todo = settings.keys(entry), []
        for stage in first:
            row = None if todo or previous is None else _kept(previous.row(entry.key, stage), folder, keys[stage])
            if row is None:
                todo.append(stage)
                row = _waiting(folder, entry, stage, keys[stage])
            else:
                kept += 1
            rows.append(row)
        for stage in settings.stages[len(first):]:  # decided once the basis is known (learn_dataset)
            rows.append((None if previous is None else previous.row(entry.key, stage)) or _pending(entry, stage))
        if todo:
            tasks.append(_ObjectTask(entry, tuple(todo), keys))
    index = DatasetIndex(settings.hand, tuple(rows), previous.created if previous is not None else now_utc())
    write_index(index_path(folder), index)
    run = _Run(folder, settings, index, workers=workers, ray=ray, progress=progress, report=report)
    run.kept = kept
    try:
        run.run(tasks)
        if len(settings.stages) > len(first):
            _learn_objects(run, list(entries), settings.stages[len(first):])
    except KeyboardInterrupt:
        pass
    finally:
        run.save()
    return run.result()


def learn_dataset(folder: str | os.PathLike[str], learning: LearnSettings = LearnSettings(), *,
                  stages: tuple[str, ...] = ("learn",), workers: int | None = None, ray: str | None = None,
                  progress: Callable[[int, int], None] | None = None,
                  report: Callable[[IndexRow], None] | None = None) -> DatasetResult:
    """Run the learn stage (and ``synthesize`` if in ``stages``) of every object of the dataset in ``folder``
    whose validate stage is done, with ``learning`` (module docstring; the other arguments as
    :func:`build_dataset`'s).

    Raises:
        InvalidParameterError: ``folder`` has no index, or no object in it has a finished validate stage.
    """
    workers = check_workers(workers)
    if ray is not None:
        ray = ray_address(ray)
    folder = Path(folder).absolute()
    if not index_path(folder).is_file():
        raise InvalidParameterError(f"{folder} has no dataset index (index.h5); build it with synergrasp dataset")
    if tuple(stages) not in (("learn",), LEARN_STAGES):
        raise InvalidParameterError(f"The 'stages' parameter must be learn or learn, synthesize. Got "
                                    f"{', '.join(stages) or 'none'}.")
    index = read_index(index_path(folder))
    entries = list(dict.fromkeys(ObjectEntry(row.object) for row in index.rows))
    settings = DatasetSettings(hand=index.hand, learning=learning)
    run = _Run(folder, settings, index, workers=workers, ray=ray, progress=progress, report=report)
    try:
        _learn_objects(run, entries, tuple(stages))
    except KeyboardInterrupt:
        pass
    finally:
        run.save()
    return run.result()


def _learn_objects(run: _Run, entries: Sequence[ObjectEntry], stages: tuple[str, ...]) -> None:
    """The learn stages of ``entries``: the hand's synergy basis over the training rows of every object whose
    validate stage is done (an object with no such rows gets a failed learn row), then each object's stages."""
    from synergrasp.synergy import SynergyBasis

    learning = run.settings.learning
    sources, joints, failures = [], [], []
    for entry in entries:
        validated = run.row(entry.key, "validate")
        if validated is None or validated.status != "done":
            continue
        try:
            joints.append(_training_rows(run.folder, entry, learning.rows).joints)
            sources.append((entry, validated.settings))
        except (InvalidParameterError, FileFormatError) as error:
            failures.append(_failed(entry, "learn", "", error))
    if not sources:
        raise InvalidParameterError(f"The dataset in {run.folder} must have an object with {learning.rows} "
                                    "validated grasps to learn from. Got none.")
    basis = SynergyBasis(n_synergies=learning.synergies).fit(np.concatenate(joints))
    basis_key = learning.basis_key([key for _, key in sources])
    tasks = []
    for entry, validated in sources:
        keys, todo = learning.keys(basis_key, validated), []
        for stage in stages:
            if todo or _kept(run.row(entry.key, stage), run.folder, keys[stage]) is None:
                todo.append(stage)
            else:
                run.kept += 1
        if todo:
            tasks.append(_ObjectTask(entry, tuple(todo), keys, basis))
    later = LEARN_STAGES[LEARN_STAGES.index(stages[-1]) + 1:]  # stages not run now whose input is remade
    pending = []
    for task in tasks:
        pending += [_pending(task.entry, stage, task.keys[stage]) for stage in task.stages]
        pending += [_pending(task.entry, stage) for stage in later if run.row(task.entry.key, stage)]
    run.put(failures + pending)
    run.run(tasks)
