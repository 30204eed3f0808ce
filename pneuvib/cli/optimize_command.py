"""``pneuvib optimize``: gradient-based design of the drive, the supports and the machine itself on the periodic steady state."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from pneuvib.atomic_file import atomic_path
from pneuvib.cli.ellipse_option import parse_ellipse_option
from pneuvib.cli.feasibility_output import add_strict_option, check_feasibility
from pneuvib.cli.machine_options import (
    add_feed_option,
    add_machine_options,
    check_layout,
    machine_from_options,
    machine_label,
    machine_with_feed,
)
from pneuvib.cli.output_paths import output_path
from pneuvib.cli.progress_report import ProgressReport
from pneuvib.cli.simulate_command import feasibility_summary
from pneuvib.exceptions import ComputationError, InputError
from pneuvib.feasibility.feasibility_report import RESONANCE_MARGIN
from pneuvib.machine.machine_file import save_machine
from pneuvib.machine.parameters import Machine

UNITS = {
    "force_amplitude": ("F0", 1.0, "N"),
    "phase_offset": ("dphi", 1.0, "rad"),
    "stiffness": ("k", 1e-3, "N/mm"),
    "damping": ("c", 1e-3, "N s/mm"),
    "angular_frequency": ("omega", 1.0, "rad/s"),
}
# a machine value's unit in the summaries, by the end of its key
MACHINE_UNITS = {
    "bore": ("mm", 1e3),
    "base_x": ("mm", 1e3),
    "platform_x": ("mm", 1e3),
    "pivot_height": ("mm", 1e3),
    "supply_pressure": ("bar", 1e-5),
    "charge_pressure": ("bar abs", 1e-5),
    "stiffness": ("N/mm", 1e-3),
    "force_amplitude": ("N", 1.0),
    "phase": ("rad", 1.0),
}


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "optimize",
        help="design the drive, the supports and the machine itself on the periodic steady state: the paper's "
        "problem, a target ellipse, or conveying (CasADi + IPOPT)",
        description="Solve the periodic orbit and the design together as one CasADi NLP with IPOPT. "
        "'paper': maximise the CM's x-amplitude (or another, or the major semi-axis) within a box around "
        "nominal and the legs' strokes, as the paper's ADAMS study; 'target': match a wanted ellipse within the stroke, "
        "supply and pressure limits; 'convey': convey material at a target velocity, one way and as uniform as "
        "possible along the whole deck (the event-driven particle model at each deck point, with exact "
        "derivatives), with every point's throw number in a window, within the target problem's limits; 'screen': "
        "the screen's capacity or efficiency for the machine's [feed] (--feed), by the kinetic screening model on the "
        "particle model's velocities and landings, with exact derivatives, the flow crossing the deck one way. "
        "World frame z up; the ellipse lies in the x-z plane; deck coordinates from the deck's centre, "
        "positive toward its +x end.",
    )
    add_machine_options(parser)
    parser.add_argument("--problem", choices=("paper", "target", "convey", "screen"), default="paper")
    parser.add_argument(
        "--objective",
        choices=("xa", "a", "fit", "bore", "air", "ya", "za", "capacity", "efficiency"),
        help="paper problem: maximise the CM's amplitude along x (xa, the default) or z (za), or its ellipse's major "
        "semi-axis (a), and on a spatial machine its amplitude along y (ya); target problem: fit (least squares, the default), or once the target is reached the least "
        "actuator bore (bore) or the least compressed-air consumption (air, normal litres per minute); screen problem: "
        "capacity (the largest feed rate at --target-recovery, the default) or efficiency (at the feed's rate)",
    )
    parser.add_argument(
        "--vary",
        metavar="KEY,KEY,...",
        help="the design variables by machine-file key (default "
        "drive.force_amplitude,drive.phase_offset,supports.stiffness); also supports.damping, "
        "drive.frequency, and the machine itself: legs.<name>.bore, legs.<name>.base_x, "
        "legs.<name>.platform_x, geometry.pivot_height, pneumatics.supply_pressure, legs.<name>.stiffness, "
        "legs.<name>.charge_pressure, legs.<name>.rod_pressure, legs.<name>.force_amplitude, legs.<name>.phase, "
        "and on a spatial machine legs.<name>.base_y, legs.<name>.platform_y",
    )
    parser.add_argument(
        "--bound",
        action="append",
        default=[],
        metavar="KEY=LO:HI",
        help="bounds of a varied key, SI units "
        "(repeatable); the defaults: the problem's limits for the drive and supports, and for the machine "
        "bores Ø16-Ø125 mm (and 1.25 x the rod at least), pivots on their own half of their plates, the pivot height 0.5-1.5 H0, the "
        "supply 1 bar to pneumatics.max_pressure",
    )
    parser.add_argument(
        "--mirror",
        action="store_true",
        help="tie each varied pivot to the leg mirrored about x = 0 (a spatial machine's: or else y = 0), which takes the "
        "value mirrored in that plane",
    )
    parser.add_argument(
        "--inclination",
        metavar="LO:HI",
        help="with the layout varied: every leg's inclination from the "
        "horizontal at the reference pose [deg] (default 30:60; the paper recommends near 45)",
    )
    parser.add_argument(
        "--max-condition",
        type=float,
        metavar="C",
        help="with the layout varied: the largest condition number "
        "of the leg-rate Jacobian along the orbit (default 10; the reference machine has 1.9)",
    )
    parser.add_argument(
        "--target",
        metavar="a=…,b=…,alpha=…",
        help="target problem only: semi-axes [m] and inclination [deg] or "
        "alpha=free (default: the paper's section 5, a = 2.5 mm, b = 0.5 mm, alpha = 0); the Python API's "
        "Target takes radians",
    )
    parser.add_argument(
        "--bounds",
        metavar="30%|0.3",
        help="paper problem only: box half-width around nominal, as a percentage "
        "with %% (30%%) or as a fraction in (0, 1) (0.3): both mean ±30 %%, as bounds=0.3 in the API (default 30%%)",
    )
    parser.add_argument(
        "--target-velocity",
        type=float,
        metavar="V",
        help="convey problem only: the conveying velocity wanted "
        f"at every deck point [m/s], positive toward the deck's +x end (default {DEFAULT_TARGET_VELOCITY} m/s)",
    )
    parser.add_argument(
        "--throw-window",
        metavar="LO:HI",
        help="convey and screen problems: the range every deck point's throw number keeps (convey's default 1.2:3.0: "
        "hopping everywhere, and periodic, below the chaos near 3.3; screen's 0:3.0)",
    )
    parser.add_argument("--points", type=int, metavar="N", help="convey and screen problems: deck points from end to end (default 21)")
    parser.add_argument(
        "--placements", type=int, metavar="N", help="convey and screen problems: placement phases per deck point (default 16)"
    )
    add_feed_option(parser)
    parser.add_argument(
        "--target-recovery",
        type=float,
        metavar="R",
        help="screen problem only: the undersize recovery the capacity keeps (default 0.9)",
    )
    parser.add_argument(
        "--max-discharge-depth",
        type=float,
        metavar="M",
        help="screen problem only: the bed's deepest at the discharge end at the objective's feed rate [m] (default: no "
        "limit; the result says where it passes 4 x the aperture, the sizing rule of thumb)",
    )
    parser.add_argument(
        "--tilt",
        type=float,
        metavar="DEG",
        help="hold the platform's mean tilt in operation [deg], "
        "positive lifting the +x end, in any problem: a working angle set by the supports' charges "
        "(vary legs.<name>.charge_pressure and legs.<name>.rod_pressure of the supports); the deck then works "
        "at this tilt plus deck.inclination",
    )
    parser.add_argument(
        "--starts",
        type=int,
        metavar="N",
        help="target and convey problems: IPOPT starts, the best designs of the linear model's screen (default 4 for target, 2 for convey)",
    )
    parser.add_argument("--verify-grid", type=int, metavar="N", help="paper problem: also evaluate an N x N x N grid over the box")
    parser.add_argument(
        "--resonance-margin",
        type=float,
        default=RESONANCE_MARGIN,
        metavar="FRACTION",
        help=f"every problem: keep the drive at least this fraction of each natural frequency away from it "
        f"(default {RESONANCE_MARGIN:g}, the feasibility report's; 0 leaves it free)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_strict_option(parser)
    parser.add_argument(
        "--report",
        metavar="DIR",
        type=output_path(folder=True),
        help="write result.json and ellipse.png (the optimum beside nominal, and the "
        "target), and for --problem convey deck.png (the deck profile at the optimum), into DIR, created with its parents if missing",
    )
    parser.add_argument(
        "--save-machine",
        metavar="FILE.toml",
        type=output_path(suffixes=(".toml",)),
        help="write the optimum as a machine file (the machine with "
        "--set and the design applied, a header saying where it came from and what it meets), which every "
        "command's --machine accepts; only when the solve succeeded",
    )
    parser.set_defaults(run=run)


DEFAULT_TARGET_VELOCITY = 0.05  # [m/s]
BOUNDS_ALLOWED = "a percentage with % in (0%, 100%), e.g. 30%, or a fraction in (0, 1), e.g. 0.3 (both ±30 %)"


def parse_bounds(text: str) -> float:
    """'30%' → 0.3 and '0.3' → 0.3, the API's relative half-width; a bare number outside (0, 1) is an error."""
    percentage = text.strip().endswith("%")
    try:
        value = float(text.strip().rstrip("%"))
    except ValueError:
        raise InputError("--bounds", text, BOUNDS_ALLOWED) from None
    value = value / 100.0 if percentage else value
    if not 0.0 < value < 1.0:
        raise InputError("--bounds", text, BOUNDS_ALLOWED)
    return value


