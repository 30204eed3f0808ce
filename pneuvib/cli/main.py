"""The ``pneuvib`` command line."""

from __future__ import annotations

import argparse
import re
import signal
import sys
from typing import Optional, Sequence

from pneuvib.cli import (
    convey_command,
    kinematics_command,
    modes_command,
    optimize_command,
    pneumatics_command,
    simulate_command,
    sweep_command,
    urdf_command,
    view_command,
)
import numpy as np

from pneuvib.exceptions import NumericalFailureError, PneuvibError, RunInterruptedError

COMMANDS = (
    simulate_command,
    kinematics_command,
    modes_command,
    optimize_command,
    pneumatics_command,
    sweep_command,
    view_command,
    urdf_command,
    convey_command,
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


NEGATIVE_VALUE = re.compile(r"-\.?\d")  # a value that starts like a negative number, e.g. -0.01:0.01:5


def join_negative_values(parser: argparse.ArgumentParser, argv: Sequence[str]) -> list[str]:
    """``--opt -0.01:0.01:5`` → ``--opt=-0.01:0.01:5`` for options that take a value.

    argparse reads a token that starts with '-' and is not a plain number as an
    option, so ranges such as -0.01:0.01:5 would need the ``=`` form.
    """
    takes_value = set()
    for action in parser._actions:  # the subcommands' parsers hang off the subparsers action
        for subparser in getattr(action, "choices", None).values() if isinstance(action, argparse._SubParsersAction) else ():
            takes_value.update(s for a in subparser._actions if a.nargs != 0 for s in a.option_strings)
    result = list(argv)
    index = 0
    while index < len(result) - 1:
        if result[index] in takes_value and NEGATIVE_VALUE.match(result[index + 1]):
            result[index : index + 2] = [f"{result[index]}={result[index + 1]}"]
        index += 1
    return result


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point; returns the exit code (2 for bad input, with no traceback)."""
    parser = build_parser()
    args = parser.parse_args(join_negative_values(parser, sys.argv[1:] if argv is None else argv))
    try:
        return args.run(args)
    except RunInterruptedError as error:
        print(f"pneuvib: {error}", file=sys.stderr)
        return error.exit_code
    except (ArithmeticError, np.linalg.LinAlgError) as error:  # a last line: the routes name their own failures
        print(f"pneuvib: error: {NumericalFailureError(args.run.__module__.rsplit('.', 1)[-1].removesuffix('_command'), f'{type(error).__name__}: {error}', 'the machine values may be out of any physical range: check them, or try another --method')}",
              file=sys.stderr)
    except PneuvibError as error:
        print(f"pneuvib: error: {error}", file=sys.stderr)
    except OSError as error:
        print(f"pneuvib: error: {error.strerror or error}: {error.filename or ''}".rstrip(": "), file=sys.stderr)
    except KeyboardInterrupt as interrupt:
        print("pneuvib: interrupted", file=sys.stderr)
        return 128 + getattr(interrupt, "signal_number", signal.SIGINT)
    return USAGE_ERROR


if __name__ == "__main__":
    sys.exit(main())
