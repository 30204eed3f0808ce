"""``pneuvib optimize``: gradient-based design of F0, Δφ and k on the periodic steady state."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from pneuvib.atomic_file import atomic_path
from pneuvib.cli.ellipse_option import parse_ellipse_option
from pneuvib.cli.machine_options import add_machine_options, machine_from_options, machine_label
from pneuvib.cli.feasibility_output import add_strict_option, check_feasibility
from pneuvib.cli.progress_report import ProgressReport
from pneuvib.cli.simulate_command import feasibility_summary
from pneuvib.exceptions import InvalidParameterError, OptimisationError
from pneuvib.machine.machine_file import save_machine
from pneuvib.machine.parameters import Machine

UNITS = {"force_amplitude": ("F0", 1.0, "N"), "phase_offset": ("dphi", 1.0, "rad"), "stiffness": ("k", 1e-3, "N/mm")}


def add_parser(subparsers) -> None:
    """Register the command."""
    parser = subparsers.add_parser(
        "optimize",
        help="optimise force amplitude, phase and stiffness on the periodic steady state (CasADi + IPOPT)",
        description="Solve the periodic orbit and the design together as one CasADi NLP with IPOPT. "
        "'paper': maximise the CM's x-amplitude (or the major semi-axis) within a box around "
        "nominal, as the paper's ADAMS study; 'target': match a wanted ellipse within the stroke, "
        "supply and pressure limits; 'convey': convey material at a target velocity, one way and as uniform as "
        "possible along the whole deck (the event-driven particle model at each deck point, with exact "
        "derivatives), with every point's throw number in a window, within the target problem's limits. "
        "World frame z up; the ellipse lies in the x-z plane; deck coordinates from the deck's centre, "
        "positive toward its +x end.",
    )
    add_machine_options(parser)
    parser.add_argument("--problem", choices=("paper", "target", "convey"), default="paper")
    parser.add_argument("--objective", choices=("xa", "a"), help="paper problem only: maximise xa or a (default xa)")
    parser.add_argument("--target", metavar="a=…,b=…,alpha=…", help="target problem only: semi-axes [m] and inclination [deg] or "
                        "alpha=free (default: the paper's section 5, a = 2.5 mm, b = 0.5 mm, alpha = 0); the Python API's "
                        "Target takes radians")
    parser.add_argument("--bounds", metavar="30%|0.3", help="paper problem only: box half-width around nominal, as a percentage "
                        "with %% (30%%) or as a fraction in (0, 1) (0.3): both mean ±30 %%, as bounds=0.3 in the API (default 30%%)")
    parser.add_argument("--target-velocity", type=float, metavar="V", help="convey problem only: the conveying velocity wanted "
                        f"at every deck point [m/s], positive toward the deck's +x end (default {DEFAULT_TARGET_VELOCITY} m/s)")
    parser.add_argument("--throw-window", metavar="LO:HI", help="convey problem only: the range every deck point's throw "
                        "number keeps (default 1.2:3.0: hopping everywhere, and periodic, below the chaos near 3.3)")
    parser.add_argument("--points", type=int, metavar="N", help="convey problem only: deck points from end to end (default 21)")
    parser.add_argument("--verify-grid", type=int, metavar="N", help="paper problem: also evaluate an N x N x N grid over the box")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_strict_option(parser)
    parser.add_argument("--report", metavar="DIR", help="write result.json and ellipse.png (the optimum beside nominal, and the "
                        "target), and for --problem convey deck.png (the deck profile at the optimum), into DIR, created with its parents if missing")
    parser.add_argument("--save-machine", metavar="FILE.toml", help="write the optimum as a machine file (the machine with "
                        "--set and the design applied, a header saying where it came from and what it meets), which every "
                        "command's --machine accepts; only when the solve succeeded")
    parser.set_defaults(run=run)


DEFAULT_TARGET_VELOCITY = 0.05  # [m/s]
BOUNDS_ALLOWED = "a percentage with % in (0%, 100%), e.g. 30%, or a fraction in (0, 1), e.g. 0.3 (both ±30 %)"


def parse_bounds(text: str) -> float:
    """'30%' → 0.3 and '0.3' → 0.3, the API's relative half-width; a bare number outside (0, 1) is an error."""
    percentage = text.strip().endswith("%")
    try:
        value = float(text.strip().rstrip("%"))
    except ValueError:
        raise InvalidParameterError("--bounds", text, BOUNDS_ALLOWED) from None
    value = value / 100.0 if percentage else value
    if not 0.0 < value < 1.0:
        raise InvalidParameterError("--bounds", text, BOUNDS_ALLOWED)
    return value


def check_problem_options(args: argparse.Namespace) -> None:
    """Options that belong to the other problem are errors, not silently ignored."""
    belongs = {"paper": ("--objective", "--bounds"), "target": ("--target",), "convey": ("--target-velocity", "--throw-window", "--points")}
    for problem, options in belongs.items():
        for option in options:
            value = getattr(args, option.lstrip("-").replace("-", "_"))
            if value is not None and args.problem != problem:
                raise InvalidParameterError(option, value, f"no value with --problem {args.problem}: it sets up --problem {problem}")
    if args.problem == "convey" and args.verify_grid is not None:
        raise InvalidParameterError("--verify-grid", args.verify_grid, "no value with --problem convey: it checks the paper and target problems")