def parse_range(text: str, option: str, allowed: str = "LO:HI with LO < HI") -> tuple[float, float]:
    """'LO:HI' → (LO, HI)."""
    try:
        low, high = (float(part) for part in text.split(":"))
    except ValueError:
        raise InputError(option, text, allowed) from None
    if not low < high:
        raise InputError(option, text, allowed)
    return low, high


def design_variables(args: argparse.Namespace):
    """(--vary's keys or the default three, --bound's ranges by key)."""
    from pneuvib.optimisation.design_problem import DESIGN_VARIABLES

    keys = [key.strip() for key in args.vary.split(",") if key.strip()] if args.vary else list(DESIGN_VARIABLES)
    if not keys:
        raise InputError("--vary", args.vary, "KEY,KEY,... with at least one key")
    limits = {}
    for text in args.bound:
        key, sep, span = text.partition("=")
        if not sep:
            raise InputError("--bound", text, "KEY=LO:HI, e.g. legs.leg2.bore=0.032:0.08")
        limits[key.strip()] = parse_range(span, f"--bound {key.strip()}")
    return keys, limits


def check_problem_options(args: argparse.Namespace) -> None:
    """Options that belong to the other problem are errors, not silently ignored."""
    if args.objective is not None:
        allowed = {
            "paper": ("xa", "ya", "za", "a"),  # ya where the CM moves in y: the problem says so
            "target": ("fit", "bore", "air"),
            "convey": (),
            "screen": ("capacity", "efficiency"),
        }[args.problem]
        if args.objective not in allowed:
            raise InputError(
                "--objective",
                args.objective,
                f"with --problem {args.problem}: " + (", ".join(allowed) if allowed else "none (it has its own goal)"),
            )
    belongs = {
        "--bounds": ("paper",),
        "--target": ("target",),
        "--target-velocity": ("convey",),
        "--throw-window": ("convey", "screen"),
        "--points": ("convey", "screen"),
        "--placements": ("convey", "screen"),
        "--feed": ("screen",),
        "--target-recovery": ("screen",),
        "--max-discharge-depth": ("screen",),
    }
    for option, problems in belongs.items():
        value = getattr(args, option.lstrip("-").replace("-", "_"))
        if value is not None and args.problem not in problems:
            raise InputError(option, value, f"no value with --problem {args.problem}: it sets up --problem {' and '.join(problems)}")
    if args.verify_grid is not None and args.tilt is not None:
        raise InputError("--verify-grid", args.verify_grid, "no value with --tilt: the grid's designs do not hold the tilt")
    if args.problem in ("convey", "screen") and args.verify_grid is not None:
        raise InputError(
            "--verify-grid", args.verify_grid, f"no value with --problem {args.problem}: it checks the paper and target problems"
        )


