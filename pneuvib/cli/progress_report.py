"""Progress of a long command on stderr: a bar on a terminal, a plain line now and then elsewhere."""

from __future__ import annotations

import sys
import time as clock
from typing import Callable, Optional, TextIO

from pneuvib.progress import Progress


def _figures(progress: Progress) -> str:
    return ", ".join(f"{name} {value:.2e}" if isinstance(value, float) else f"{name} {value}" for name, value in progress.figures.items())


class ProgressReport:
    """A :data:`~pneuvib.progress.ProgressCallback` that prints to a stream.

    On a terminal it redraws one line in place (a bar when the total is known);
    elsewhere (a log file, a pipe, CI) it prints a plain line at most every
    ``interval`` seconds, and always the last one, so logs stay readable.
    With ``every_step`` it prints each step as a line of its own (a table).

    Args:
        stream: Where to print; None is stderr.
        interval: Seconds between plain lines [s].
        describe: Text of a step's figures; None lists them by name.
        every_step: One line per step, wherever it prints.
    """

    def __init__(
        self,
        stream: Optional[TextIO] = None,
        interval: float = 10.0,
        describe: Optional[Callable[[Progress], str]] = None,
        every_step: bool = False,
    ):
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self.describe = describe or _figures
        self.every_step = every_step
        self.terminal = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_line = -float("inf")
        self._drawn = False

    def text(self, progress: Progress) -> str:
        """One step as text."""
        figures = self.describe(progress)
        count = f"{progress.done}/{progress.total} {progress.unit}" if progress.total is not None else f"{progress.unit} {progress.done}"
        return count + (f": {figures}" if figures else "")

    def __call__(self, progress: Progress) -> None:
        if self.every_step:
            print(self.text(progress), file=self.stream, flush=True)
            return
        if self.terminal:
            if progress.total is not None:
                width = 40
                filled = int(width * progress.done / max(progress.total, 1))
                line = f"[{'#' * filled}{'.' * (width - filled)}] {self.text(progress)}"
            else:
                line = self.text(progress)
            print(f"\r{line}\033[K", end="", file=self.stream, flush=True)
            self._drawn = True
            return
        now = clock.monotonic()
        finished = progress.total is not None and progress.done >= progress.total
        if finished or now - self._last_line >= self.interval:
            print(self.text(progress), file=self.stream, flush=True)
            self._last_line = now

    def finish(self) -> None:
        """End the redrawn line on a terminal."""
        if self._drawn:
            print(file=self.stream, flush=True)
            self._drawn = False
