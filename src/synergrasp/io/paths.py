"""Hand and object paths stored in our files: written relative to the file, read back relative to the file.

A grasp or model file names its hand and object as the command line did: a built-in name (``barrett``), a spec
(``box:length=0.1,width=0.05,height=0.15``, ``menagerie:shadow_hand``) or a path (a mesh, an MJCF file, an object
folder, possibly ending in ``?scale=S``). A relative path given on the command line is relative to the working
directory, which another command, run from elsewhere, does not share. So a path is stored relative to the folder of
the file that names it, as MJCF and URDF files name their meshes, and made whole again from that folder when the file
is read: a dataset moved together with its meshes still finds them.

Files written before this rule stored the path as given; when the file-relative path does not exist and the stored
one does (from the working directory), the stored one is used.
"""

from __future__ import annotations

import os
from pathlib import Path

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


def stored_spec(spec: str, folder: str | os.PathLike[str]) -> str:
    """``spec`` as a file in ``folder`` stores it: a path relative to ``folder`` (a path on another drive stays
    absolute); anything else unchanged."""
    if not is_path_spec(spec):
        return spec
    head, tail = _split(spec)
    target = Path(head).absolute()
    try:
        relative = os.path.relpath(target, Path(folder).absolute())
    except ValueError:  # another drive (Windows)
        return str(target) + tail
    return relative + tail


def resolved_spec(spec: str, folder: str | os.PathLike[str]) -> str:
    """``spec`` as stored in a file in ``folder``, made whole: a relative path joined to ``folder`` (normalized);
    anything else unchanged. See the module docstring for files written before paths were stored this way."""
    if not is_path_spec(spec):
        return spec
    head, tail = _split(spec)
    if Path(head).is_absolute():
        return spec
    joined = Path(os.path.normpath(Path(folder).absolute() / head))
    if not joined.exists() and Path(head).exists():
        return str(Path(head).absolute()) + tail
    return str(joined) + tail
