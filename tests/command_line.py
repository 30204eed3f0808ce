"""The ``pneuvib`` command line run in this process or in a new one, with its exit code and output."""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys
from dataclasses import dataclass


@dataclass
class Completed:
    """What a run of the command line gave (the fields of ``subprocess.CompletedProcess`` the tests read)."""

    returncode: int
    stdout: str
    stderr: str


def run(*argv) -> Completed:
    """``pneuvib ARGV`` in this process through ``main``: the same exit code and output as a new
    process, without a second of imports per call (argparse's own exits included)."""
    from pneuvib.cli.main import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exit:  # argparse: --help, --version, a usage error
            code = exit.code if isinstance(exit.code, int) else (0 if exit.code is None else 2)
    return Completed(code, out.getvalue(), err.getvalue())


def run_process(*argv, timeout: float = 300, **options) -> subprocess.CompletedProcess:
    """``pneuvib ARGV`` in a new Python process (for what only a process shows: tracebacks, signals, the working folder)."""
    return subprocess.run(
        [sys.executable, "-m", "pneuvib.cli.main", *map(str, argv)], capture_output=True, text=True, timeout=timeout, **options
    )
