"""``pneuvib pneumatics``: pressure ↔ stiffness, force–stroke curves and actuator force limits."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from pneuvib.cli.machine_options import add_machine_options, machine_from_options, machine_label
from pneuvib.exceptions import InvalidParameterError, OutputError
from pneuvib.pneumatics.report import pneumatics_report

BAR = 1e5


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "pneumatics",
        help="gas-spring stiffness from charge pressure, force-stroke curves, actuator force limits",
        description="Tabulate each leg's gas spring (charge pressure <-> small-signal stiffness, "
        "force-stroke curve) and the actuators' force limit from the supply pressure. Charge "
        "pressures are absolute, the supply pressure is gauge; SI units in --json.",
    )
    add_machine_options(parser)
    parser.add_argument("--strokes", metavar="LO:HI:N", help="strokes of the force-stroke curve [m] (default: the whole cylinder)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--plot", metavar="FILE.png", help="plot stiffness vs pressure, force vs stroke and the supply limit")
    parser.set_defaults(run=run)


def parse_strokes(text: str) -> np.ndarray:
    """``lo:hi:n`` → n strokes [m]."""
    parts = text.split(":")
    try:
        low, high, count = float(parts[0]), float(parts[1]), int(parts[2])
    except (ValueError, IndexError):
        raise InvalidParameterError("--strokes", text, "LO:HI:N, e.g. -0.01:0.01:21") from None
    if len(parts) != 3 or not low < high or count < 2:
        raise InvalidParameterError("--strokes", text, "LO:HI:N with LO < HI and N >= 2")
    return np.linspace(low, high, count)


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    if args.plot and not Path(args.plot).parent.is_dir():
        raise OutputError(args.plot, f"folder '{Path(args.plot).parent}' does not exist")
    machine = machine_from_options(args)
    report = pneumatics_report(machine, parse_strokes(args.strokes) if args.strokes else None)
    if args.plot:
        from pneuvib.plotting.pneumatics_plot import plot_pneumatics

        plot_pneumatics(machine, args.plot)
    if args.json:
        print(json.dumps(report))
        return 0
    atmosphere = report["atmospheric_pressure"]
    lines = [
        f"pneuvib pneumatics: {machine_label(args)}",
        f"polytropic index n = {machine.pneumatics.polytropic_index:g}; pressures in bar, "
        "charge absolute (gauge in brackets)",
        f"{'leg':6} {'charge p1':>16} {'rod side p2':>12} {'k [N/mm]':>9} {'k range [N/mm]':>16} {'V1 [cm³]':>9} {'A1 [cm²]':>9} {'F(0) [N]':>9}",
    ]
    for name, leg in report["legs"].items():
        k_range = leg["stiffness_range"]
        lines.append(
            f"{name:6} {leg['charge_pressure'] / BAR:7.3f} ({(leg['charge_pressure'] - atmosphere) / BAR:5.2f}) "
            f"{leg['rod_side_pressure'] / BAR:12.3f} {leg['stiffness'] / 1e3:9.2f} "
            f"{k_range['min'] / 1e3:7.1f}..{k_range['max'] / 1e3:<7.1f} "
            f"{leg['chamber_volume'] * 1e6:9.2f} {leg['piston_area'] * 1e4:9.3f} {leg['preload']:9.1f}"
        )
    actuator = report["actuator"]
    lines += [
        f"actuators: supply {actuator['supply_pressure'] / BAR:.2f} bar gauge gives F_max = {actuator['max_force']:.0f} N, "
        f"so F0 (sin + 1) is deliverable up to F0 = {actuator['max_force_amplitude']:.0f} N",
        f"the drive's F0 = {actuator['force_amplitude']:.0f} N needs {actuator['supply_pressure_needed'] / BAR:.2f} bar gauge",
    ]
    if args.plot:
        lines.append(f"plot written to {args.plot}")
    print("\n".join(lines))
    return 0
