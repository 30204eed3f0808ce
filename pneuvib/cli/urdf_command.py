"""``pneuvib urdf``: write a machine's URDF with its loop closures."""

from __future__ import annotations

import argparse
from pathlib import Path

from pneuvib.cli.machine_options import add_machine_options, machine_from_options
from pneuvib.urdf.machine_urdf import write_urdf


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "urdf",
        help="write the machine's URDF (with drake:ball_constraint loop closures)",
        description="Generate the URDF of a machine. World frame z up; the mechanism moves in the x-z plane.",
    )
    add_machine_options(parser)
    parser.add_argument("--out", default="urdf/pneuvib_planar.urdf", metavar="FILE",
                        help="output file, its folder created if missing (default urdf/pneuvib_planar.urdf)")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    machine = machine_from_options(args)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    path = write_urdf(machine, args.out)
    print(f"wrote {path}")
    return 0
