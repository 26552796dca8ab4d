"""How a long run tells a person what it is doing: lines of text, timed steps and the progress of counted jobs.

Every batched routine that takes a while accepts a :data:`ProgressCallback`, ``progress(done, total)``, and knows
nothing of how it is shown. A :class:`Console` shows it: on a terminal a bar redrawn in place with the time left,
otherwise (a log file, CI) one line at each tenth of the work, so a captured log still says how far a run got.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TextIO

ProgressCallback = Callable[[int, int], None]
"""``progress(done, total)``: ``done`` of ``total`` items are finished (called as the work goes on)."""

BAR_WIDTH = 30
"""Characters of a terminal progress bar."""
REDRAW_INTERVAL_S = 0.1
"""[s] least time between two redraws of a terminal bar."""


def format_duration(seconds: float) -> str:
    """``"42 s"`` under two minutes, else ``"3 min 05 s"``."""
    seconds = max(float(seconds), 0.0)
    if seconds < 120:
        return f"{seconds:.0f} s"
    minutes, rest = divmod(round(seconds), 60)
    return f"{minutes} min {rest:02d} s"


class Console:
    """Where a run reports: ``console(text)`` prints a line, :meth:`progress` a counted job, :meth:`step` a timed step.

    Args:
        stream: where lines and bars go (default: standard output at the time of each write).
        write: instead of a stream, a function that takes each line (e.g. ``lines.append`` in a test); no bars.
        quiet: print nothing (steps are still timed).
        terminal: draw bars in place; default: whether ``stream`` is a terminal.

    Attributes:
        steps: ``(name, seconds)`` of every step finished so far, in order.
    """

    def __init__(self, stream: TextIO | None = None, *, write: Callable[[str], object] | None = None,
                 quiet: bool = False, terminal: bool | None = None):
        self._stream = stream
        self._write = write
        self.quiet = quiet
        if terminal is None:
            terminal = bool(getattr(self.stream, "isatty", lambda: False)())
        self.terminal = terminal and write is None  # a line writer has no place to redraw
        self.steps: list[tuple[str, float]] = []

    @property
    def stream(self) -> TextIO:
        return self._stream if self._stream is not None else sys.stdout

    def __call__(self, text: str) -> None:
        """Print one line."""
        if self.quiet:
            return
        if self._write is not None:
            self._write(text)
        else:
            print(text, file=self.stream, flush=True)

    def progress(self, label: str, total: int = 0) -> Progress:
        """A :class:`Progress` of ``total`` items shown on this console (use it as a context manager)."""
        return Progress(label, total, self)

    @contextmanager
    def step(self, name: str) -> Iterator[None]:
        """Time the body as step ``name``: a line when it starts; its wall time is appended to :attr:`steps`."""
        self(f"{name} ...")
        start = time.perf_counter()
        try:
            yield
        finally:
            self.steps.append((name, time.perf_counter() - start))

    def step_table(self) -> list[str]:
        """The finished steps' times as aligned lines, with the total."""
        if not self.steps:
            return []
        width = max(len(name) for name, _ in self.steps)
        lines = [f"  {name:<{width}}  {format_duration(seconds):>10}" for name, seconds in self.steps]
        total = sum(seconds for _, seconds in self.steps)
        return lines + [f"  {'total':<{width}}  {format_duration(total):>10}"]


class Progress:
    """The progress of one counted job on a :class:`Console`.

    ``with console.progress("validate", n) as bar: ... bar.update(1)``; or pass ``bar`` itself as a
    :data:`ProgressCallback` (``bar(done, total)``), which also sets the total. On a terminal the bar is redrawn in
    place (at most every :data:`REDRAW_INTERVAL_S`); otherwise a line is printed at each tenth of the work reached
    (none before the first item is done). :attr:`note` is shown after the counts (e.g. a rate).
    """

    def __init__(self, label: str, total: int, console: Console):
        self.label = label
        self.total = max(int(total), 0)
        self.done = 0
        self.console = console
        self._start = time.perf_counter()
        self._last_draw = -float("inf")
        self._tenths_shown = -1
        self.note = ""

    @property
    def elapsed(self) -> float:
        """[s] since the job started."""
        return time.perf_counter() - self._start

    def __enter__(self) -> Progress:
        self._show(force=True)
        return self

    def __exit__(self, *exc: object) -> None:
        self._show(force=True)
        if self.console.terminal and not self.console.quiet:
            self.console.stream.write("\n")
            self.console.stream.flush()

    def __call__(self, done: int, total: int | None = None) -> None:
        """The :data:`ProgressCallback` form: ``done`` of ``total`` (default: the total given before) finished."""
        if total is not None:
            self.total = max(int(total), 0)
        self.set(done)

    def update(self, n: int = 1) -> None:
        """``n`` more items finished."""
        self.set(self.done + n)

    def set(self, done: int) -> None:
        """``done`` items finished."""
        self.done = min(int(done), self.total) if self.total else int(done)
        self._show()

    def _show(self, force: bool = False) -> None:
        if self.console.quiet or self.total == 0:  # nothing to show until the total is known
            return
        fraction = self.done / self.total if self.total else 0.0
        elapsed = time.perf_counter() - self._start
        left = f"{format_duration(elapsed / fraction - elapsed)} left" if 0 < fraction < 1 else ""
        if self.console.terminal:
            now = time.perf_counter()
            if not force and now - self._last_draw < REDRAW_INTERVAL_S and self.done < self.total:
                return
            self._last_draw = now
            bar = "#" * int(fraction * BAR_WIDTH)
            tail = ", ".join(part for part in (left, self.note) if part)
            self.console.stream.write(f"\r{self.label} [{bar:<{BAR_WIDTH}}] {self.done}/{self.total} {tail:<40}")
            self.console.stream.flush()
            return
        tenths = int(10 * fraction)
        if tenths > self._tenths_shown and self.done > 0:  # nothing until work is done: an early error stays alone
            self._tenths_shown = tenths
            counts = ", ".join(part for part in (f"{self.done}/{self.total}", format_duration(elapsed), left,
                                                 self.note) if part)
            self.console(f"  {self.label}: {100 * fraction:3.0f} % ({counts})")