def conveying_goal(args: argparse.Namespace):
    """The convey problem's goal from the options; a value the goal refuses is named by its option."""
    from pneuvib.optimisation.conveying_goal import (
        DEFAULT_POINTS,
        DEFAULT_THROW_WINDOW,
        ConveyingGoal,
    )

    window = DEFAULT_THROW_WINDOW
    if args.throw_window is not None:
        window = parse_range(args.throw_window, "--throw-window", "LO:HI with 0 <= LO < HI, e.g. 1.2:3.0")
    velocity = DEFAULT_TARGET_VELOCITY if args.target_velocity is None else args.target_velocity
    placements = {} if args.placements is None else {"placements": args.placements}
    try:
        return ConveyingGoal(velocity, window, DEFAULT_POINTS if args.points is None else args.points, **placements)
    except InputError as error:
        option = GOAL_OPTIONS[error.key]
        raise InputError(option, args.throw_window if option == "--throw-window" else error.value, error.allowed) from None


GOAL_OPTIONS = {  # a goal's keys, as the options set them
    "target_velocity": "--target-velocity",
    "throw_window": "--throw-window",
    "points": "--points",
    "placements": "--placements",
    "target_recovery": "--target-recovery",
    "objective": "--objective",
    "max_discharge_depth": "--max-discharge-depth",
}


