"""Design optimisation: the paper's problem against a DOE grid and a reduced model, and target designs."""

from __future__ import annotations

import json
import math

import numpy as np

import pytest

from pneuvib.cli.main import main
from pneuvib.linear import LinearModel
from pneuvib.machine import load_machine
from pneuvib.machine.design_parameters import DesignParameters, with_design
from pneuvib.optimisation import DesignProblem, Target
from pneuvib.ellipse import Ellipse
from pneuvib.steady_state import simulate_machine
from reduced_platform_model import ReducedPlatformModel
from test_cli import run

MASSLESS = ["--set", "leg_masses.cylinder=1e-6", "--set", "leg_masses.piston=1e-6"]


def test_paper_problem_optimum_against_grid_and_reduced_model(capsys):
    """One run: the optimum with a 9 x 9 x 9 DOE grid over the same box, on massless legs."""
    assert main(["optimize", "--json", "--verify-grid", "9", *MASSLESS]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["success"] and result["kkt_residual"] < 1e-6
    grid = result["grid"]
    assert grid["failures"] == 0 and grid["designs"] == 729
    assert grid["best_objective"] <= result["objective"] * (1 + 1e-4)
    design = result["design"]
    assert set(design) == {"force_amplitude", "phase_offset", "stiffness"}
    for name, bound in result["active_bounds"].items():
        assert design[name] == pytest.approx(result["bounds"][name][0 if bound == "lower" else 1])
    machine = load_machine(
        overrides=[
            "leg_masses.cylinder=1e-6",
            "leg_masses.piston=1e-6",
            f"drive.force_amplitude={design['force_amplitude']!r}",
            f"drive.phase_offset={design['phase_offset']!r}",
            f"supports.stiffness={design['stiffness']!r}",
        ]
    )
    expected = Ellipse.from_harmonics(*ReducedPlatformModel(machine).steady_harmonics())
    for key in ("xa", "za", "a", "b"):
        assert result["ellipse"][key] == pytest.approx(getattr(expected, key), rel=5e-3), key
    assert set(result["comparison"]) == {"nominal", "paper_table2"}


def test_an_interior_optimum_is_not_beaten_by_a_grid(reference_machine):
    """The major axis over k alone within ±90 % peaks inside the box, so no grid reaches it
    through a corner: a 41-point DOE over the box must not beat it, and its best point brackets it
    (the resonance margin left free: the peak is a resonance's)."""
    from pneuvib.optimisation import grid_search

    problem = DesignProblem(reference_machine, variables=("stiffness",), bounds=0.9, resonance_margin=0.0)
    result = problem.solve_paper("a")
    low, high = result.bounds["stiffness"]
    optimum = result.design["stiffness"]
    assert result.success and result.active_bounds == {} and 1.5 * low < optimum < high / 1.5
    grid = grid_search(problem.orbit, result.bounds, 41, "a")
    assert grid.failures == 0 and grid.best_objective <= result.objective * (1 + 1e-9)
    spacing = (high - low) / 40
    assert abs(grid.best_design["stiffness"] - optimum) <= spacing


@pytest.fixture(scope="module")
def problem(reference_machine):
    return DesignProblem(reference_machine)


def test_major_axis_objective(problem):
    result = problem.solve_paper("a")
    assert result.success
    nominal = problem.orbit.solve()
    assert result.ellipse.a > nominal.ellipse.a
    assert result.objective == pytest.approx(result.ellipse.a, rel=1e-9)


def test_reachable_target_is_met_and_the_time_simulation_agrees(problem, reference_machine):
    target = Target(a=0.6e-3, b=0.3e-3, alpha=None)
    result = problem.solve_target(target)
    assert result.success and result.reachable
    assert result.ellipse.a == pytest.approx(0.6e-3, rel=1e-6)
    assert result.design["force_amplitude"] <= problem.physical_limits()["force_amplitude"][1]
    limits = reference_machine.stroke_limits
    assert limits.shortest <= result.steady_state.strokes.min() and result.steady_state.strokes.max() <= limits.longest
    machine = reference_machine.with_overrides(
        {f"drive.{k}" if k != "stiffness" else "supports.stiffness": v for k, v in result.design.items()}
    )
    simulated = simulate_machine(machine).ellipse
    assert simulated.a == pytest.approx(0.6e-3, rel=1e-3) and simulated.b == pytest.approx(0.3e-3, rel=1e-3)


def test_unreachable_target_returns_the_closest_design(problem, capsys):
    """Section 5's target (the CLI's default) is out of reach; the problem is multimodal in the
    phase, and a brute-force 7 x 7 x 7 DOE over the limits finds no design closer to it."""
    assert main(["optimize", "--problem", "target", "--json", "--verify-grid", "7"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["reachable"] is False and result["verdict"] == "unreachable" and result["proven"] is False
    assert max(abs(v) for v in result["residuals"].values()) > 1e-2
    assert result["design"]["force_amplitude"] == pytest.approx(problem.physical_limits()["force_amplitude"][1], rel=1e-6)
    assert any(limit.startswith("force_amplitude ≤") and "supply" in limit for limit in result["limiting"])
    assert result["grid"]["optimum_beats_grid"] and result["objective"] <= result["grid"]["best_objective"]


def test_a_missed_target_with_no_limit_active_is_not_called_unreachable(problem):
    """a = 0.6 mm, b = 0.3 mm at 10°: with the resonance margin left free the closest design presses
    against no limit; at the default margin it sits on the margin (10 % from a mode by the linear
    model's own eigenproblem), which the verdict names, and is farther from the target."""
    target = Target(a=0.6e-3, b=0.3e-3, alpha=math.radians(10.0))
    result = DesignProblem(problem.machine, resonance_margin=0.0).solve_target(target)
    assert not result.reachable and result.active_bounds == {} and result.limiting == ()
    assert result.verdict == "not reached" and result.proven is False and result.starts == 4
    assert result.errors["alpha_deg"] == pytest.approx(result.ellipse.alpha_deg - 10.0, abs=1e-9)  # degrees, not radians
    held = problem.solve_target(target)
    modes = LinearModel(with_design(problem.machine, DesignParameters.from_vector(held.steady_state.parameters))).modes()
    assert min(abs(modes.drive_frequency - modes.frequencies) / modes.frequencies) == pytest.approx(0.1, abs=1e-6)
    assert held.verdict == "unreachable" and held.limiting == (held.limiting[0],) and "resonance margin" in held.limiting[0]
    assert held.objective > result.objective


def test_the_angle_error_is_printed_in_degrees(capsys):
    assert main(["optimize", "--problem", "target", "--target", "a=0.6e-3,b=0.3e-3,alpha=10", "--resonance-margin", "0"]) == 0
    line = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("target"))
    assert "not reached" in line and "not proven unreachable" in line and "unreachable within" not in line
    error = float(line.split("alpha ")[-1].split(" deg")[0])
    assert abs(error) > 1.0  # about -3.4 deg; as radians it would read -0.059


def test_bounds_mean_the_same_in_the_cli_and_the_api(capsys):
    assert main(["optimize", "--json", "--bounds", "0.3"]) == 0
    fraction = json.loads(capsys.readouterr().out)["bounds"]
    assert main(["optimize", "--json", "--bounds", "30%"]) == 0
    assert json.loads(capsys.readouterr().out)["bounds"] == fraction
    assert fraction["stiffness"] == pytest.approx([0.7e5, 1.3e5])


def test_the_report_draws_the_target_and_says_where_it_is(tmp_path):
    folder = tmp_path / "new" / "report"
    completed = run("optimize", "--problem", "target", "--target", "a=0.6e-3,b=0.3e-3,alpha=free", "--report", str(folder))
    assert completed.returncode == 0, completed.stderr
    assert f"report written to {folder}" in completed.stdout
    assert json.loads((folder / "result.json").read_text())["verdict"] == "reached"
    assert (folder / "ellipse.png").stat().st_size > 10_000


def test_the_report_figures_have_titles_and_name_what_was_optimised(problem):
    from pneuvib.plotting.design_plot import design_figure

    nominal = problem.orbit.solve()
    target = design_figure(nominal, problem.solve_target(Target(a=0.6e-3, b=0.3e-3, alpha=None))).axes[0]
    assert target.get_title() == "Target problem: reached"
    assert any(text.get_text().startswith("target: a = 0.600 mm") for text in target.get_legend().get_texts())
    paper = design_figure(nominal, problem.solve_paper("xa"), objective="xa").axes[0]
    assert "maximise xa" in paper.get_title()
    assert all(text.get_text().split(": ")[1].startswith("xa = ") for text in paper.get_legend().get_texts())


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--bounds", "130%"], "--bounds"),
        (["--bounds", "abc"], "--bounds"),
        (["--problem", "target", "--target", "a=-1"], "target.a"),
        (["--problem", "target", "--target", "a=0.001,b=0.002"], "target.b"),
        (["--problem", "target", "--target", "q=1"], "--target"),
        (["--bounds", "30"], "--bounds"),  # neither 30 % nor a fraction: an error, not ±0.3 %
        (["--problem", "target", "--objective", "a"], "--objective"),
        (["--problem", "target", "--bounds", "20%"], "--bounds"),
        (["--target", "a=1e-3"], "--target"),
    ],
)
def test_bad_input_exits_2(argv, fragment):
    completed = run("optimize", *argv)
    assert completed.returncode == 2, completed.stderr
    assert fragment in completed.stderr and "Traceback" not in completed.stderr