def parse_throw_window(text: str) -> tuple[float, float]:
    """'1.2:3.0' → (1.2, 3.0)."""
    parts = text.split(":")
    try:
        low, high = (float(part) for part in parts)
    except ValueError:
        raise InvalidParameterError("--throw-window", text, "LO:HI with 0 <= LO < HI, e.g. 1.2:3.0") from None
    if not 0.0 <= low < high:
        raise InvalidParameterError("--throw-window", text, "LO:HI with 0 <= LO < HI, e.g. 1.2:3.0")
    return low, high


def conveying_goal(args: argparse.Namespace):
    """The convey problem's goal from the options."""
    from pneuvib.optimisation.conveying_goal import DEFAULT_THROW_WINDOW, ConveyingGoal

    velocity = DEFAULT_TARGET_VELOCITY if args.target_velocity is None else args.target_velocity
    if not (np.isfinite(velocity) and velocity != 0.0):
        raise InvalidParameterError("--target-velocity", velocity, "a finite, nonzero velocity [m/s], its sign the direction along the deck")
    window = DEFAULT_THROW_WINDOW if args.throw_window is None else parse_throw_window(args.throw_window)
    points = 21 if args.points is None else args.points
    if points < 2:
        raise InvalidParameterError("--points", points, "an integer >= 2")
    return ConveyingGoal(velocity, window, points)


def parse_target(text: str, machine: Machine):
    """'a=…,b=…,alpha=…' → Target; alpha in degrees or 'free'."""
    from pneuvib.optimisation.design_problem import Target

    return Target(**parse_ellipse_option(text, "--target", machine, free_alpha=True))


def run(args: argparse.Namespace) -> int:
    """Run the command; returns the exit code."""
    from pneuvib.optimisation.design_problem import DesignProblem

    check_problem_options(args)
    machine = machine_from_options(args)
    bounds = parse_bounds(args.bounds or "30%")
    objective = args.objective or "xa"
    target = parse_target(args.target, machine) if args.problem == "target" else None
    goal = conveying_goal(args) if args.problem == "convey" else None
    problem = DesignProblem(machine, bounds=bounds)
    iterations = ProgressReport(describe=_iteration_figures, every_step=True)
    if args.problem == "paper":
        result = problem.solve_paper(objective, progress=iterations)
    elif args.problem == "target":
        result = problem.solve_target(target, progress=iterations)
    else:
        result = problem.solve_convey(goal, progress=iterations)
    from pneuvib.ellipse.platform_period import PlatformPeriod
    from pneuvib.machine.design_parameters import DesignParameters, with_design

    state = result.steady_state
    omega = state.parameters[4]
    optimum_period = PlatformPeriod(np.arange(len(state.samples)) * 2 * np.pi / (len(state.samples) * omega), state.samples, float(omega))
    feasibility = check_feasibility(with_design(machine, DesignParameters.from_vector(state.parameters)), optimum_period, strict=args.strict)
    comparison = _paper_comparison(problem) if args.problem == "paper" else {}
    grid = _verify_grid(problem, result, objective, args.verify_grid) if args.verify_grid else None
    data = {**result.as_dict(), **({"comparison": comparison} if comparison else {}), **({"grid": grid} if grid else {}),
            "feasibility": feasibility.as_dict()}
    if args.problem == "paper":
        data["objective_name"] = objective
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
        raise OptimisationError(result.status, result.iterations)
    if args.save_machine:
        header = _machine_header(args, result, feasibility)
        save_machine(args.save_machine, args.machine, [*args.overrides, *_design_overrides(state.parameters)], header)
        print(f"machine written to {args.save_machine}", file=sys.stderr if args.json else sys.stdout)
    return 0


def _design_overrides(parameters) -> list[str]:
    """The design p as ``KEY=VALUE`` overrides, to 17 significant digits (exact for a float)."""
    from pneuvib.machine.design_parameters import DesignParameters

    return [f"{key}={value!r}" for key, value in DesignParameters.from_vector(parameters).to_overrides().items()]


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
    if result.target is not None:
        lines.append(_target_verdict(result) + ".")
    elif result.goal is not None:
        lines.extend(_conveying_lines(result)[1:])
    else:
        lines.append(f"Objective: maximise {args.objective or 'xa'} = {result.objective:.6g} m within the bounds "
                     + ", ".join(f"{name} [{low:.6g}, {high:.6g}]" for name, (low, high) in result.bounds.items()) + ".")
    if feasibility.ok:
        lines.append("Feasibility: every item within its limit (strokes, actuator force, clearance, leg geometry, "
                     "resonance, foundation loads, gas pressure).")
    else:
        lines.extend(f"Feasibility: violated {check.name}: {check.message}" for check in feasibility.violations)
    return lines


