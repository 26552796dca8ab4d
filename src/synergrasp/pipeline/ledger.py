"""The demo's resume: which settings and which code made each file of a run folder.

Every step of a run has a key, a hash of its name, its settings, the keys of the steps whose files it reads and the
code version (:func:`synergrasp.digest.code_version`). When a step has written its file, the run records that
file's key in ``RUN/steps.json`` (:class:`Ledger`); a re-run keeps a file only when the key recorded for it is the
key the step has now. A changed setting therefore changes the key of its step and of every step after it, and those recompute;
a file of an interrupted or older run (no key recorded) is recomputed too.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

from synergrasp.atomic import atomic_open
from synergrasp.digest import code_version

LEDGER_FILE = "steps.json"


def _plain(value: object) -> object:
    """``value`` as JSON-able data: dataclasses as dicts of their fields, tuples as lists."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def step_key(step: str, settings: object, *inputs: str) -> str:
    """The key (16 hex digits) of step ``step`` run with ``settings`` (a dataclass or a dict of what changes its
    result; never a worker count) on the files of the steps whose keys are ``inputs``."""
    text = json.dumps([step, _plain(settings), list(inputs), code_version()], sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class Ledger:
    """``RUN/steps.json``: the key each file of run folder ``out`` was made with (paths relative to ``out``).

    A file that a later step adds to (the physics verdicts of synthesized grasps) has an entry per ``part``: the
    file's own (``part=""``) and one for each addition."""

    def __init__(self, out: Path):
        self.out = Path(out)
        self.path = self.out / LEDGER_FILE
        try:
            entries = json.loads(self.path.read_text())
        except (OSError, ValueError):
            entries = {}
        self.entries: dict[str, str] = entries if isinstance(entries, dict) else {}

    def _name(self, path: Path, part: str) -> str:
        name = Path(path).relative_to(self.out).as_posix()
        return f"{name}#{part}" if part else name

    def fresh(self, path: Path, key: str, part: str = "") -> bool:
        """Whether ``path`` exists and was made (its ``part`` added) with ``key``."""
        return self.entries.get(self._name(path, part)) == key and Path(path).exists()

    def record(self, path: Path, key: str, part: str = "") -> None:
        """Note that ``path`` was written completely (its ``part`` added) with ``key``."""
        self.entries[self._name(path, part)] = key
        with atomic_open(self.path, "w") as handle:
            json.dump(self.entries, handle, indent=1, sort_keys=True)