def test_a_saved_optimum_gives_its_ellipse_in_the_time_simulation(tmp_path, capsys):
    """optimize --save-machine: the time simulation of the full chain (an independent route from the
    collocated orbit the optimiser solved) of the saved file gives the reported ellipse within 1 % and
    0.5°; the other commands accept the file, and its URDF loads with its closures."""
    import pinocchio as pin
    from lxml import etree

    from pneuvib.model import MachineModel
    from pneuvib.urdf import find_ball_constraints

    saved = tmp_path / "optimum.toml"
    argv = ["optimize", "--problem", "target", "--target", "a=0.6e-3,b=0.3e-3,alpha=free", "--json", "--save-machine", str(saved)]
    assert main(argv) == 0
    captured = capsys.readouterr()
    reported = json.loads(captured.out)
    assert reported["verdict"] == "reached" and f"machine written to {saved}" in captured.err
    header = [line for line in saved.read_text().splitlines() if line.startswith("#")]
    assert "optimize --problem target" in header[0] and any("reached" in line for line in header)
    machine = load_machine(saved)
    assert machine.drive.force_amplitude == reported["design"]["force_amplitude"]
    assert machine.supports.stiffness == reported["design"]["stiffness"]
    assert main(["simulate", "--machine", str(saved), "--method", "time", "--json"]) == 0
    simulated = json.loads(capsys.readouterr().out)["ellipse"]
    for axis in ("a", "b"):
        assert simulated[axis] == pytest.approx(reported["ellipse"][axis], rel=0.01)
        assert simulated[axis] == pytest.approx(getattr(Target(a=0.6e-3, b=0.3e-3, alpha=None), axis), rel=0.01)
    assert simulated["alpha_deg"] == pytest.approx(reported["ellipse"]["alpha_deg"], abs=0.5)
    for command in (
        ["modes", "--json"],
        ["pneumatics", "--json"],
        ["kinematics", "--json"],
        ["convey", "--json", "--points", "3"],
        ["urdf", "--out", str(tmp_path / "optimum.urdf")],
    ):
        assert main([command[0], "--machine", str(saved), *command[1:]]) == 0, command
    capsys.readouterr()
    urdf = str(tmp_path / "optimum.urdf")
    assert pin.buildModelFromUrdf(urdf).nq == MachineModel(machine).model.nq
    assert len(find_ball_constraints(etree.parse(urdf).getroot())) == len(machine.legs)


