"""Progress of a long command on stderr: a bar on a terminal, a plain line now and then elsewhere."""

from __future__ import annotations

import sys
import time as clock
from typing import Optional, TextIO


class ProgressReport:
    """A ``progress(done, total)`` callback that prints to a stream.

    On a terminal it redraws one bar in place; on anything else (a log file,
    a pipe, CI) it prints a plain line at most every ``interval`` seconds,
    and always the last one, so logs stay readable.

    Args:
        label: What is counted, e.g. "designs stored".
        stream: Where to print; None is stderr.
        interval: Seconds between plain lines [s].
    """

    def __init__(self, label: str, stream: Optional[TextIO] = None, interval: float = 10.0):
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self.terminal = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_line = -float("inf")
        self._drawn = False

    def __call__(self, done: int, total: int) -> None:
        if self.terminal:
            width = 40
            filled = int(width * done / max(total, 1))
            print(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} {self.label}", end="", file=self.stream, flush=True)
            self._drawn = True
            return
        now = clock.monotonic()
        if done >= total or now - self._last_line >= self.interval:
            print(f"{done}/{total} {self.label}", file=self.stream, flush=True)
            self._last_line = now

    def finish(self) -> None:
        """End the bar's line on a terminal."""
        if self._drawn:
            print(file=self.stream, flush=True)
            self._drawn = False
