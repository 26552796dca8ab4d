"""The grasp file (HDF5, one grasp per row): format ``"synergrasp.grasps"``, version 1.

Layout: root attributes ``format``, ``version``, ``hand``, ``object`` and the :attr:`GraspSet.attrs` (tolerances,
provenance); one root dataset per column (``position`` (N, 3), ``rotation`` (N, 3, 3), ``joints`` (N, nj), ...,
optional and extra columns alike) and ``joint_names`` (nj,) strings. Files are validated on write and on read.

Interrupted runs ("Ctrl-C keeps the trials that finished"): :class:`GraspWriter` collects finished grasps and
rewrites the whole file atomically at checkpoints and when it closes, also on an exception, so the file always holds
every finished row and never a partial one. Its ``complete`` attribute is False until the writer closes normally.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Mapping
from dataclasses import replace
from pathlib import Path
from types import TracebackType
from typing import Any

import h5py

from synergrasp.errors import InvalidParameterError
from synergrasp.grasp.record import (
    OPTIONAL_COLUMNS,
    PHYSICS_PREFIX,
    REQUIRED_COLUMNS,
    RESERVED_NAMES,
    GraspSet,
    check_same_layout,
    concatenate_grasps,
    empty_grasp_set,
)
from synergrasp.io._hdf5 import (
    FORMAT_ATTR,
    VERSION_ATTR,
    check_attrs,
    file_error,
    open_for_reading,
    open_for_writing,
    read_array,
    read_attr,
    read_attrs,
    read_strings,
    write_attrs,
    write_strings,
)
from synergrasp.io.paths import resolved_spec, stored_spec

GRASPS_FORMAT = "synergrasp.grasps"
GRASPS_VERSION = 1
COMPLETE_ATTR = "complete"
"""Attribute written by :class:`GraspWriter`: False while the run is unfinished or was interrupted."""

_NAME_ATTRS = ("hand", "object")
_RESERVED_ATTRS = (FORMAT_ATTR, VERSION_ATTR, *_NAME_ATTRS)


def write_grasps(path: str | os.PathLike[str], grasps: GraspSet, attrs: Mapping[str, Any] | None = None) -> None:
    """Write a grasp file atomically.

    Args:
        path: destination ``.h5`` file; replaced only once the new file is complete.
        grasps: the grasps; validated again here (arrays may have been modified in place since construction).
        attrs: attributes added to (and overriding) ``grasps.attrs``, e.g. the command line that made the file.

    Raises:
        FileFormatError: the grasps or attributes are invalid (the message names the file and the problem).
        InvalidParameterError: the destination directory does not exist or is not writable.
    """
    try:
        grasps.validate()
        stored_attrs = check_attrs({**grasps.attrs, **(attrs or {})}, _RESERVED_ATTRS)
    except InvalidParameterError as error:
        raise file_error(path, str(error)) from None
    with open_for_writing(path, GRASPS_FORMAT, GRASPS_VERSION) as handle:
        for name in _NAME_ATTRS:  # paths relative to the file (synergrasp.io.paths)
            handle.attrs[name] = stored_spec(getattr(grasps, name), Path(path).parent)
        write_attrs(handle, stored_attrs)
        write_strings(handle, "joint_names", grasps.joint_names)
        for name, column in grasps.columns().items():
            handle.create_dataset(name, data=column)


def read_grasps(path: str | os.PathLike[str]) -> GraspSet:
    """Read and validate a grasp file.

    Returns:
        :class:`GraspSet` with every column the file holds; datasets other than the standard columns go to
        ``extra``, attributes other than format, version, hand and object to ``attrs``.

    Raises:
        FileFormatError: missing or non-HDF5 file, wrong format or version, missing dataset, inconsistent shapes,
            improper rotations, non-finite values in required float columns.
    """
    with open_for_reading(path, GRASPS_FORMAT, GRASPS_VERSION) as handle:
        try:
            names = {}
            for name in _NAME_ATTRS:
                value = read_attr(handle, name)
                if not isinstance(value, str):
                    raise file_error(path, f"attribute {name!r} is missing or not a string")
                names[name] = resolved_spec(value, Path(path).parent)
            for name in (*REQUIRED_COLUMNS, "joint_names"):
                if not isinstance(handle.get(name), h5py.Dataset):
                    raise file_error(path, f"dataset {name!r} is missing")
            standard = {name: read_array(handle[name]) for name in (*REQUIRED_COLUMNS, *OPTIONAL_COLUMNS)
                        if isinstance(handle.get(name), h5py.Dataset)}
            extra = {name: read_array(node, allow_infinite=name.startswith(PHYSICS_PREFIX))
                     for name, node in handle.items() if name not in RESERVED_NAMES and isinstance(node, h5py.Dataset)}
            return GraspSet(**names, joint_names=read_strings(handle["joint_names"]), **standard, extra=extra,
                            attrs=read_attrs(handle, skip=_RESERVED_ATTRS))
        except InvalidParameterError as error:
            raise file_error(path, str(error)) from None


class GraspWriter:
    """Collects finished grasps and keeps a grasp file holding all of them, written atomically.

    The file is rewritten whole (atomically) at checkpoints, at most every ``checkpoint_interval`` seconds, and
    when the writer closes. Used as a context manager it also writes when the block raises (``KeyboardInterrupt``
    included), with attribute ``complete`` False, then lets the exception propagate::

        with GraspWriter("grasps.h5", hand="barrett", object="spray_flask", joint_names=names,
                         attrs={"friction": 0.5}) as writer:
            for chunk in trials:          # each chunk a GraspSet of finished grasps
                writer.append(chunk)

    To resume an interrupted run, append the rows read back from its file first: ``writer.append(read_grasps(p))``.
    With no rows at all, closing normally writes a file with zero rows; an exception before the first row writes
    nothing.

    Args:
        path: destination grasp file.
        hand, object, joint_names: as in :class:`GraspSet`; every appended chunk must match them.
        attrs: file attributes (tolerances, provenance); ``complete`` is managed by the writer.
        checkpoint_interval: seconds between checkpoints [s]; 0 writes at every append, None only on close.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        hand: str,
        object: str,
        joint_names: Iterable[str],
        attrs: Mapping[str, Any] | None = None,
        checkpoint_interval: float | None = 30.0,
    ):
        if checkpoint_interval is not None and not checkpoint_interval >= 0:
            raise InvalidParameterError(
                f"The 'checkpoint_interval' parameter must be >= 0 or None. Got {checkpoint_interval!r} instead."
            )
        self.path = Path(path)
        self.checkpoint_interval = checkpoint_interval
        self._attrs = {name: value for name, value in dict(attrs or {}).items() if name != COMPLETE_ATTR}
        self._grasps = empty_grasp_set(hand, object, joint_names, self._attrs)
        self._pending: list[GraspSet] = []
        self._last_write = time.monotonic()
        self._closed = False

    def __len__(self) -> int:
        return len(self._grasps) + sum(len(chunk) for chunk in self._pending)

    @property
    def grasps(self) -> GraspSet:
        """Every grasp appended so far."""
        if self._pending:
            self._grasps = concatenate_grasps([self._grasps, *self._pending])
            self._pending = []
        return self._grasps

    def append(self, grasps: GraspSet) -> None:
        """Add finished grasps (same hand, object, joint names and columns as the earlier ones)."""
        if self._closed:
            raise InvalidParameterError(f"The writer of {str(self.path)!r} must be open to append. Got a closed one.")
        check_same_layout(self._pending[0] if self._pending else self._grasps, grasps)
        self._pending.append(grasps)
        if self.checkpoint_interval is not None and time.monotonic() - self._last_write >= self.checkpoint_interval:
            self.checkpoint()

    def checkpoint(self) -> None:
        """Write every grasp appended so far, atomically, with ``complete`` False."""
        self._write(complete=False)

    def close(self, complete: bool = True) -> None:
        """Write the final file (``complete`` as given) and refuse further appends."""
        if not self._closed:
            self._write(complete=complete)
            self._closed = True

    def _write(self, complete: bool) -> None:
        grasps = self.grasps
        write_grasps(self.path, replace(grasps, attrs=self._attrs), {COMPLETE_ATTR: complete})
        self._last_write = time.monotonic()

    def __enter__(self) -> GraspWriter:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: TracebackType | None) -> None:
        if kind is None:
            self.close(complete=True)
        elif len(self):
            self.close(complete=False)
        else:
            self._closed = True
