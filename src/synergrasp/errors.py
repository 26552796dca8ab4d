"""The exception hierarchy: one root, :class:`SynergraspError`, with specific subclasses.

The command line turns any :class:`SynergraspError` into a one-line message on stderr and exit code 2.
"""

from __future__ import annotations

import re
from collections.abc import Iterable

_LINE_BREAKS = re.compile("[\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029]")
"""What ``str.splitlines`` breaks a line at."""


class SynergraspError(Exception):
    """Root of every error synergrasp raises on purpose. Its message is one line: a line break in it (a name read
    from a damaged file can hold one) is shown escaped, as ``\\n``."""

    def __str__(self) -> str:
        return _LINE_BREAKS.sub(lambda match: repr(match.group())[1:-1], super().__str__())


class InvalidParameterError(SynergraspError, ValueError):
    """A parameter has the wrong type, shape, or value."""


class NotFoundError(SynergraspError, LookupError):
    """A name (robot, object, site, joint, ...) that does not exist; the message lists those that do."""

    def __init__(self, kind: str, name: str, available: Iterable[str]):
        self.kind = kind
        self.name = name
        self.available = sorted(available)
        listed = ", ".join(self.available) if self.available else "none"
        super().__init__(f"unknown {kind} {name!r}; available: {listed}")


class ModelError(SynergraspError):
    """A robot description (MJCF or its sidecar) that cannot be compiled or used."""


class MeshError(SynergraspError):
    """A mesh file that is missing, unreadable, empty, or unusable as a solid."""


class FileFormatError(SynergraspError):
    """A data file (grasps, model, recording) that is not of the expected format or holds invalid values."""


class DependencyError(SynergraspError):
    """An optional dependency (ROS 1, Ray, ...) that a command needs is not installed; the message says how."""