def _iteration_figures(progress) -> str:
    figures = progress.figures
    design = "  ".join(f"{UNITS[n][0]}={v * UNITS[n][1]:.6g}" for n, v in figures["design"].items() if n in UNITS)
    return f"objective {figures['objective']:13.6e}  collocation {figures['collocation']:9.2e}  {design}"


def _paper_comparison(problem) -> dict:
    """pneuvib's model at nominal and at the paper's Table 2 optimum."""
    from pneuvib.machine.design_parameters import DesignParameters

    machine = problem.machine
    paper = machine.paper_results
    nominal = DesignParameters.from_machine(machine)
    points = {
        "nominal": nominal,
        "paper_table2": nominal.replace(force_amplitude=paper.dv1_force_amplitude, phase_offset=paper.dv2_phase_offset,
                                        stiffness=paper.dv3_stiffness_n_per_mm * 1e3),
    }
    comparison = {}
    for name, design in points.items():
        state = problem.orbit.solve(design.to_vector())
        comparison[name] = {"force_amplitude": design.force_amplitude, "phase_offset": design.phase_offset,
                            "stiffness": design.stiffness, "ellipse": state.ellipse.as_dict()}
    return comparison


def _verify_grid(problem, result, objective: str, points: int) -> dict:
    from pneuvib.optimisation.grid_search import grid_search

    progress = ProgressReport()
    if result.target is None:  # maximise xa or a
        grid = grid_search(problem.orbit, result.bounds, points, objective, progress=progress)
        best = grid.best_objective
        beaten = result.objective < best * (1 - 1e-4)
    else:  # minimise the squared error, within the stroke limits
        grid = grid_search(problem.orbit, result.bounds, points, problem.target_score(result.target), progress=progress)
        best = -grid.best_objective
        beaten = result.objective > best * (1 + 1e-4) + 1e-12
    progress.finish()
    return {"points": points, "best_design": grid.best_design, "best_objective": best,
            "designs": grid.designs, "evaluations": grid.evaluations, "failures": grid.failures, "wall_s": grid.wall_s,
            "optimum_beats_grid": not beaten}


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
    if result.target is not None:
        lines.append(_target_verdict(result))
    if result.goal is not None:
        lines.extend(_conveying_lines(result))
    for name, entry in comparison.items():
        c = entry["ellipse"]
        lines.append(f"{name:13}: F0 = {entry['force_amplitude']:.1f} N, dphi = {entry['phase_offset']:.4f} rad, "
                     f"k = {entry['stiffness'] / 1e3:.1f} N/mm -> xa = {c['xa'] * 1e3:.4f} mm, a = {c['a'] * 1e3:.4f} mm")
    if grid:
        best = f"squared error {grid['best_objective']:.6g}" if result.target is not None else f"{grid['best_objective'] * 1e3:.6f} mm"
        lines.append(f"grid {grid['points']}^3 ({grid['designs']} designs, {grid['wall_s']:.1f} s): best {best} "
                     f"at {grid['best_design']}; the optimum is {'not beaten' if grid['optimum_beats_grid'] else 'BEATEN'}")
    return "\n".join(lines)


def _design_text(design: dict) -> str:
    """F0, Δφ and k in the units the summaries use."""
    return ", ".join(f"{UNITS[n][0]} = {v * UNITS[n][1]:.6g} {UNITS[n][2]}" for n, v in design.items() if n in UNITS)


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
        return (head + f"unreachable within the limits; the closest design (best of {result.starts} starts) misses by "
                f"{', '.join(misses)}, held by: {'; '.join(result.limiting)}")
    return (head + f"not reached: the closest design found (best of {result.starts} starts) misses by {', '.join(misses)} "
            "and presses against no limit, a local minimum of the error; not proven unreachable")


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
        lines.append(f"verdict: one-way, not uniform: every point conveys the target's way, but not within ±10 % of it "
                     f"(best of {result.starts} starts, a local search)")
    else:
        lines.append(f"verdict: split: at the closest design found (best of {result.starts} starts, a local search) some deck "
                     "point rests or conveys the other way")
    if c["limiting"]:
        lines.append("held by: " + "; ".join(c["limiting"]))
    changed = c["regime_changed_at"]
    lines.append("confirmed by the event-driven model on the optimum's periodic orbit; regimes "
                 + (f"changed from the start at {len(changed)} point(s)" if changed else "unchanged from the start")
                 + (f"; {c['averaged_points']} point(s) chaotic (averaged, no derivative)" if c["averaged_points"] else ""))
    return lines


def _write_report(folder: Path, data: dict, problem, result, objective: str) -> None:
    from pneuvib.plotting.design_plot import plot_design

    folder.mkdir(parents=True, exist_ok=True)
    with atomic_path(folder / "result.json") as temporary:
        temporary.write_text(json.dumps(data, indent=2))
    plot_design(problem.orbit.solve(), result, folder / "ellipse.png", objective=objective, relative_bounds=problem.relative_bounds)
    if result.profile is not None:
        from pneuvib.plotting.deck_plot import plot_deck_profile

        plot_deck_profile(result.profile, folder / "deck.png")
