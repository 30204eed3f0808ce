"""Ctrl-C and SIGTERM that no solver swallows.

CasADi catches an interrupt inside its solvers: IPOPT's callback turns it into
a warning and the solve goes on (it may even report ``Solve_Succeeded``), and
the rootfinder and CVODES turn it into a ``RuntimeError``. A result computed
after an interrupt must never be reported, so every solve runs
:func:`interruptible`, which latches the signal while the solver runs and raises
:class:`Interrupted` (a ``KeyboardInterrupt``) once it returns, whatever the
solver made of it. :func:`pneuvib.atomic_file.atomic_path` checks the same latch
before it renames a result into place, so an interrupted run writes no file.

The command line latches for its whole run (:func:`latched_signals`); a script or
a notebook gets the same guarantee around each solve without doing anything.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Iterator, Optional

SIGNAL_NAMES = {signal.SIGINT: "SIGINT", signal.SIGTERM: "SIGTERM"}


class Interrupted(KeyboardInterrupt):
    """The run was interrupted by a signal; a long run says what it kept.

    Attributes:
        signal_number: The signal received (2 for SIGINT, 15 for SIGTERM).
        done: Work items kept (None: nothing was kept).
        total: Work items in the run (None: nothing was kept).
        what: What the items are, e.g. "designs".
        resume_hint: How to go on.
    """

    def __init__(
        self,
        signal_number: int = signal.SIGINT,
        done: Optional[int] = None,
        total: Optional[int] = None,
        what: str = "designs",
        resume_hint: str = "run the same command to resume",
    ):
        super().__init__(signal_number, done, total, what, resume_hint)
        self.signal_number = int(signal_number)
        self.done, self.total, self.what, self.resume_hint = done, total, what, resume_hint

    @property
    def exit_code(self) -> int:
        """The shell's convention for a process ended by a signal: 128 + the signal's number."""
        return 128 + self.signal_number

    def __str__(self) -> str:
        if self.done is not None:
            return f"interrupted after {self.done} of {self.total} {self.what}; {self.resume_hint}"
        return f"interrupted ({SIGNAL_NAMES.get(self.signal_number, f'signal {self.signal_number}')})"


_received: list[int] = []  # signals received while latched, oldest first
_depth = 0  # nesting of latched_signals()


def _record(signal_number, frame) -> None:
    _received.append(int(signal_number))
    raise Interrupted(signal_number)


def received() -> Optional[int]:
    """The first signal received since the outermost :func:`latched_signals` began, or None."""
    return _received[0] if _received else None


def raise_if_interrupted() -> None:
    """Raise :class:`Interrupted` if a signal was received while latched (even one a solver caught).

    Raises:
        Interrupted: A signal was received.
    """
    if _received:
        raise Interrupted(_received[0])


@contextlib.contextmanager
def latched_signals() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM are recorded and raise :class:`Interrupted`.

    The outermost block starts and ends with no signal recorded, and restores the
    handlers it found when it ends. Outside the main thread (where signal handlers cannot be set)
    nothing is installed and the block only nests.
    """
    global _depth
    outermost = _depth == 0
    previous = {}
    if outermost:
        _received.clear()
        if threading.current_thread() is threading.main_thread():
            previous = {number: signal.signal(number, _record) for number in SIGNAL_NAMES}
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        for number, handler in previous.items():
            signal.signal(number, handler)
        if outermost:
            _received.clear()


@contextlib.contextmanager
def interruptible() -> Iterator[None]:
    """Around a CasADi solve: an interrupt that reached the solver is raised when it returns.

    Raises:
        Interrupted: A signal arrived during the solve, whether the solver caught it or not.
    """
    with latched_signals():
        raise_if_interrupted()  # one caught before the solve (by an import that catches everything, say)
        try:
            yield
        except RuntimeError as error:  # CasADi's rootfinder and integrators wrap the interrupt
            if _received or "KeyboardInterrupt" in str(error):
                raise Interrupted(received() or signal.SIGINT) from None
            raise
        raise_if_interrupted()
