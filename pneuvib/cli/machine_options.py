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
        help="machine TOML file, or a shipped machine by name: reference (the default, the paper's planar machine) or "
        "hexapod (a spatial reference machine)",
    )
    parser.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        dest="overrides",
        help="override a machine value by dotted key, e.g. supports.stiffness=7e4 or legs.leg1.bore=0.03; repeatable",
    )


def machine_from_options(args: argparse.Namespace, *, spatial: bool = False) -> Machine:
    """The machine the options name, with the overrides applied.

    Raises:
        InvalidParameterError: A spatial machine (``mobility = "spatial"``) for a command that takes
            planar machines only (``pneumatics`` and ``sweep``; see ``SPATIAL_COMMANDS``).
    """
    machine = load_machine(args.machine, args.overrides)
    if isinstance(machine, SpatialMachine) and not spatial:
        raise InvalidParameterError(
            "mobility", machine.mobility, f"a planar machine for this command: spatial machines run {SPATIAL_COMMANDS} so far"
        )
    return machine


SPATIAL_COMMANDS = "simulate, modes, kinematics, pneumatics (without --pose), optimize --problem paper, convey, view and urdf"


def check_spatial_layout(machine: SpatialMachine) -> None:
    """Refuse a spatial layout whose legs' springs leave a direction of the platform free (a
    singular stiffness: the dynamics have nothing to hold it), naming that direction.

    Raises:
        InvalidParameterError: Such a layout.
    """
    from pneuvib.machine.spatial_layout import soft_direction

    direction = soft_direction(machine)
    if direction is not None:
        named = ", ".join(f"{name} {value:+.3f}" for name, value in zip(("x", "y", "z", "rx", "ry", "rz"), direction) if abs(value) > 1e-3)
        raise InvalidParameterError(
            "legs",
            f"a layout that leaves the direction ({named}) free",
            "pivots whose legs' springs hold every direction of the platform (x, y, z and the rotations "
            "rx, ry, rz); this one has no stiffness at the reference pose (pneuvib.optimisation."
            "spatial_layout_search finds layouts that hold)",
        )


def machine_label(args: argparse.Namespace) -> str:
    """Where the machine came from, for summaries."""
    source = args.machine or f"reference machine ({reference_machine_path().name})"
    return source + (f" with {', '.join(args.overrides)}" if args.overrides else "")
