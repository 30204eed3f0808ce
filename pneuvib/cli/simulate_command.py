"""``pneuvib simulate``: steady-state CM ellipse of a machine by time simulation."""

from __future__ import annotations

import argparse
import json
import math
import sys

from pneuvib.cli.feasibility_output import add_strict_option, check_feasibility
from pneuvib.cli.machine_options import (
    add_machine_options,
    check_layout,
    machine_from_options,
    machine_label,
)
from pneuvib.cli.output_paths import FIGURE_FILE
from pneuvib.exceptions import InvalidParameterError
from pneuvib.machine.spatial_machine import SpatialMachine
from pneuvib.simulation.time_simulation import INTEGRATORS, SimulationSettings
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
        InvalidParameterError: A value out of range, or a time option with ``--method periodic|linear``.
    """
    given = {name: getattr(args, name) for name in TIME_OPTIONS if getattr(args, name) is not None}
    if given and args.method in ("periodic", "linear"):
        name = next(iter(given))
        raise InvalidParameterError(
            f"--{name.replace('_', '-')}",
            given[name],
            f"no value with --method {args.method}: it sets the time simulation (--method time or auto)",
        )
    options = {**TIME_OPTIONS, **given}
    if not options["periods"] >= 2:
        raise InvalidParameterError("--periods", options["periods"], "an integer >= 2")
    if not 0.0 < options["tolerance"] < 1.0:
        raise InvalidParameterError("--tolerance", options["tolerance"], "a number in (0, 1)")
    steps = options["steps_per_period"]
    if steps < MIN_STEPS_PER_PERIOD:
        raise InvalidParameterError(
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
    machine = machine_from_options(args, spatial=True)
    if isinstance(machine, SpatialMachine):
        return _run_spatial(args, machine, options)
    if args.method != "time":
        return _run_other_method(args, machine, options)
    settings = SimulationSettings(steps_per_period=options["steps_per_period"], integrator=options["integrator"])
    from pneuvib.cli.progress_report import ProgressReport

    progress = None if args.json or not sys.stderr.isatty() else ProgressReport()
    try:
        result = simulate_machine(machine, settings, tolerance=options["tolerance"], max_periods=options["periods"], progress=progress)
    finally:
        if progress is not None:
            progress.finish()
    from pneuvib.ellipse.platform_period import PlatformPeriod

    last = result.last_period()
    feasibility = check_feasibility(
        machine, PlatformPeriod(last.time, last.platform_pose, machine.drive.angular_frequency), strict=args.strict
    )
    if args.plot:
        from pneuvib.plotting.ellipse_plot import plot_steady_state

        plot_steady_state(result, args.plot)
    if args.json:
        print(json.dumps({**result.as_dict(), "method": "time", "feasibility": feasibility.as_dict()}))
    else:
        print(summary(result, machine_label(args), options["tolerance"], args.plot))
        print(feasibility_summary(feasibility))
    return 0


def _run_spatial(args, machine, options: dict) -> int:
    """A spatial machine: its time simulation (the full chain, or the reduced coordinates), its
    periodic orbit (collocation on the compiled reduced dynamics) or its linear model."""
    from pneuvib.steady_state.spatial_steady_state import (
        linear_spatial_steady_state,
        periodic_spatial_steady_state,
        simulate_spatial_machine,
    )

    check_layout(machine)
    if args.method == "linear":
        result = linear_spatial_steady_state(machine)
    elif args.method == "periodic":
        result = periodic_spatial_steady_state(machine)
    else:
        settings = SimulationSettings(steps_per_period=options["steps_per_period"], integrator=options["integrator"])
        result = simulate_spatial_machine(machine, settings, tolerance=options["tolerance"], max_periods=options["periods"])
    feasibility = check_feasibility(machine, result.period_poses(), strict=args.strict)
    if args.plot:
        from pneuvib.plotting.ellipse_plot import plot_spatial_steady_state
        from pneuvib.steady_state.spatial_steady_state import spatial_period

        plot_spatial_steady_state(result, spatial_period(machine, result, 64), args.plot)
    data = {
        **result.as_dict(),
        "method": args.method if args.method in ("linear", "periodic") else "time",
        "feasibility": feasibility.as_dict(),
    }
    if args.json:
        print(json.dumps(data))
        return 0
    cm, rotation = data["cm"], data["rotation"]
    print(
        "\n".join(
            [
                f"pneuvib simulate (spatial, {data['method']}): {machine_label(args)}",
                "coordinates: world frame, z up; the CM's x, y, z and the attitude's rotation vector",
                (
                    f"the linear model about the static pose, {result.wall_s:.2f} s"
                    if data["method"] == "linear"
                    else f"the periodic orbit by collocation ({result.steps_per_period} phases), closure violation at most "
                    f"{result.max_constraint_violation:.1e} m, {result.wall_s:.2f} s"
                    if data["method"] == "periodic"
                    else f"steady after {result.periods} periods, closure violation at most {result.max_constraint_violation:.1e} m, {result.wall_s:.2f} s"
                ),
                "centre of oscillation [mm]: "
                + ", ".join(f"{axis} {data['mean'][axis] * 1e3:.4f}" for axis in "xyz")
                + "; mean attitude (rotation vector) [mrad]: "
                + ", ".join(f"{axis} {value * 1e3:.4f}" for axis, value in zip("xyz", data["mean"]["rotation"])),
                "CM amplitude [mm]: " + ", ".join(f"{axis} {value * 1e3:.4f}" for axis, value in zip("xyz", cm["amplitude"])),
                "rotation amplitude [mrad]: " + ", ".join(f"{axis} {value * 1e3:.4f}" for axis, value in zip("xyz", rotation["amplitude"])),
                f"CM ellipse: a = {result.a * 1e3:.4f} mm, b = {result.b * 1e3:.4f} mm, major axis "
                f"({', '.join(f'{v:+.3f}' for v in result.major_axis)}), normal ({', '.join(f'{v:+.3f}' for v in result.normal)})",
                feasibility_summary(feasibility),
                *([f"plot written to {args.plot}"] if args.plot else []),
            ]
        )
    )
    return 0


def _run_other_method(args, machine, options: dict) -> int:
    """--method periodic | linear | auto (no time history: --plot needs --method time)."""
    import time as clock

    if args.plot:
        raise InvalidParameterError("--plot", args.plot, "--method time (the other methods give no trajectory)")
    start = clock.perf_counter()
    result = steady_ellipse(
        machine,
        args.method,
        settings=SimulationSettings(steps_per_period=options["steps_per_period"], integrator=options["integrator"]),
        tolerance=options["tolerance"],
        max_periods=options["periods"],
    )
    ellipse, mean, method, note = result.ellipse, result.mean, result.method, result.note
    extra = result.details
    feasibility = check_feasibility(machine, result.period, strict=args.strict)
    data = {
        "ellipse": ellipse.as_dict(),
        "mean": {"x": float(mean[0]), "z": float(mean[1]), "tilt": float(result.period.mean_pose[2])},
        **extra,
        "wall_s": clock.perf_counter() - start,
        "method": method,
        "feasibility": feasibility.as_dict(),
    }
    if note:
        data["method_note"] = note
    reach = extra.get("linear_range")
    if reach is not None and not reach["within_strokes"]:
        low, high = (v * 1e3 for v in reach["stroke_range"])
        print(
            f"pneuvib: warning: the linear result is far outside the linear model's range: its strokes reach {low:.4g} to "
            f"{high:.4g} mm, beyond the cylinders' {machine.stroke_limits.shortest * 1e3:g} to {machine.stroke_limits.longest * 1e3:g} mm "
            "(stroke_limits): no motion this machine can make; --method periodic or time gives the nonlinear machine",
            file=sys.stderr,
        )
    if args.json:
        print(json.dumps(data))
        return 0
    e = ellipse
    range_line = (
        []
        if reach is None
        else [
            f"linear range: largest stroke amplitude {reach['largest_stroke_amplitude'] * 1e3:.4g} mm ("
            + ("inside" if reach["within_validated_range"] else "OUTSIDE")
            + f" the validated {reach['validated_stroke_amplitude'] * 1e3:g} mm); "
            + ("within the cylinders' strokes" if reach["within_strokes"] else "BEYOND the cylinders' strokes: not this machine's motion")
        ]
    )
    print(
        "\n".join(
            [
                f"pneuvib simulate --method {args.method}: {machine_label(args)}",
                "coordinates: world frame, z up; the platform moves in the x-z plane (the paper's Oy is z)",
                f"method used: {method}" + (f" ({note})" if note else "") + f"; {data['wall_s']:.3f} s wall",
                f"centre of oscillation  x = {mean[0] * 1e3:9.4f} mm   z = {mean[1] * 1e3:9.4f} mm   "
                f"mean tilt = {math.degrees(data['mean']['tilt']):.4f} deg",
                f"x amplitude  xa = {e.xa * 1e3:.4f} mm   phase_x = {math.degrees(e.phase_x):8.3f} deg",
                f"z amplitude  za = {e.za * 1e3:.4f} mm   phase_z = {math.degrees(e.phase_z):8.3f} deg",
                f"ellipse      a  = {e.a * 1e3:.4f} mm   b = {e.b * 1e3:.4f} mm   alpha1 = {e.alpha_deg:.3f} deg",
                *range_line,
                feasibility_summary(feasibility),
            ]
        )
    )
    return 0


def feasibility_summary(report) -> str:
    """The feasibility report, one line per item."""
    lines = ["feasibility: " + ("every item within its limit" if report.ok else f"{len(report.violations)} item(s) VIOLATED")]
    for check in report.checks:
        lines.append(f"  {'ok      ' if check.ok else 'VIOLATED'} {check.name}: {check.message}")
    return "\n".join(lines)


def summary(result: SteadyState, label: str, tolerance: float, plot: str = None) -> str:
    """A readable report of a steady state."""
    e = result.ellipse
    mm = 1e3
    lines = [
        f"pneuvib simulate: {label}",
        "coordinates: world frame, z up; the platform moves in the x-z plane (the paper's Oy is z)",
        f"steady after {result.periods} periods (change {result.change:.1e} < {tolerance:.0e}), {result.wall_s:.2f} s wall",
        f"centre of oscillation  x = {result.mean[0] * mm:9.4f} mm   z = {result.mean[1] * mm:9.4f} mm   "
        f"mean tilt = {math.degrees(result.as_dict()['mean']['tilt']):.4f} deg",
        f"x amplitude  xa = {e.xa * mm:.4f} mm   phase_x = {math.degrees(e.phase_x):8.3f} deg",
        f"z amplitude  za = {e.za * mm:.4f} mm   phase_z = {math.degrees(e.phase_z):8.3f} deg",
        f"ellipse      a  = {e.a * mm:.4f} mm   b = {e.b * mm:.4f} mm   alpha1 = {e.alpha_deg:.3f} deg",
        f"largest loop-closure violation {result.max_constraint_violation:.1e} m",
    ]
    if plot:
        lines.append(f"plot written to {plot}")
    return "\n".join(lines)