def screen_goal(args: argparse.Namespace):
    """The screen problem's goal from the options; a value the goal refuses is named by its option."""
    from pneuvib.optimisation.screening_goal import ScreenGoal

    values = {}
    if args.throw_window is not None:
        values["throw_window"] = parse_range(args.throw_window, "--throw-window", "LO:HI with 0 <= LO < HI, e.g. 0:3.0")
    for key in ("points", "placements", "target_recovery", "objective", "max_discharge_depth"):
        if getattr(args, key) is not None:
            values[key] = getattr(args, key)
    try:
        return ScreenGoal(**values)
    except InputError as error:
        option = GOAL_OPTIONS[error.key]
        raise InputError(option, args.throw_window if option == "--throw-window" else error.value, error.allowed) from None


def parse_target(text: str, machine: Machine):
    """'a=…,b=…,alpha=…' → Target; alpha in degrees or 'free'."""
    from pneuvib.optimisation.design_problem import Target

    return Target(**parse_ellipse_option(text, "--target", machine, free_alpha=True))


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.optimisation.design_problem import DesignProblem

    machine = machine_with_feed(args) if args.problem == "screen" else machine_from_options(args)
    check_problem_options(args)
    check_layout(machine)
    bounds = parse_bounds(args.bounds or "30%")
    objective = (args.objective or "xa") if args.problem == "paper" else "xa"  # the paper's, and what the report's plot shows
    target = parse_target(args.target, machine) if args.problem == "target" else None
    goal = conveying_goal(args) if args.problem == "convey" else screen_goal(args) if args.problem == "screen" else None
    keys, limits = design_variables(args)
    inclination = parse_range(args.inclination, "--inclination", "LO:HI [deg] with 0 <= LO < HI <= 90") if args.inclination else None
    if inclination is not None and not 0.0 <= inclination[0] < inclination[1] <= 90.0:
        raise InputError("--inclination", args.inclination, "LO:HI [deg] with 0 <= LO < HI <= 90")
    if args.max_condition is not None and not args.max_condition > 1.0:
        raise InputError("--max-condition", args.max_condition, "a condition number > 1")
    options = {}
    if inclination is not None:
        options["inclination_range"] = tuple(np.radians(inclination))
    if args.max_condition is not None:
        options["max_condition"] = args.max_condition
    if args.tilt is not None:
        if not abs(args.tilt) < 45.0:
            raise InputError("--tilt", args.tilt, "a working angle within ±45 [deg]")
        options["tilt"] = float(np.radians(args.tilt))
    problem = DesignProblem(
        machine, variables=keys, bounds=bounds, limits=limits, mirror=args.mirror, resonance_margin=args.resonance_margin, **options
    )
    iterations = ProgressReport(describe=_iteration_figures, every_step=True)
    if args.starts is not None and args.problem == "paper":
        raise InputError("--starts", args.starts, "no value with --problem paper: it starts from nominal")
    if args.starts is not None and args.starts < 1:
        raise InputError("--starts", args.starts, "an integer >= 1")
    starts = {} if args.starts is None else {"starts": args.starts}
    if args.problem == "paper":
        result = problem.solve_paper(objective, progress=iterations)
    elif args.problem == "target":
        result = problem.solve_target(target, progress=iterations, objective=args.objective or "fit", **starts)
    elif args.problem == "convey":
        result = problem.solve_convey(goal, progress=iterations, **starts)
    else:
        result = problem.solve_screen(goal, progress=iterations, **starts)
    feasibility = check_feasibility(machine.with_overrides(result.overrides), result.steady_state.period, strict=args.strict)
    comparison = _paper_comparison(problem) if args.problem == "paper" else {}
    grid = _verify_grid(problem, result, objective, args.verify_grid) if args.verify_grid else None
    data = {
        **result.as_dict(),
        **({"comparison": comparison} if comparison else {}),
        **({"grid": grid} if grid else {}),
        "feasibility": feasibility.as_dict(),
    }
    if goal is not None:
        from pneuvib.cli.convey_command import profile_data

        data["profile"] = profile_data(machine, result.profile, "periodic", result.wall_s)
    if args.report:
        _write_report(Path(args.report), data, problem, result, objective)
    if args.json:
        print(json.dumps(data))
    else:
        print(_summary(result, comparison, grid, machine_label(args)))
        print(feasibility_summary(feasibility))
    if args.report:
        files = "result.json, ellipse.png" + (", deck.png" if goal is not None else "")
        print(f"report written to {args.report}: {files}", file=sys.stderr if args.json else sys.stdout)
    if not result.success:
        raise ComputationError.no_convergence("design", result.iterations, status=result.status)
    if args.save_machine:
        header = _machine_header(args, result, feasibility)
        save_machine(args.save_machine, args.machine, [*args.overrides, *(f"{k}={v!r}" for k, v in result.overrides.items())], header)
        print(f"machine written to {args.save_machine}", file=sys.stderr if args.json else sys.stdout)
    return 0