def test_a_failed_save_exits_2_and_writes_nothing(tmp_path):
    completed = run(
        "optimize", "--problem", "target", "--target", "a=0.6e-3,b=0.3e-3,alpha=free", "--save-machine", str(tmp_path / "absent" / "m.toml")
    )
    assert completed.returncode == 2 and "absent" in completed.stderr and "Traceback" not in completed.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_resonance_margin_holds_the_optimum_off_the_resonance(reference_machine):
    """The same problem with the default margin: the optimum sits on it (the feasibility report's
    resonance item, by scipy's generalised eigenproblem of the linear model, at 0.1 to 1e-6), no
    grid design that keeps the margin beats it, and the peak it gave up is higher (by 0.87 %: the
    supports' heavy damping flattens the resonance)."""
    from pneuvib.feasibility.feasibility_report import feasibility_report
    from pneuvib.optimisation import grid_search

    problem = DesignProblem(reference_machine, variables=("stiffness",), bounds=0.9)
    result = problem.solve_paper("a")
    assert result.success
    machine = reference_machine.with_overrides({"supports.stiffness": result.design["stiffness"]})
    resonance = feasibility_report(machine, result.steady_state.period).check("resonance")
    assert resonance.value == pytest.approx(0.1, abs=1e-6)
    grid = grid_search(problem.orbit, result.bounds, 41, "a", resonance_margin=0.1)
    assert grid.best_objective <= result.objective * (1 + 1e-9) and np.isnan(grid.values).any()
    free = DesignProblem(reference_machine, variables=("stiffness",), bounds=0.9, resonance_margin=0.0).solve_paper("a")
    assert free.objective > result.objective * 1.001


