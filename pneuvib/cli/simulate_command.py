"""``pneuvib simulate``: steady-state CM ellipse of a machine by time simulation."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time as clock

from pneuvib.cli.feasibility_output import add_strict_option, check_feasibility
from pneuvib.cli.machine_options import (
    add_machine_options,
    check_layout,
    machine_from_options,
    machine_label,
)
from pneuvib.cli.output_paths import FIGURE_FILE
from pneuvib.exceptions import InputError
from pneuvib.simulation.time_simulation import INTEGRATORS, SimulationSettings
from pneuvib.steady_state.methods import METHODS, steady_state_of
from pneuvib.steady_state.steady_motion import SteadyState
from pneuvib.steady_state.time_domain import simulate_machine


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
    parser.add_argument("--periods", type=int, metavar="N", help="time simulation: most drive periods to simulate (default 200)")
    parser.add_argument(
        "--tolerance",
        type=float,
        help="time simulation: relative period-to-period change that counts as steady "
        "(default 1e-6; the simulation's own floor is a few 1e-7, below which it stops and says so)",
    )
    parser.add_argument(
        "--steps-per-period",
        type=int,
        metavar="N",
        help=f"time simulation: integration steps per drive period, at least {MIN_STEPS_PER_PERIOD} (default 64). "
        "The fourth-order integrator's ellipse error on the reference machine: 0.3 %% at 16, 0.05 %% at 24, "
        "0.01 %% at 32, 6e-6 at 64",
    )
    parser.add_argument(
        "--integrator",
        choices=INTEGRATORS,
        help="time simulation: full (default), the closed chain's constraint dynamics with RK4, the reference; or "
        "reduced, the platform's three coordinates through the closed-form chart, integrated by CVODES in C "
        "(no drift; linear or gas springs and the ideal drive; --steps-per-period is then the output's samples)",
    )
    parser.add_argument(
        "--method",
        choices=METHODS,
        default="time",
        help="time simulation (default), periodic collocation (Newton, exact Jacobian), the linearised model, or "
        "auto: linear inside its validated range, else time",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of a summary")
    add_strict_option(parser)
    parser.add_argument("--plot", metavar="FILE.png", type=FIGURE_FILE, help="write the CM trajectory with its ellipse")
    parser.set_defaults(run=run)


MIN_STEPS_PER_PERIOD = 16  # below, the ellipse is off by several per cent (7.5 % in xa at 8 steps)
ACCURATE_STEPS_PER_PERIOD = 32  # from here on the integration error is near 0.01 % or below
TIME_OPTIONS = {"periods": 200, "tolerance": 1e-6, "steps_per_period": 64, "integrator": "full"}


def time_options(args: argparse.Namespace) -> dict:
    """The time simulation's options, checked under their flags' names, defaults filled in.

    Raises:
        InputError: A value out of range, or a time option with ``--method periodic|linear``.
    """
    given = {name: getattr(args, name) for name in TIME_OPTIONS if getattr(args, name) is not None}
    if given and args.method in ("periodic", "linear"):
        name = next(iter(given))
        raise InputError(
            f"--{name.replace('_', '-')}",
            given[name],
            f"no value with --method {args.method}: it sets the time simulation (--method time or auto)",
        )
    options = {**TIME_OPTIONS, **given}
    if not options["periods"] >= 2:
        raise InputError("--periods", options["periods"], "an integer >= 2")
    if not 0.0 < options["tolerance"] < 1.0:
        raise InputError("--tolerance", options["tolerance"], "a number in (0, 1)")
    steps = options["steps_per_period"]
    if steps < MIN_STEPS_PER_PERIOD:
        raise InputError(
            "--steps-per-period",
            steps,
            f"an integer >= {MIN_STEPS_PER_PERIOD}: with 8 steps the "
            "fourth-order integrator misses xa by 7.5 % on the reference machine, with 16 by 0.3 %",
        )
    if steps < ACCURATE_STEPS_PER_PERIOD and options["integrator"] == "full":
        print(
            f"pneuvib: warning: --steps-per-period {steps} leaves an integration error of about "
            f"{2e-4 * (ACCURATE_STEPS_PER_PERIOD / steps) ** 4 * 100:.2g} % in the ellipse (fourth order, as measured on the "
            f"reference machine; {ACCURATE_STEPS_PER_PERIOD} or more keep it near 0.01 % or below)",
            file=sys.stderr,
        )
    return options


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    options = time_options(args)
    machine = machine_from_options(args)
    start = clock.perf_counter()  # the other routes' wall time counts their models' building
    check_layout(machine)
    settings = SimulationSettings(steps_per_period=options["steps_per_period"], integrator=options["integrator"])
    if args.method == "time":
        from pneuvib.cli.progress_report import ProgressReport

        progress = None if args.json or not sys.stderr.isatty() else ProgressReport()
        try:
            result = simulate_machine(machine, settings, tolerance=options["tolerance"], max_periods=options["periods"], progress=progress)
        finally:
            if progress is not None:
                progress.finish()
    else:
        result = steady_state_of(machine, args.method, settings=settings, tolerance=options["tolerance"], max_periods=options["periods"])
        result = dataclasses.replace(result, wall_s=clock.perf_counter() - start)
    feasibility = check_feasibility(machine, result.period, strict=args.strict)
    reach = result.details.get("linear_range")
    if reach is not None and not reach["within_strokes"]:
        low, high = (v * 1e3 for v in reach["stroke_range"])
        print(
            f"pneuvib: warning: the linear result is far outside the linear model's range: its strokes reach {low:.4g} to "
            f"{high:.4g} mm, beyond the cylinders' {machine.stroke_limits.shortest * 1e3:g} to {machine.stroke_limits.longest * 1e3:g} mm "
            "(stroke_limits): no motion this machine can make; --method periodic or time gives the nonlinear machine",
            file=sys.stderr,
        )
    if args.plot:
        from pneuvib.plotting.ellipse_plot import plot_steady_state

        plot_steady_state(result, args.plot)
    if args.json:
        print(json.dumps({**result.as_dict(), "feasibility": feasibility.as_dict()}))
        return 0
    print(summary(result, machine_label(args), options["tolerance"], args.method, args.plot))
    print(feasibility_summary(feasibility))
    return 0


def feasibility_summary(report) -> str:
    """The feasibility report, one line per item."""
    lines = ["feasibility: " + ("every item within its limit" if report.ok else f"{len(report.violations)} item(s) VIOLATED")]
    for check in report.checks:
        lines.append(f"  {'ok      ' if check.ok else 'VIOLATED'} {check.name}: {check.message}")
    return "\n".join(lines)


def summary(result: SteadyState, label: str, tolerance: float, asked: str = "time", plot: str = None) -> str:
    """A readable report of a steady state, of either mobility: the CM in the world x–z plane, and
    where it moves in 3-D its y, its ellipse in space and the attitude's rotation vector too."""
    e = result.ellipse
    mm = 1e3
    route = {
        "time": f"steady after {result.periods} periods (change {result.change or 0.0:.1e} < {tolerance:.0e})",
        "periodic": f"the periodic orbit by collocation ({result.steps_per_period} phases)",
        "linear": "the linear model about the static pose",
    }[result.method]
    lines = [
        f"pneuvib simulate{'' if asked == 'time' else ' --method ' + asked}: {label}",
        "coordinates: world frame, z up; "
        + (
            "the CM's x, y, z and the attitude's rotation vector"
            if result.spatial
            else "the platform moves in the x-z plane (the paper's Oy is z)"
        ),
        f"method used: {result.method}" + (f" ({result.note})" if result.note else "") + f"; {route}; {result.wall_s:.3f} s wall",
        f"centre of oscillation  x = {result.cm_mean[0] * mm:9.4f} mm   "
        + (f"y = {result.cm_mean[1] * mm:9.4f} mm   " if result.spatial else "")
        + f"z = {result.cm_mean[2] * mm:9.4f} mm   mean tilt = {math.degrees(result.mean_tilt):.4f} deg",
        f"x amplitude  xa = {e.xa * mm:.4f} mm   phase_x = {math.degrees(e.phase_x):8.3f} deg",
        f"z amplitude  za = {e.za * mm:.4f} mm   phase_z = {math.degrees(e.phase_z):8.3f} deg",
        f"ellipse      a  = {e.a * mm:.4f} mm   b = {e.b * mm:.4f} mm   alpha1 = {e.alpha_deg:.3f} deg (in the x-z plane)",
    ]
    if result.spatial:
        lines += [
            "CM amplitude [mm]: " + ", ".join(f"{axis} {value * mm:.4f}" for axis, value in zip("xyz", result.cm_amplitude)),
            "mean attitude (rotation vector) [mrad]: "
            + ", ".join(f"{axis} {value * mm:.4f}" for axis, value in zip("xyz", result.mean_rotation)),
            "rotation amplitude [mrad]: " + ", ".join(f"{axis} {value * mm:.4f}" for axis, value in zip("xyz", result.rotation_amplitude)),
            f"CM ellipse in space: a = {result.a * mm:.4f} mm, b = {result.b * mm:.4f} mm, major axis "
            f"({', '.join(f'{v:+.3f}' for v in result.major_axis)}), normal ({', '.join(f'{v:+.3f}' for v in result.normal)})",
        ]
    if result.max_constraint_violation is not None:
        lines.append(f"largest loop-closure violation {result.max_constraint_violation:.1e} m")
    reach = result.details.get("linear_range")
    if reach is not None:
        lines.append(
            f"linear range: largest stroke amplitude {reach['largest_stroke_amplitude'] * 1e3:.4g} mm ("
            + ("inside" if reach["within_validated_range"] else "OUTSIDE")
            + f" the validated {reach['validated_stroke_amplitude'] * 1e3:g} mm); "
            + ("within the cylinders' strokes" if reach["within_strokes"] else "BEYOND the cylinders' strokes: not this machine's motion")
        )
    if plot:
        lines.append(f"plot written to {plot}")
    return "\n".join(lines)