def _machine_header(args: argparse.Namespace, result, feasibility) -> list[str]:
    """Where a saved optimum came from, what it is and what it meets."""
    from pneuvib import __version__

    ellipse = result.ellipse
    lines = [
        f"Written by pneuvib {__version__} optimize --problem {args.problem} on {time.strftime('%Y-%m-%d %H:%M:%S %Z')}",
        f"from {machine_label(args)}.",
        f"Design: {_design_text(result.design)}.",
        f"Its CM ellipse (world frame, z up, in the x-z plane): a = {ellipse.a * 1e3:.4f} mm, b = {ellipse.b * 1e3:.4f} mm, "
        f"alpha1 = {ellipse.alpha_deg:.2f} deg.",
    ]
    if result.problem == "target":
        lines.append(_target_verdict(result) + ".")
    elif result.problem == "screen":
        lines.extend(_screening_lines(result)[1:])
    elif result.problem == "convey":
        lines.extend(_conveying_lines(result)[1:])
    else:
        lines.append(
            f"Objective: maximise {args.objective or 'xa'} = {result.objective:.6g} m within the bounds "
            + ", ".join(f"{name} [{low:.6g}, {high:.6g}]" for name, (low, high) in result.bounds.items())
            + "."
        )
    if feasibility.ok:
        lines.append(
            "Feasibility: every item within its limit (strokes, actuator force, clearance, leg geometry, "
            "resonance, foundation loads, gas pressure)."
        )
    else:
        lines.extend(f"Feasibility: violated {check.name}: {check.message}" for check in feasibility.violations)
    return lines


