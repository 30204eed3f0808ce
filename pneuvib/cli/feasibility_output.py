"""The feasibility report on the command line: a warning per violated item, an error under --strict."""

from __future__ import annotations

import argparse
import sys

from pneuvib.exceptions import HardwareLimitError


def add_strict_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--strict``."""
    parser.add_argument(
        "--strict", action="store_true", help="a result the hardware cannot deliver (a violated feasibility item) is an error, exit 2"
    )


def check_feasibility(machine, period, *, strict: bool, modes=None):
    """The report of a steady state (``period``: its :class:`PlatformPeriod`); each violation warned
    on stderr, naming the item, the value and the limit.

    Raises:
        HardwareLimitError: With ``strict``, when an item is violated.
    """
    from pneuvib.feasibility.feasibility_report import feasibility_report

    report = feasibility_report(machine, period, modes=modes)
    for check in report.violations:
        print(f"pneuvib: warning: {check.name}: {check.message}", file=sys.stderr)
    if strict and report.violations:
        raise HardwareLimitError.infeasible([f"{check.name}: {check.message}" for check in report.violations])
    return report
