"""``pneuvib simulate``: steady-state CM ellipse of a machine by time simulation."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from pneuvib.cli.machine_options import add_machine_options, machine_from_options, machine_label

from pneuvib.exceptions import InvalidParameterError, OutputError
from pneuvib.simulation.time_simulation import SimulationSettings
from pneuvib.steady_state.methods import METHODS, steady_ellipse
from pneuvib.steady_state.time_domain import SteadyState, simulate_machine


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "simulate",
        help="simulate a machine to its steady-state CM ellipse",
        description="Simulate the closed-chain dynamics from rest at the reference pose until the "
        "platform's CM path repeats from period to period, then report its first-harmonic "
        "ellipse. Coordinates: world frame, z up; the platform moves in the x-z plane.",
    )
    add_machine_options(parser)
    parser.add_argument("--periods", type=int, default=200, metavar="N", help="most drive periods to simulate (default 200)")
    parser.add_argument("--tolerance", type=float, default=1e-6, help="relative period-to-period change that counts as steady (default 1e-6)")
    parser.add_argument("--steps-per-period", type=int, default=64, metavar="N", help="integration steps per drive period (default 64)")
    parser.add_argument(
        "--method",
        choices=METHODS,
        default="time",
        help="time simulation (default), periodic collocation (CasADi + IPOPT), the linearised model, or "
        "auto: linear inside its validated range, else time",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    parser.add_argument("--plot", metavar="FILE.png", help="write the CM trajectory with its ellipse")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    machine = machine_from_options(args)
    if args.plot and not Path(args.plot).parent.is_dir():
        raise OutputError(args.plot, f"folder '{Path(args.plot).parent}' does not exist")
    if args.method != "time":
        return _run_other_method(args, machine)
    settings = SimulationSettings(steps_per_period=args.steps_per_period)
    progress = None if args.json or not sys.stderr.isatty() else _print_progress
    result = simulate_machine(machine, settings, tolerance=args.tolerance, max_periods=args.periods, progress=progress)
    if progress is not None:
        print(file=sys.stderr)
    if args.plot:
        from pneuvib.plotting.ellipse_plot import plot_steady_state

        plot_steady_state(result, args.plot)
    if args.json:
        print(json.dumps({**result.as_dict(), "method": "time"}))
    else:
        print(summary(result, machine_label(args), args.tolerance, args.plot))
    return 0


def _run_other_method(args, machine) -> int:
    """--method periodic | linear | auto (no time history: --plot needs --method time)."""
    import time as clock

    if args.plot:
        raise InvalidParameterError("--plot", args.plot, "--method time (the other methods give no trajectory)")
    start = clock.perf_counter()
    result = steady_ellipse(
        machine, args.method, settings=SimulationSettings(steps_per_period=args.steps_per_period),
        tolerance=args.tolerance, max_periods=args.periods,
    )
    ellipse, mean, method, note = result.ellipse, result.mean, result.method, result.note
    extra = result.details
    data = {"ellipse": ellipse.as_dict(), "mean": {"x": float(mean[0]), "z": float(mean[1])}, **extra,
            "wall_s": clock.perf_counter() - start, "method": method}
    if note:
        data["method_note"] = note
    if args.json:
        print(json.dumps(data))
        return 0
    e = ellipse
    print("\n".join([
        f"pneuvib simulate --method {args.method}: {machine_label(args)}",
        "coordinates: world frame, z up; the platform moves in the x-z plane (the paper's Oy is z)",
        f"method used: {method}" + (f" ({note})" if note else "") + f"; {data['wall_s']:.3f} s wall",
        f"centre of oscillation  x = {mean[0] * 1e3:9.4f} mm   z = {mean[1] * 1e3:9.4f} mm",
        f"x amplitude  xa = {e.xa * 1e3:.4f} mm   phase_x = {math.degrees(e.phase_x):8.3f} deg",
        f"z amplitude  za = {e.za * 1e3:.4f} mm   phase_z = {math.degrees(e.phase_z):8.3f} deg",
        f"ellipse      a  = {e.a * 1e3:.4f} mm   b = {e.b * 1e3:.4f} mm   alpha1 = {e.alpha_deg:.3f} deg",
    ]))
    return 0


def _print_progress(periods: int, change: float) -> None:
    print(f"\rperiod {periods}: CM path change {change:.2e}", end="", file=sys.stderr, flush=True)


def summary(result: SteadyState, label: str, tolerance: float, plot: str = None) -> str:
    """A readable report of a steady state."""
    e = result.ellipse
    mm = 1e3
    lines = [
        f"pneuvib simulate: {label}",
        "coordinates: world frame, z up; the platform moves in the x-z plane (the paper's Oy is z)",
        f"steady after {result.periods} periods (change {result.change:.1e} < {tolerance:.0e}), "
        f"{result.wall_s:.2f} s wall",
        f"centre of oscillation  x = {result.mean[0] * mm:9.4f} mm   z = {result.mean[1] * mm:9.4f} mm",
        f"x amplitude  xa = {e.xa * mm:.4f} mm   phase_x = {math.degrees(e.phase_x):8.3f} deg",
        f"z amplitude  za = {e.za * mm:.4f} mm   phase_z = {math.degrees(e.phase_z):8.3f} deg",
        f"ellipse      a  = {e.a * mm:.4f} mm   b = {e.b * mm:.4f} mm   alpha1 = {e.alpha_deg:.3f} deg",
        f"largest loop-closure violation {result.max_constraint_violation:.1e} m",
    ]
    if plot:
        lines.append(f"plot written to {plot}")
    return "\n".join(lines)
