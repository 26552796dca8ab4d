"""Atomic file writing: a temporary file in the destination's directory, fsync, then ``os.replace``.

A reader never sees a half-written output: the destination either keeps its previous content or gets the complete
new one. On any exception (``KeyboardInterrupt`` included) the temporary file is removed and the destination is left
untouched.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO

from synergrasp.errors import InvalidParameterError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_FILE_MODE = 0o666 & ~_umask()  # what open() would give a new file; mkstemp creates 0o600


def _fsync_directory(directory: Path) -> None:
    """Make the rename durable (POSIX); a no-op where directories cannot be opened (Windows)."""
    try:
        descriptor = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(descriptor)
    except OSError:
        pass
    finally:
        os.close(descriptor)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; when the block succeeds it becomes ``path`` atomically.

    The temporary name keeps ``path``'s extension (``.name.XXXX.tmp.h5``), so writers that infer the format from it
    (matplotlib) work. Write the temporary file completely and close it inside the block.

    Raises:
        InvalidParameterError: the destination's directory does not exist or is not writable.
    """
    destination = Path(path)
    directory = destination.parent if str(destination.parent) else Path(".")
    try:
        descriptor, name = tempfile.mkstemp(prefix=f".{destination.name}.", suffix=f".tmp{destination.suffix}",
                                            dir=directory)
    except OSError as error:
        raise InvalidParameterError(
            f"The output path must be in an existing, writable directory. Got {str(destination)!r} "
            f"({error.strerror or error}) instead."
        ) from None
    os.close(descriptor)
    temporary = Path(name)
    try:
        yield temporary
        os.chmod(temporary, _FILE_MODE)
        descriptor = os.open(temporary, os.O_RDONLY)
        try:
            os.fsync(descriptor)
        finally:
            os.close(descriptor)
        os.replace(temporary, destination)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()
        raise
    _fsync_directory(directory)


@contextlib.contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", encoding: str | None = "utf-8") -> Iterator[IO]:
    """``open`` for writing, atomically: the file appears at ``path`` complete, or not at all.

    Args:
        path: destination file.
        mode: ``"w"`` (text) or ``"wb"`` (binary).
        encoding: text encoding (ignored in binary mode).
    """
    if mode not in ("w", "wb"):
        raise InvalidParameterError(f"The 'mode' parameter must be one of 'w', 'wb'. Got {mode!r} instead.")
    with atomic_path(path) as temporary:
        with open(temporary, mode, encoding=None if "b" in mode else encoding) as stream:
            yield stream
