"""Command-line options shared by the commands that act on a machine."""

from __future__ import annotations

import argparse

from pneuvib.exceptions import InvalidParameterError
from pneuvib.machine.machine_file import load_machine, reference_machine_path
from pneuvib.machine.parameters import Machine
from pneuvib.machine.spatial_machine import SpatialMachine


def add_machine_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--machine FILE`` and ``--set KEY=VALUE``."""
    parser.add_argument(
        "--machine",
        metavar="FILE",
        help="machine TOML file (default: the reference machine shipped with pneuvib)",
    )
    parser.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        dest="overrides",
        help="override a machine value by dotted key, e.g. supports.stiffness=7e4 or "
        "legs.leg1.bore=0.03; repeatable",
    )


def machine_from_options(args: argparse.Namespace, *, spatial: bool = False) -> Machine:
    """The machine the options name, with the overrides applied.

    Raises:
        InvalidParameterError: A spatial machine (``mobility = "spatial"``) for a command that takes
            planar machines only (every command but ``urdf``, ``simulate`` and ``modes``, so far).
    """
    machine = load_machine(args.machine, args.overrides)
    if isinstance(machine, SpatialMachine) and not spatial:
        raise InvalidParameterError("mobility", machine.mobility, "a planar machine for this command: so far spatial machines "
                                    "have their description, URDF (pneuvib urdf), time simulation (pneuvib simulate) and modes (pneuvib modes); "
                                    "the rest is to come")
    return machine


def machine_label(args: argparse.Namespace) -> str:
    """Where the machine came from, for summaries."""
    source = args.machine or f"reference machine ({reference_machine_path().name})"
    return source + (f" with {', '.join(args.overrides)}" if args.overrides else "")
