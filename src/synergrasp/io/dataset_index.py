"""A dataset's index, ``DIR/index.h5``: one row per object and stage, with a journal of the rows that changed since
it was last rewritten.

The driver of a run appends each finished object's rows to ``DIR/index.journal`` (a JSON object per line, flushed
to disk) and rewrites the index whole, atomically, at most every :data:`REWRITE_INTERVAL` seconds and at the end,
then removes the journal: a rewrite of 10,000 rows takes about half a second, an append a fraction of a
millisecond. :func:`read_index` applies the journal to the index, so a run under way, or one whose driver was
killed, is read with every row it had written (a line torn by the kill is left out).

HDF5 format ``synergrasp.dataset_index`` version 1; columns (datasets of equal length N):

- ``object`` (str): the object's spec as listed; ``key`` (str): its shard folder's name (``DIR/objects/KEY``);
- ``stage`` (str): ``generate`` or ``validate``; ``file`` (str): the shard, relative to ``DIR`` ("" if none);
- ``status`` (str): ``pending`` (not run yet), ``partial`` (interrupted: the shard holds its finished trials, and
  the next run resumes from them), ``done`` or ``failed``;
- ``grasps``, ``feasible``, ``held`` (int64): rows of the shard, feasible rows, rows held in physics (-1 where the
  stage does not say);
- ``seconds`` (float64): the stage's wall time [s]; ``settings`` (str): the hash of what decides the shard's
  content (the stage's settings, the object, the hand, the shard it reads and the code version), so a re-run keeps
  a shard only when its hash is the one it would have now;
- ``error`` (str): the one-line error of a failed stage ("" otherwise).

Attributes: ``hand`` (the hand spec), ``created`` and ``updated`` (ISO 8601 UTC).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from dataclasses import asdict, astuple, dataclass, fields
from datetime import datetime, timezone
from functools import cached_property
from pathlib import Path

import numpy as np

from synergrasp.io._hdf5 import file_error, open_for_reading, open_for_writing, read_array, read_strings, write_strings

INDEX_FORMAT = "synergrasp.dataset_index"
INDEX_VERSION = 1
STATUSES = ("pending", "partial", "done", "failed")
REWRITE_INTERVAL = 10.0
"""[s] at most between two whole rewrites of the index during a run (the journal holds the rows in between)."""


@dataclass(frozen=True)
class IndexRow:
    """One object's stage (see the module docstring for the fields)."""

    object: str
    key: str
    stage: str
    file: str
    status: str
    grasps: int
    feasible: int
    held: int
    seconds: float
    settings: str
    error: str = ""


_TEXT = tuple(f.name for f in fields(IndexRow) if f.type == "str")
_INTEGER = ("grasps", "feasible", "held")


@dataclass(frozen=True)
class DatasetIndex:
    """The rows of an index and its hand."""

    hand: str
    rows: tuple[IndexRow, ...]
    created: str = ""

    @cached_property
    def _positions(self) -> dict[tuple[str, str], int]:
        return {(row.key, row.stage): i for i, row in enumerate(self.rows)}

    def row(self, key: str, stage: str) -> IndexRow | None:
        """The row of object ``key``'s ``stage``, if there is one."""
        position = self._positions.get((key, stage))
        return None if position is None else self.rows[position]

    def with_rows(self, rows: Iterable[IndexRow]) -> DatasetIndex:
        """This index with each of ``rows`` in place of the row of its object and stage (or added at the end)."""
        merged, positions = list(self.rows), dict(self._positions)
        for row in rows:
            position = positions.setdefault((row.key, row.stage), len(merged))
            if position == len(merged):
                merged.append(row)
            else:
                merged[position] = row
        return DatasetIndex(self.hand, tuple(merged), self.created)


def now_utc() -> str:
    """The time now, ISO 8601 UTC to the second (the index's ``created`` and ``updated``)."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def journal_path(path: str | os.PathLike[str]) -> Path:
    """The journal of the index at ``path``."""
    return Path(path).with_suffix(".journal")


def append_journal(path: str | os.PathLike[str], rows: Iterable[IndexRow]) -> None:
    """Append ``rows`` to the journal of the index at ``path`` (flushed to disk before returning)."""
    with open(journal_path(path), "a", encoding="utf-8") as journal:
        journal.write("".join(json.dumps(asdict(row)) + "\n" for row in rows))
        journal.flush()
        os.fsync(journal.fileno())


def _journal_rows(path: Path) -> list[IndexRow]:
    """The rows of the journal of the index at ``path`` (none if it has none; a torn or foreign line is left out)."""
    try:
        lines = journal_path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return []
    rows = []
    for line in lines:
        try:
            row = IndexRow(**json.loads(line))
        except (ValueError, TypeError):
            continue
        if row.status in STATUSES:
            rows.append(row)
    return rows


def write_index(path: str | os.PathLike[str], index: DatasetIndex) -> None:
    """Write ``index`` to ``path`` atomically, then remove its journal (whose rows it holds)."""
    columns = list(zip(*(astuple(row) for row in index.rows))) if index.rows else [()] * len(fields(IndexRow))
    with open_for_writing(path, INDEX_FORMAT, INDEX_VERSION) as handle:
        handle.attrs["hand"] = index.hand
        handle.attrs["created"] = index.created or now_utc()
        handle.attrs["updated"] = now_utc()
        for field, values in zip(fields(IndexRow), columns):
            if field.name in _TEXT:
                write_strings(handle, field.name, values)
            else:
                handle.create_dataset(field.name, data=np.array(values, dtype=np.int64 if field.name in _INTEGER
                                                                else np.float64))
    journal_path(path).unlink(missing_ok=True)


def read_index(path: str | os.PathLike[str]) -> DatasetIndex:
    """The index at ``path``, with the rows of its journal.

    Raises:
        FileFormatError: not an index file, or a column missing, of another length or with an unknown status.
    """
    with open_for_reading(path, INDEX_FORMAT, INDEX_VERSION) as handle:
        hand = handle.attrs.get("hand")
        if not isinstance(hand, str):
            raise file_error(path, "attribute 'hand' is missing")
        columns = {}
        for field in fields(IndexRow):
            node = handle.get(field.name)
            if node is None:
                raise file_error(path, f"dataset {field.name!r} is missing")
            try:
                values = read_strings(node) if field.name in _TEXT else read_array(node)
            except Exception as error:  # noqa: BLE001 - any unreadable column is a broken index
                raise file_error(path, f"dataset {field.name!r}: {error}") from None
            if field.name not in _TEXT:
                if values.ndim != 1 or (field.name in _INTEGER and values.dtype.kind not in "iu"):
                    kind = "integers" if field.name in _INTEGER else "numbers"
                    raise file_error(path, f"dataset {field.name!r} must be one row of {kind}, got "
                                           f"{values.dtype} of shape {values.shape}")
                values = values.tolist()
            columns[field.name] = values
        lengths = {len(values) for values in columns.values()}
        if len(lengths) > 1:
            raise file_error(path, "its columns have different lengths")
        rows = tuple(IndexRow(*values) for values in zip(*columns.values()))
        bad = next((r.status for r in rows if r.status not in STATUSES), None)
        if bad is not None:
            raise file_error(path, f"unknown status {bad!r}")
        created = str(handle.attrs.get("created", ""))
    return DatasetIndex(hand, rows, created).with_rows(_journal_rows(Path(path)))


def index_path(folder: str | os.PathLike[str]) -> Path:
    """Where the index of dataset folder ``folder`` is."""
    return Path(folder) / "index.h5"
