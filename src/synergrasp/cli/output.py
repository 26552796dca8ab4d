"""Helpers shared by the subcommands: the ``--sidecar`` option, JSON, aligned tables, and progress on stderr."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import TextIO

import numpy as np

from synergrasp.errors import InvalidParameterError
from synergrasp.progress import Console, Progress


def add_sidecar_argument(parser: argparse.ArgumentParser) -> None:
    """``--sidecar FILE``: the hand's sidecar, instead of the one beside its MJCF file (main folds it into
    ``--hand`` as ``HAND?sidecar=FILE``, the spec files store)."""
    parser.add_argument("--sidecar", metavar="FILE.toml",
                        help="the hand's sidecar (default: HAND.synergrasp.toml or HAND.toml beside its MJCF file)")


def _jsonable(value: object) -> object:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def print_json(data: object, stream: TextIO | None = None) -> None:
    """Print ``data`` as indented JSON (NumPy values converted; NaN and infinity become null)."""
    print(json.dumps(_jsonable(data), indent=2), file=stream or sys.stdout)


def print_table(rows: Sequence[Sequence[object]], header: Sequence[str], stream: TextIO | None = None) -> None:
    """Print rows as a left-aligned plain-text table."""
    cells = [list(map(str, header))] + [[str(c) for c in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]
    for r in cells:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip(), file=stream or sys.stdout)


def require_png(option: str, path: str | None) -> None:
    """InvalidParameterError unless ``path`` (the value of ``--option``; None: not given) names a PNG file."""
    if path is not None and not path.lower().endswith(".png"):
        raise InvalidParameterError(f"The '--{option}' parameter must be a .png file. Got {path!r} instead.")


def progress(label: str, total: int, *, quiet: bool = False) -> Progress:
    """A command's progress on stderr: a bar on a terminal, a line at each tenth otherwise; nothing if ``quiet``."""
    return Console(sys.stderr, quiet=quiet).progress(label, total)
