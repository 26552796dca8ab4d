"""Hashes of what files and compiled MuJoCo models hold: a file edited in place changes its digest, so the steps
that read it (a dataset's shards) are made anew."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from functools import lru_cache
from pathlib import Path

import numpy as np

DIGEST_LENGTH = 16
"""Hex digits of every digest here."""
_SOURCE_SUFFIXES = (".py", ".xml", ".toml", ".obj", ".stl")
"""The package's files :func:`code_version` covers: its code and its models."""


def files_digest(paths: Iterable[Path], root: Path | None = None) -> str:
    """The digest of the files ``paths``, in the order given: their names (relative to ``root`` when given) and
    bytes; a path that is not a file adds its name only (the loader that reads it reports it)."""
    digest = hashlib.sha256()
    for path in paths:
        path = Path(path)
        digest.update((path.relative_to(root) if root is not None else path).as_posix().encode() + b"\0")
        if path.is_file():
            digest.update(path.read_bytes())
    return digest.hexdigest()[:DIGEST_LENGTH]


def model_digest(model: object, *extra: str) -> str:
    """The digest of a compiled ``mujoco.MjModel`` (its binary form: every array, name and the meshes' data, whatever
    files it was compiled from) and of the strings ``extra``."""
    import mujoco

    buffer = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    digest = hashlib.sha256(buffer.tobytes())
    for text in extra:
        digest.update(b"\0" + text.encode())
    return digest.hexdigest()[:DIGEST_LENGTH]


@lru_cache(maxsize=1)
def code_version() -> str:
    """The digest of the package's source and model files: it changes with any edit of the code, so a step or a
    resumed run made by other code is made anew."""
    root = Path(__file__).resolve().parent  # the synergrasp package
    return files_digest(sorted(p for p in root.rglob("*") if p.suffix in _SOURCE_SUFFIXES
                               and "__pycache__" not in p.parts), root)