def _iteration_figures(progress) -> str:
    figures = progress.figures
    design = "  ".join(f"{UNITS[n][0]}={v * UNITS[n][1]:.6g}" if n in UNITS else f"{n}={v:.6g}" for n, v in figures["design"].items())
    return f"objective {figures['objective']:13.6e}  collocation {figures['collocation']:9.2e}  {design}"


def _paper_comparison(problem) -> dict:
    """pneuvib's model at nominal and, for a machine that carries them, at the paper's Table 2 optimum."""
    from pneuvib.machine.design_parameters import DesignParameters

    machine = problem.machine
    paper = machine.paper_results
    nominal = DesignParameters.from_machine(machine)
    points = {"nominal": nominal}
    if paper is not None:
        points["paper_table2"] = nominal.replace(
            force_amplitude=paper.dv1_force_amplitude, phase_offset=paper.dv2_phase_offset, stiffness=paper.dv3_stiffness_n_per_mm * 1e3
        )
    comparison = {}
    for name, design in points.items():
        state = problem.orbit.solve(design.to_vector())
        comparison[name] = {
            "force_amplitude": design.force_amplitude,
            "phase_offset": design.phase_offset,
            "stiffness": design.stiffness,
            "ellipse": state.ellipse.as_dict(),
        }
    return comparison


def _verify_grid(problem, result, objective: str, points: int) -> dict:
    from pneuvib.optimisation.grid_search import grid_search

    progress = ProgressReport()
    if result.problem != "target":  # maximise xa or a
        score = problem.paper_score(objective)
        grid = grid_search(problem.orbit, result.bounds, points, score, progress=progress, resonance_margin=problem.resonance_margin)
        best = grid.best_objective
        beaten = result.objective < best * (1 - 1e-4)
    else:  # minimise the squared error, within the stroke limits
        score = problem.target_score(result.target)
        grid = grid_search(problem.orbit, result.bounds, points, score, progress=progress, resonance_margin=problem.resonance_margin)
        best = -grid.best_objective
        beaten = result.objective > best * (1 + 1e-4) + 1e-12
    progress.finish()
    return {
        "points": points,
        "best_design": grid.best_design,
        "best_objective": best,
        "designs": grid.designs,
        "evaluations": grid.evaluations,
        "failures": grid.failures,
        "wall_s": grid.wall_s,
        "optimum_beats_grid": not beaten,
    }


