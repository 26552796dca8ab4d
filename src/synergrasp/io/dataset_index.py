"""A dataset's index, ``DIR/index.h5``: one row per object and stage, rewritten whole (atomically) as shards finish.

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

import os
from dataclasses import astuple, dataclass, fields
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from synergrasp.io._hdf5 import file_error, open_for_reading, open_for_writing, read_array, read_strings, write_strings

INDEX_FORMAT = "synergrasp.dataset_index"
INDEX_VERSION = 1
STATUSES = ("pending", "partial", "done", "failed")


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

    def row(self, key: str, stage: str) -> IndexRow | None:
        """The row of object ``key``'s ``stage``, if there is one."""
        return next((r for r in self.rows if r.key == key and r.stage == stage), None)

    def with_row(self, row: IndexRow) -> DatasetIndex:
        """This index with ``row`` in place of the row of its object and stage (or added at the end)."""
        rows = [r for r in self.rows if (r.key, r.stage) != (row.key, row.stage)]
        position = next((i for i, r in enumerate(self.rows) if (r.key, r.stage) == (row.key, row.stage)), len(rows))
        rows.insert(position, row)
        return DatasetIndex(self.hand, tuple(rows), self.created)


def now_utc() -> str:
    """The time now, ISO 8601 UTC to the second (the index's ``created`` and ``updated``)."""
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


def write_index(path: str | os.PathLike[str], index: DatasetIndex) -> None:
    """Write ``index`` to ``path`` atomically."""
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


def read_index(path: str | os.PathLike[str]) -> DatasetIndex:
    """The index at ``path``.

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
                columns[field.name] = read_strings(node) if field.name in _TEXT else read_array(node).tolist()
            except Exception as error:  # noqa: BLE001 - any unreadable column is a broken index
                raise file_error(path, f"dataset {field.name!r}: {error}") from None
        lengths = {len(values) for values in columns.values()}
        if len(lengths) > 1:
            raise file_error(path, "its columns have different lengths")
        rows = tuple(IndexRow(*values) for values in zip(*columns.values()))
        bad = next((r.status for r in rows if r.status not in STATUSES), None)
        if bad is not None:
            raise file_error(path, f"unknown status {bad!r}")
        return DatasetIndex(hand, rows, str(handle.attrs.get("created", "")))


def index_path(folder: str | os.PathLike[str]) -> Path:
    """Where the index of dataset folder ``folder`` is."""
    return Path(folder) / "index.h5"