@pytest.mark.parametrize(
    "name, keys, overrides",
    [
        ("reference", ["legs.leg2.bore", "legs.leg2.base_x", "geometry.pivot_height"], {}),
        ("reference", ["legs.leg1.charge_pressure"], {f"legs.{n}.charge_pressure": 4.0e5 for n in ("leg1", "leg3", "leg4", "leg6")}),
        ("hexapod", ["legs.leg3.base_y", "legs.leg1.bore"], {}),
    ],
)
def test_the_resonance_margins_exact_derivatives_against_central_differences(name, keys, overrides):
    """∂g_i/∂p and ∂g_i/∂(machine values) by the mode-shape formula on the rest linearisation's AD,
    against central differences of the whole linear solve (a LinearBatch at p ± h, the machine
    rebuilt at g ± h), within 1e-7 of the margins' size (measured 6e-10 and 4e-10 planar, 9e-9
    and 3e-9 on the hexapod)."""
    from pneuvib.machine.design_parameters import nominal_vector
    from pneuvib.optimisation.design_space import DesignSpace
    from pneuvib.optimisation.machine_residual import MachineValues
    from pneuvib.optimisation.resonance_margin import ResonanceMargins
    from pneuvib.steady_state.periodic_orbit import PeriodicOrbit

    machine = load_machine(name).with_overrides(overrides)
    orbit = PeriodicOrbit(machine)
    space = DesignSpace(machine, keys)
    margins = ResonanceMargins(orbit.dynamics, 0.1, MachineValues(orbit, space))
    p, g = nominal_vector(machine), space.nominal
    value, (d_p, d_g) = margins._evaluate(p, g)
    size = np.max(np.abs(value))
    for j in range(5):
        h = 1e-6 * (abs(p[j]) or 1.0)
        up, down = p.copy(), p.copy()
        up[j] += h
        down[j] -= h
        difference = (margins.margins(up, g)[0] - margins.margins(down, g)[0]) / (2 * h)
        assert np.max(np.abs(d_p[:, j] - difference)) * (abs(p[j]) or 1.0) < 1e-7 * size, j
    for j, variable in enumerate(space.variables):
        h = 1e-6 * variable.scale
        up, down = g.copy(), g.copy()
        up[j] += h
        down[j] -= h
        difference = (margins.margins(p, up)[0] - margins.margins(p, down)[0]) / (2 * h)
        assert np.max(np.abs(d_g[:, j] - difference)) * variable.scale < 1e-7 * size, variable.name
        assert np.max(np.abs(difference)) * variable.scale > 1e-5 * size, variable.name  # each value matters