def _summary(result, comparison, grid, label) -> str:
    e = result.ellipse
    lines = [
        f"pneuvib optimize ({result.problem}): {label}",
        "coordinates: world frame, z up; the ellipse lies in the x-z plane",
        f"IPOPT: {result.status} after {result.iterations} iterations, {result.evaluations} dynamics evaluations, {result.wall_s:.2f} s",
        f"design: {_design_text(result.design)}",
        f"active bounds: {', '.join(f'{n} {b}' for n, b in result.active_bounds.items()) or 'none'}; "
        f"KKT residual {result.kkt_residual:.1e}; collocation residual {result.constraint_violation:.1e} m/s²",
        f"ellipse: xa = {e.xa * 1e3:.4f} mm, za = {e.za * 1e3:.4f} mm, a = {e.a * 1e3:.4f} mm, b = {e.b * 1e3:.4f} mm, "
        f"alpha1 = {e.alpha_deg:.2f} deg",
    ]
    if result.motion.spatial:
        amplitudes = ", ".join(f"{axis} {value * 1e3:.4f} mm" for axis, value in zip("xyz", result.motion.cm_amplitude))
        lines.append(
            f"the CM in space: amplitudes {amplitudes}; its ellipse a = {result.motion.a * 1e3:.4f} mm, b = {result.motion.b * 1e3:.4f} mm"
        )
    if result.problem == "target":
        lines.append(_target_verdict(result))
    if result.problem == "screen":
        lines.extend(_screening_lines(result))
    elif result.problem == "convey":
        lines.extend(_conveying_lines(result))
    for name, entry in comparison.items():
        c = entry["ellipse"]
        lines.append(
            f"{name:13}: F0 = {entry['force_amplitude']:.1f} N, dphi = {entry['phase_offset']:.4f} rad, "
            f"k = {entry['stiffness'] / 1e3:.1f} N/mm -> xa = {c['xa'] * 1e3:.4f} mm, a = {c['a'] * 1e3:.4f} mm"
        )
    if grid:
        best = f"squared error {grid['best_objective']:.6g}" if result.problem == "target" else f"{grid['best_objective'] * 1e3:.6f} mm"
        lines.append(
            f"grid {grid['points']}^3 ({grid['designs']} designs, {grid['wall_s']:.1f} s): best {best} "
            f"at {grid['best_design']}; the optimum is {'not beaten' if grid['optimum_beats_grid'] else 'BEATEN'}"
        )
    return "\n".join(lines)


def _design_text(design: dict) -> str:
    """The design in the units the summaries use (F0, Δφ and k by their symbols, machine values by key)."""
    parts = []
    for name, value in design.items():
        if name in UNITS:
            symbol, factor, unit = UNITS[name]
        else:
            unit, factor = MACHINE_UNITS[name.rsplit(".", 1)[-1]]
            symbol = name
        parts.append(f"{symbol} = {value * factor:.6g} {unit}")
    return ", ".join(parts)


def _target_verdict(result) -> str:
    target, errors = result.target, result.errors
    alpha = "free" if target.alpha is None else f"{np.degrees(target.alpha):.2f} deg"
    misses = [f"a {errors['a_relative'] * 100:+.3g} %", f"b {errors['b_relative'] * 100:+.3g} %"]
    if "alpha_deg" in errors:
        misses.append(f"alpha {errors['alpha_deg']:+.3g} deg")
    head = f"target a = {target.a * 1e3:.4f} mm, b = {target.b * 1e3:.4f} mm, alpha = {alpha}: "
    if result.verdict == "reached":
        return head + f"reached (errors: {', '.join(misses)})"
    if result.verdict == "unreachable":
        return (
            head + f"unreachable within the limits; the closest design (best of {result.starts} starts) misses by "
            f"{', '.join(misses)}, held by: {'; '.join(result.limiting)}"
        )
    return (
        head + f"not reached: the closest design found (best of {result.starts} starts) misses by {', '.join(misses)} "
        "and presses against no limit, a local minimum of the error; not proven unreachable"
    )


