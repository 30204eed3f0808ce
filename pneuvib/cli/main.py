"""The ``pneuvib`` command line."""

from __future__ import annotations

import argparse
import sys
from typing import Optional, Sequence

from pneuvib.cli import (
    kinematics_command,
    modes_command,
    optimize_command,
    pneumatics_command,
    simulate_command,
    sweep_command,
    urdf_command,
    view_command,
)
from pneuvib.exceptions import PneuvibError

COMMANDS = (
    simulate_command,
    kinematics_command,
    modes_command,
    optimize_command,
    pneumatics_command,
    sweep_command,
    view_command,
    urdf_command,
)
USAGE_ERROR = 2


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="pneuvib",
        description="Design toolkit for pneumatically actuated vibratory machines with a parallel "
        "mechanism. World frame z up; the mechanism moves in the x-z plane.",
    )
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND", required=True)
    for command in COMMANDS:
        command.add_parser(subparsers)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point; returns the exit code (2 for bad input, with no traceback)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except PneuvibError as error:
        print(f"pneuvib: error: {error}", file=sys.stderr)
    except OSError as error:
        print(f"pneuvib: error: {error.strerror or error}: {error.filename or ''}".rstrip(": "), file=sys.stderr)
    except KeyboardInterrupt:
        print("pneuvib: interrupted", file=sys.stderr)
        return 130
    return USAGE_ERROR


if __name__ == "__main__":
    sys.exit(main())
