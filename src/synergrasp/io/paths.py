"""Hand and object paths stored in our files: written relative to the file, read back relative to the file.

A grasp or model file names its hand and object as the command line did: a built-in name (``barrett``), a spec
(``box:length=0.1,width=0.05,height=0.15``, ``menagerie:shadow_hand``) or a path (a mesh, an MJCF file, an object
folder, possibly ending in ``?scale=S``; a hand, in ``?sidecar=PATH``). A relative path given on the command line
is relative to the working directory, which another command, run from elsewhere, does not share. So a path is
stored relative to the folder of the file that names it, as MJCF and URDF files name their meshes, and made whole
again from that folder when the file is read: a dataset moved together with its meshes still finds them.

Files written before this rule stored the path as given; when the file-relative path does not exist and the stored
one does (from the working directory), the stored one is used.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

from synergrasp.robots.model import split_sidecar, with_sidecar

SCALE_SEPARATOR = "?"
"""What follows a path's ``?`` is not part of it (``?scale=S``, :data:`synergrasp.objects.folder.SCALE_SUFFIX`)."""


def is_path_spec(spec: str) -> bool:
    """Whether a hand or object spec names a file or folder (not a built-in name or a ``kind:...`` spec): it
    contains a path separator before any ``:``, or ends in a file suffix."""
    head = spec.split(SCALE_SEPARATOR, 1)[0]
    before_colon = head.split(":", 1)[0]
    if ":" in head and os.sep not in before_colon:
        return False
    return os.sep in head or Path(head).suffix != ""


def _split(spec: str) -> tuple[str, str]:
    head, separator, tail = spec.partition(SCALE_SEPARATOR)
    return head, separator + tail


def _stored_path(path: str, folder: str | os.PathLike[str]) -> str:
    target = Path(path).absolute()
    try:
        return os.path.relpath(target, Path(folder).absolute())
    except ValueError:  # another drive (Windows)
        return str(target)


def _resolved_path(path: str, folder: str | os.PathLike[str]) -> str:
    if Path(path).is_absolute():
        return path
    joined = Path(os.path.normpath(Path(folder).absolute() / path))
    if not joined.exists() and Path(path).exists():
        return str(Path(path).absolute())
    return str(joined)


def _map_paths(spec: str, folder: str | os.PathLike[str], path: Callable[[str, str | os.PathLike[str]], str]) -> str:
    """``spec`` with ``path(p, folder)`` in place of each path ``p`` it names (its own and a ``?sidecar=`` one)."""
    head, sidecar = split_sidecar(spec)
    if sidecar is not None:
        return with_sidecar(_map_paths(head, folder, path), path(sidecar, folder))
    if not is_path_spec(spec):
        return spec
    head, tail = _split(spec)
    return path(head, folder) + tail


def stored_spec(spec: str, folder: str | os.PathLike[str]) -> str:
    """``spec`` as a file in ``folder`` stores it: a path (and a hand's ``?sidecar=`` path) relative to ``folder``
    (a path on another drive stays absolute); anything else unchanged."""
    return _map_paths(spec, folder, _stored_path)


def resolved_spec(spec: str, folder: str | os.PathLike[str]) -> str:
    """``spec`` as stored in a file in ``folder``, made whole: a relative path (and a hand's ``?sidecar=`` path)
    joined to ``folder`` (normalized); anything else unchanged. See the module docstring for files written before
    paths were stored this way."""
    return _map_paths(spec, folder, _resolved_path)
