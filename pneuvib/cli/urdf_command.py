"""``pneuvib urdf``: write a machine's URDF with its loop closures."""

from __future__ import annotations

import argparse
from pathlib import Path

from pneuvib.cli.machine_options import add_machine_options, machine_from_options
from pneuvib.cli.output_paths import output_path
from pneuvib.model.mobility import is_spatial
from pneuvib.urdf.machine_urdf import write_urdf


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "urdf",
        help="write the machine's URDF (with drake:ball_constraint loop closures)",
        description="Generate the URDF of a machine. World frame z up; a planar machine moves in the x-z plane; a "
        'spatial one (mobility = "spatial") stands on universal-prismatic-spherical legs, its platform on a floating joint.',
    )
    add_machine_options(parser)
    parser.add_argument(
        "--out",
        metavar="FILE",
        type=output_path(create_parents=True),
        help="output file, its folder created if missing (default "
        "urdf/pneuvib_planar.urdf, or urdf/pneuvib_spatial.urdf for a spatial machine)",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    machine = machine_from_options(args)
    out = Path(args.out or ("urdf/pneuvib_spatial.urdf" if is_spatial(machine) else "urdf/pneuvib_planar.urdf"))
    out.parent.mkdir(parents=True, exist_ok=True)
    path = write_urdf(machine, out)
    print(f"wrote {path}")
    return 0
