"""The ``pneuvib`` command line."""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import warnings
from typing import Optional, Sequence

from pneuvib.interruption import Interrupted, latched_signals, raise_if_interrupted

COMMAND_MODULES = ("simulate", "kinematics", "modes", "optimize", "pneumatics", "sweep", "view", "urdf", "convey", "screen", "dem")
USAGE_ERROR = 2
EXIT_CODES = (
    "exit codes: 0 done; 1 a computation that failed (no convergence, no equilibrium, an unreachable pose); "
    "2 bad input, an output that cannot be written, or a result the hardware cannot deliver (a --strict refusal, an "
    "unstable machine); 130 interrupted by Ctrl-C, 143 by SIGTERM (no result file is written)"
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    import importlib

    from pneuvib import __version__

    parser = argparse.ArgumentParser(
        prog="pneuvib",
        description="Design toolkit for pneumatically actuated vibratory machines with a parallel "
        "mechanism, planar (the platform in the x-z plane) or spatial. World frame z up; SI units.",
        epilog=EXIT_CODES,
    )
    parser.add_argument("--version", action="version", version=f"pneuvib {__version__}")
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(f"pneuvib.cli.{name}_command").add_parser(subparsers)
    for subparser in subparsers.choices.values():
        subparser.epilog = subparser.epilog or EXIT_CODES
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
    """Entry point; returns the exit code (see ``EXIT_CODES``), with one line and no traceback on error.

    SIGINT and SIGTERM are latched for the whole run, module imports included, so
    that an interrupt which a solver caught still ends the run (:mod:`pneuvib.interruption`).
    """
    command = "pneuvib"
    try:
        with latched_signals(), warnings.catch_warnings():
            warnings.showwarning = _show_warning
            try:
                parser = build_parser()
                args = parser.parse_args(join_negative_values(parser, sys.argv[1:] if argv is None else argv))
                command = args.run.__module__.rsplit(".", 1)[-1].removesuffix("_command")
                code = args.run(args)
            except Interrupted:
                raise
            except Exception:
                raise_if_interrupted()  # a failure after a signal is the signal's (a module whose import it cut short fails anew)
                raise
            raise_if_interrupted()  # a signal that a library caught on the way: the run did not finish as it was asked
            return code
    except Interrupted as interrupt:
        print(f"pneuvib: {interrupt}" + ("; no result written" if interrupt.done is None else ""), file=sys.stderr)
        return interrupt.exit_code
    except KeyboardInterrupt:  # raised before the latch was set, or by code that ignores it
        print("pneuvib: interrupted (SIGINT); no result written", file=sys.stderr)
        return 128 + signal.SIGINT
    except Exception as error:  # noqa: BLE001 - every failure ends as one line, never a traceback
        return _report(error, command)


# The library names its arguments; the command line names the option that sets each one.
OPTIONS = {
    "variables": "--vary",
    "problem": "--problem",
    "objective": "--objective",
    "mirror": "--mirror",
    "points": "--points",
    "across": "--across",
    "placements": "--placements",
    "target_recovery": "--target-recovery",
    "stratification": "--stratification",
    "particles": "--particles",
    "duration": "--duration",
    "window": "--window",
    "cell": "--cell",
    "workers": "--workers",
    "resonance_margin": "--resonance-margin",
    "grid": "--grid",
    "latin_hypercube": "--latin-hypercube",
    "override": "--set",
}


def option_of(key: str) -> str:
    """The option that sets a library argument named in an error (``limits.KEY`` is ``--bound KEY``); other keys as they are."""
    if key.startswith("limits."):
        return f"--bound {key.removeprefix('limits.')}"
    return OPTIONS.get(key, key)


# What the library's advice names in words, as the command line's options say it.
ADVICE = {
    "the 'periodic' method (collocation)": "--method periodic",
    "the 'time' method": "--method time",
    "another method": "another --method",
    "more steps per period": "more --steps-per-period",
    "allow more periods": "allow more --periods",
    "a tolerance above it": "a --tolerance above it",
    "(strict)": "(--strict)",
    "(or a feed file)": "(or --feed FILE, or --feed gravel: the shipped 0-10 mm gravel on a 5 mm mesh)",
}


def in_options(message: str) -> str:
    """A library message with its advice in the command line's options (``ADVICE``)."""
    for words, option in ADVICE.items():
        message = message.replace(words, option)
    return message


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A library warning as one line on stderr, without the source line."""
    print(f"pneuvib: warning: {message}", file=sys.stderr)


def _report(error: Exception, command: str) -> int:
    """Print one line for ``error`` and return its exit code."""
    import numpy as np

    from pneuvib.exceptions import ComputationError, InputError, PneuvibError

    if isinstance(error, (ArithmeticError, np.linalg.LinAlgError)):  # a last line: the routes name their own failures
        error = ComputationError.numerical(
            command,
            f"{type(error).__name__}: {error}",
            "the machine values may be out of any physical range: check them, or try another --method",
        )
    if isinstance(error, InputError) and error.case == "invalid":
        error = InputError(option_of(error.key), error.value, error.allowed)
    if isinstance(error, PneuvibError):
        print(f"pneuvib: error: {in_options(str(error))}", file=sys.stderr)
        return error.exit_code
    if isinstance(error, OSError):
        print(f"pneuvib: error: {error.strerror or error}: {error.filename or ''}".rstrip(": "), file=sys.stderr)
        return USAGE_ERROR
    if os.environ.get("PNEUVIB_TRACEBACK"):
        import traceback

        traceback.print_exception(error)
    print(
        f"pneuvib: internal error in {command}: {type(error).__name__}: {error} (please report it with the command line; "
        "PNEUVIB_TRACEBACK=1 prints the traceback)",
        file=sys.stderr,
    )
    return 1


if __name__ == "__main__":
    sys.exit(main())