def _conveying_lines(result) -> list[str]:
    """The convey problem's verdict, in words and figures."""
    c, profile = result.conveying_summary(), result.profile
    low, high = (v * 1e3 for v in c["velocity_range"])
    normal = np.array([p.harmonics.normal_amplitude for p in profile.points]) * 1e3
    normal_phase = np.degrees(np.unwrap([p.harmonics.normal_phase for p in profile.points]))
    lines = [
        f"deck: {c['points']} points from end to end (deck coordinate s from its centre, positive toward its +x end)",
        f"conveying: target {c['target_velocity'] * 1e3:g} mm/s at every point; at the design {low:.2f} to {high:.2f} mm/s "
        f"(mean {c['mean_conveying_velocity'] * 1e3:.2f} mm/s, largest deviation {c['deviation'] * 100:.0f} %), "
        f"throw number {c['throw_range'][0]:.2f} to {c['throw_range'][1]:.2f} (window {c['throw_window'][0]:g}:{c['throw_window'][1]:g})",
        f"the deck's normal motion: {normal.min():.3f} to {normal.max():.3f} mm, its phase over {np.ptp(normal_phase):.1f} deg "
        "along the deck (the platform's rocking)",
    ]
    verdict = c["verdict"]
    if verdict == "uniform":
        lines.append("verdict: uniform: every point conveys within ±10 % of the target")
    elif verdict == "one-way":
        lines.append(
            f"verdict: one-way, not uniform: every point conveys the target's way, but not within ±10 % of it "
            f"(best of {result.starts} starts, a local search)"
        )
    else:
        lines.append(
            f"verdict: split: at the closest design found (best of {result.starts} starts, a local search) some deck "
            "point rests or conveys the other way"
        )
    if c["limiting"]:
        lines.append("held by: " + "; ".join(c["limiting"]))
    changed = c["regime_changed_at"]
    lines.append(
        "confirmed by the event-driven model on the optimum's periodic orbit; regimes "
        + (f"changed from the start at {len(changed)} point(s)" if changed else "unchanged from the start")
        + (f"; {c['averaged_points']} point(s) chaotic (averaged, no derivative)" if c["averaged_points"] else "")
    )
    return lines


def _screening_lines(result) -> list[str]:
    """The screen problem's result, in words and figures."""
    c = result.screening_summary()
    design, start = c["design"], c["start"]
    low, high = (v * 1e3 for v in c["velocity_range"])
    unit = "kg/s" if c["objective"] == "capacity" else ""
    lines = [
        f"deck: {c['points']} points from end to end, {c['placements']} placement phases each (deck coordinate s from its "
        "centre, positive toward its +x end)",
        f"screen: maximise the {c['objective']}"
        + (
            f" (the feed rate that recovers {c['target_recovery']:g} of the fines)"
            if c["objective"] == "capacity"
            else f" at {c['feed_rate']:g} kg/s"
        )
        + f": {_figure(start, c['objective'])} {unit} at the start, {_figure(design, c['objective'])} {unit} at the design "
        f"(capacity {_figure(design, 'capacity')} kg/s, efficiency {_figure(design, 'efficiency')}, holdup "
        f"{design['holdup']:.3g} kg; conveying {low:.2f} to {high:.2f} mm/s)"
        if design["crosses"]
        else f"screen: at the design the flow does not cross the deck ({design['reason']})",
        f"verdict: {c['verdict']} (best of {result.starts} starts, a local search)",
    ]
    if c["limiting"]:
        lines.append("held by: " + "; ".join(c["limiting"]))
    depth, rule = c["discharge_depth"], c["discharge_depth_rule"]
    if depth is not None and depth > rule:
        lines.append(
            f"warning: the bed at the discharge end is {depth * 1e3:.0f} mm deep at that feed rate, beyond 4 x the aperture "
            f"({rule * 1e3:.0f} mm, the sizing rule of thumb): a bed that deep screens worse than the model says "
            "(--max-discharge-depth holds it)"
        )
    lines.append(
        "confirmed by the event-driven and screening models on the optimum's periodic orbit"
        + (f"; {c['averaged_points']} point(s) chaotic (averaged, no derivative)" if c["averaged_points"] else "")
    )
    return lines


def _figure(figures: dict, name: str) -> str:
    value = figures[name]
    return "none" if value is None else f"{value:.4g}"


def _write_report(folder: Path, data: dict, problem, result, objective: str) -> None:
    from pneuvib.plotting.design_plot import plot_design

    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(folder / "result.json") as temporary:
        temporary.write_text(json.dumps(data, indent=2))
    plot_design(problem.orbit.solve(), result, folder / "ellipse.png", objective=objective, relative_bounds=problem.relative_bounds)
    if result.problem in ("convey", "screen"):
        from pneuvib.plotting.deck_plot import plot_deck_profile

        plot_deck_profile(result.profile, folder / "deck.png")
