"""Checks of every command's parsed arguments, once per kind, before any work: numbers that are not finite, seeds
outside what NumPy and HDF5 store, worker counts below one, an output file in a folder that cannot be written,
an output that would overwrite one of the command's inputs; and, while a command runs, a lock on each of its
outputs (:func:`locked_outputs`), so a second process writing the same path refuses instead of racing it.

The options that name a file or folder a command writes are :data:`OUTPUT_OPTIONS`; every other argument naming an
existing file or folder is an input.
"""

from __future__ import annotations

import argparse
import fcntl
import math
import os
import tempfile
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

from synergrasp.errors import InvalidParameterError

OUTPUT_OPTIONS = ("out", "figure", "bag", "render")
"""The ``args`` attributes that name what a command writes."""
LOCKED_OPTIONS = ("out", "figure", "render")
"""The outputs locked while a command runs (not ``bag``: ``ros experiment --bag`` hands it to its recorder)."""
SEED_LIMIT = 2**63
"""Seeds are integers in [0, SEED_LIMIT): NumPy takes any, an HDF5 attribute an int64."""


def _option(name: str) -> str:
    return f"--{name.replace('_', '-')}"


def _values(value: object) -> Iterator[object]:
    if isinstance(value, (list, tuple)):
        yield from value
    else:
        yield value


def _same_file(first: str, second: str) -> bool:
    try:
        return os.path.samefile(first, second)
    except OSError:
        return False


def _check_writable_folder(option: str, path: str) -> None:
    folder = Path(path).parent
    if not folder.is_dir():
        raise InvalidParameterError(f"The '{_option(option)}' path {path!r} is in a folder that does not exist "
                                    f"({str(folder)!r}).")
    try:  # the one sure test: make a file there (and remove it)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise InvalidParameterError(f"The '{_option(option)}' path {path!r} cannot be written: "
                                    f"{error.strerror or error}.") from None


def check_arguments(args: argparse.Namespace) -> None:
    """Raise :class:`InvalidParameterError` (one line) for the first bad argument of ``args``."""
    given = {name: value for name, value in vars(args).items() if value is not None and not callable(value)}
    for name, value in given.items():
        for item in _values(value):
            if isinstance(item, float) and not math.isfinite(item):
                raise InvalidParameterError(f"The '{_option(name)}' option must be a finite number. Got {item}.")
            seed = name in ("seed", "seeds") or name.endswith("_seed")
            if seed and isinstance(item, int) and not 0 <= item < SEED_LIMIT:
                raise InvalidParameterError(f"The '{_option(name)}' option must be an integer in [0, 2^63). "
                                            f"Got {item}.")
            if name == "workers" and isinstance(item, int) and item < 1:
                raise InvalidParameterError(f"The '--workers' option must be at least 1. Got {item}.")
    inputs = [(name, item) for name, value in given.items() if name not in OUTPUT_OPTIONS
              for item in _values(value) if isinstance(item, str) and os.path.exists(item)]
    for output in OUTPUT_OPTIONS:
        path = given.get(output)
        if not isinstance(path, str):
            continue
        if Path(path).suffix:  # a file: its folder must be there and take a file (a folder output is made)
            _check_writable_folder(output, path)
        for name, item in inputs:
            if _same_file(path, item):
                raise InvalidParameterError(f"The '{_option(output)}' path {path!r} is also an input of the command "
                                            f"({name}); write the output elsewhere (an input is never overwritten).")


def lock_path(path: str) -> Path:
    """The lock file of output ``path``: a hidden file beside it."""
    target = Path(path)
    return target.with_name(f".{target.name}.synergrasp-lock")


@contextmanager
def locked_outputs(args: argparse.Namespace) -> Iterator[None]:
    """Hold an exclusive lock on each output of ``args`` (:data:`LOCKED_OPTIONS`) for the body
    (InvalidParameterError if another process holds one); the locks go with the process (the kernel's ``flock``:
    a killed process leaves none held), the lock files with the body."""
    with ExitStack() as stack:
        for output in LOCKED_OPTIONS:
            path = getattr(args, output, None)
            if not isinstance(path, str) or not Path(path).parent.is_dir():
                continue
            lock = lock_path(path)
            handle = stack.enter_context(open(lock, "a"))
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise InvalidParameterError(f"Another process is writing {path!r} (it holds {str(lock)!r}); "
                                            "wait for it or write elsewhere.") from None
            stack.callback(lock.unlink, missing_ok=True)
        yield
