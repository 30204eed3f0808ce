"""Designing the machine itself: bores, pivots, the pivot height and the supply as design variables.

* The derivatives in the machine values (central differences of the rebuilt
  dynamics at fixed samples, chained by CasADi through the orbit's rootfinder)
  against central differences of the whole periodic solve, machine rebuilt.
* A brute-force grid over two geometry variables does not beat the optimum.
* A saved optimum, simulated by the full-chain time simulation (Pinocchio's
  constraint dynamics with the loops closed, not the reduced chart the
  optimiser uses), gives the reported ellipse within 1 % and 0.5°; its legs
  stay inside their strokes and its actuators within the supply.
* Bad --vary and --bound input exits 2 naming the key.
"""

from __future__ import annotations

import json
import math

import casadi
import numpy as np
import pytest

from pneuvib.optimisation.design_problem import DesignProblem, Target
from pneuvib.optimisation.design_space import DesignSpace
from pneuvib.optimisation.leg_constraints import leg_layout_values
from pneuvib.optimisation.machine_residual import MachineResidual
from pneuvib.steady_state.periodic_orbit import PeriodicOrbit
from test_cli import run

GAS_SUPPORTS = {f"legs.{name}.charge_pressure": 4.0e5 for name in ("leg1", "leg3", "leg4", "leg6")}


def test_machine_value_derivatives_against_the_whole_periodic_solve(reference_machine):
    """∂(a, b, α1)/∂g through the rootfinder and the machine-values residual, against central
    differences of PeriodicOrbit(machine at g ± h).solve(), to 1e-5 of each output's scale."""
    machine = reference_machine.with_overrides(GAS_SUPPORTS)
    keys = ["legs.leg1.bore", "legs.leg2.base_x", "legs.leg4.platform_x", "geometry.pivot_height"]
    assert_machine_value_derivatives(machine, keys, tolerance=1e-5, mirror=True)


def assert_machine_value_derivatives(machine, keys, *, tolerance: float, mirror: bool = False, harmonics=None):
    """∂(a, b, α1)/∂g in the machine values ``keys``, by CasADi through the collocation's rootfinder
    on the parametric Functions, within ``tolerance`` of each output's scale of central differences
    of the whole periodic solve, the machine rebuilt at g ± h; and each value matters."""
    space = DesignSpace(machine, keys, mirror=mirror)
    orbit = PeriodicOrbit(machine, harmonics=harmonics)
    residual = MachineResidual(orbit, space)
    p = orbit.solve().parameters
    x, g = casadi.MX.sym("x", orbit.state_size), casadi.MX.sym("g", len(keys))
    collocation = casadi.Function("collocation", [x, g], [residual(x, casadi.DM(p), g)[: orbit.state_size]])
    solver = casadi.rootfinder("orbit", "newton", collocation, {"abstol": 1e-11})
    ellipse = orbit.ellipse(solver(casadi.DM(orbit.initial_guess(p)), g))
    outputs = [4, 5, 6]  # a, b, α1
    jacobian = np.array(casadi.Function("d_ellipse_d_g", [g], [casadi.jacobian(ellipse, g)])(space.nominal))[outputs]

    def solved(values):
        state = PeriodicOrbit(space.machine_at(values), harmonics=harmonics, solver_options={"abstol": 1e-11}).solve(p)
        assert state.success
        return np.array([state.ellipse.a, state.ellipse.b, state.ellipse.alpha])

    nominal = solved(space.nominal)
    scales = np.array([nominal[0], nominal[1], 1.0])
    for i, variable in enumerate(space.variables):
        step = 1e-4 * variable.scale
        up, down = space.nominal.copy(), space.nominal.copy()
        up[i] += step
        down[i] -= step
        reference = (solved(up) - solved(down)) / (2 * step)
        error = np.abs(jacobian[:, i] - reference) * variable.scale / scales
        assert np.all(error < tolerance), (variable.name, jacobian[:, i], reference)
        assert np.max(np.abs(reference) * variable.scale / scales) > 1e-3, variable.name  # each value matters


@pytest.mark.parametrize("name, keys", [("reference", ["legs.leg2.base_x", "legs.leg4.platform_x"]), ("hexapod", ["legs.leg3.base_y"])])
def test_the_condition_number_constraint_against_the_kinematics(name, keys):
    """The design problems' condition numbers (Newton's method on det(JᵀJ − λI) in SX) at an
    orbit's samples against each machine's own kinematics (the planar closed-form cubic, the
    spatial LAPACK route) to 1e-12, and their derivatives in the poses and in the machine values
    against central differences of those kinematics, the machine rebuilt at g ± h, to 1e-6 relative."""
    from pneuvib.kinematics import inverse_kinematics_of
    from pneuvib.machine import load_machine
    from pneuvib.optimisation.leg_constraints import ConditionNumbers

    machine = load_machine(name)
    space = DesignSpace(machine, keys)
    orbit = PeriodicOrbit(machine)
    poses = orbit.solve().samples  # (M, n)
    samples, n = poses.shape
    numbers = ConditionNumbers(space, samples, n)
    y, g = casadi.MX.sym("y", n * samples), casadi.MX.sym("g", len(keys))
    expression = numbers(y, g)
    function = casadi.Function("c", [y, g], [expression, casadi.jacobian(expression, y), casadi.jacobian(expression, g)])
    value, d_y, d_g = (np.array(out) for out in function(poses.ravel(), space.nominal))

    def condition(flat, values):
        return inverse_kinematics_of(space.machine_at(values)).condition(flat.reshape(samples, n))

    expected = condition(poses.ravel(), space.nominal)
    assert np.max(np.abs(value.ravel() / expected - 1.0)) < 1e-12
    scale = np.max(np.abs(expected))
    step = 1e-6
    for k in range(n * samples):
        shifted = np.zeros(n * samples)
        shifted[k] = step
        difference = (condition(poses.ravel() + shifted, space.nominal) - condition(poses.ravel() - shifted, space.nominal)) / (2 * step)
        assert np.max(np.abs(d_y[:, k] - difference)) < 1e-6 * scale, k
    for i, variable in enumerate(space.variables):
        h = 1e-6 * variable.scale
        up, down = space.nominal.copy(), space.nominal.copy()
        up[i] += h
        down[i] -= h
        difference = (condition(poses.ravel(), up) - condition(poses.ravel(), down)) / (2 * h)
        assert np.max(np.abs(d_g[:, i] - difference)) * variable.scale < 1e-6 * scale, variable.name
        assert np.max(np.abs(difference)) * variable.scale > 1e-6 * scale, variable.name  # each value matters


def test_a_grid_over_two_geometry_variables_does_not_beat_the_optimum(reference_machine):
    """The paper's objective (xa) over the pivot height and the actuators' base pivots (mirrored),
    the drive fixed: the optimum against a 7 × 7 grid over the same box, the same inclination range."""
    keys = ["geometry.pivot_height", "legs.leg2.base_x"]
    problem = DesignProblem(reference_machine, variables=keys, mirror=True)
    result = problem.solve_paper("xa")
    assert result.success
    box = result.bounds
    low, high = problem.inclination_range
    best = -math.inf
    p = problem.orbit.solve().parameters
    for height in np.linspace(*box[keys[0]], 7):
        for base in np.linspace(*box[keys[1]], 7):
            machine = problem.space.machine_at([height, base])
            inclinations, spare = leg_layout_values(machine)
            if inclinations.min() < low or inclinations.max() > high or spare.min() < 0:
                continue
            state = PeriodicOrbit(machine).solve(p)
            assert state.success
            best = max(best, state.ellipse.xa)
    assert best > 0
    assert result.objective >= best * (1 - 1e-6), (result.design, result.objective, best)


def test_a_saved_machine_design_meets_what_the_optimiser_reported(tmp_path):
    """optimize --problem target with the actuators' bores varied, the least bore that reaches the
    target, saved, then simulated by the full-chain time simulation: the ellipse within 1 % (a, b)
    and 0.5° (α1) of what was reported and of the target; every leg inside its strokes; 2 F0 ≤ p A
    for every actuator, at its limit (the least bore)."""
    saved = tmp_path / "designed.toml"
    variables = "drive.force_amplitude,drive.phase_offset,supports.stiffness,legs.leg2.bore,legs.leg5.bore"
    fitted = run(
        "optimize", "--problem", "target", "--target", "a=1.5e-3,b=0.5e-3,alpha=free", "--vary", variables, "--starts", "1", "--json"
    )
    completed = run(
        "optimize",
        "--problem",
        "target",
        "--target",
        "a=1.5e-3,b=0.5e-3,alpha=free",
        "--vary",
        variables,
        "--starts",
        "1",
        "--objective",
        "bore",
        "--json",
        "--save-machine",
        str(saved),
    )
    assert fitted.returncode == 0 and completed.returncode == 0, completed.stderr
    fit, data = json.loads(fitted.stdout), json.loads(completed.stdout)
    assert data["verdict"] == "reached" and data["objective_name"] == "bore", data["errors"]
    values = data["machine_values"]
    assert values["legs.leg2.bore"] < fit["machine_values"]["legs.leg2.bore"] * (1 - 1e-3)
    reported = data["ellipse"]
    simulated = run("simulate", "--machine", str(saved), "--method", "time", "--json")
    assert simulated.returncode == 0, simulated.stderr
    ellipse = json.loads(simulated.stdout)["ellipse"]
    for name in ("a", "b"):
        assert ellipse[name] == pytest.approx(reported[name], rel=0.01)
        assert ellipse[name] == pytest.approx(data["target"][name], rel=0.01)
    assert abs(math.remainder(ellipse["alpha_deg"] - reported["alpha_deg"], 180.0)) < 0.5
    items = data["feasibility"]["items"]
    assert items["strokes"]["status"] == "ok" and items["actuator_force"]["status"] == "ok"
    force = data["design"]["force_amplitude"]
    for leg in ("leg2", "leg5"):
        capacity = 6e5 * math.pi * values[f"legs.{leg}.bore"] ** 2 / 4
        assert 2 * force <= capacity * (1 + 1e-9)
    assert 2 * force == pytest.approx(6e5 * math.pi * min(values.values()) ** 2 / 4, rel=1e-6)


@pytest.mark.parametrize(
    "arguments, key",
    [
        (["--vary", "legs.leg2.length"], "--vary"),
        (["--vary", "legs.leg9.bore"], "--vary"),
        (["--vary", "drive.force_amplitude,legs.leg2.bore", "--bound", "legs.leg2.bore=0.05:0.08"], "legs.leg2.bore"),
        (["--vary", "drive.force_amplitude,legs.leg2.base_x", "--bound", "legs.leg2.base_x=-0.6:0"], "legs.leg2.base_x"),
        (
            [
                "--vary",
                "geometry.pivot_height,legs.leg2.base_x,legs.leg2.platform_x",
                "--bound",
                "geometry.pivot_height=0.001:0.3",
                "--bound",
                "legs.leg2.base_x=-0.3:0",
                "--bound",
                "legs.leg2.platform_x=-0.42:-0.1",
            ],
            "legs.leg2",
        ),
        (["--vary", "drive.force_amplitude", "--bound", "legs.leg2.bore=0.03:0.05"], "legs.leg2.bore"),
        (["--vary", "drive.force_amplitude", "--bound", "drive.force_amplitude=300"], "--bound"),
        (["--problem", "paper", "--objective", "bore"], "--objective"),
        (["--problem", "target", "--objective", "bore"], "objective"),
    ],
)
def test_bad_design_variables_exit_2(arguments, key):
    completed = run("optimize", *arguments)
    assert completed.returncode == 2 and key in completed.stderr and "Traceback" not in completed.stderr, completed.stderr


def test_a_support_bore_keeps_the_stiffness_within_its_springs_reach(reference_machine):
    """With the supports' bores varied beside k, the designed k is one that each support's charge
    pressure reaches at its designed bore (the gas spring charged for it exists)."""
    from pneuvib.pneumatics.gas_spring import GasSpring

    keys = ["force_amplitude", "phase_offset", "stiffness", "legs.leg1.bore", "legs.leg4.bore"]
    problem = DesignProblem(reference_machine, variables=keys)
    result = problem.solve_target(Target(2.5e-3, 0.5e-3, 0.0), starts=1)
    assert result.success
    designed = reference_machine.with_overrides(result.overrides)
    for name in ("leg1", "leg4"):
        leg = next(leg for leg in designed.legs if leg.name == name)
        spring = GasSpring.of_leg(designed, leg)  # raises when k is beyond the charges' reach
        assert spring.stiffness == pytest.approx(result.design["stiffness"], rel=1e-9)


def test_the_library_names_its_arguments_and_the_command_line_its_options(reference_machine):
    """A bad design variable, bound or mirror is named by the API's argument in Python
    (variables, limits.KEY, mirror) and by its option on the command line (--vary, --bound, --mirror)."""
    from command_line import run

    from pneuvib.exceptions import InputError
    from pneuvib.optimisation.design_problem import DesignProblem

    cases = [
        ({"variables": ["legs.leg9.bore"]}, "variables", ["--vary", "legs.leg9.bore"], "--vary"),
        (
            {"variables": ["drive.force_amplitude"], "limits": {"legs.leg2.bore": (0.03, 0.05)}},
            "limits.legs.leg2.bore",
            ["--vary", "drive.force_amplitude", "--bound", "legs.leg2.bore=0.03:0.05"],
            "--bound legs.leg2.bore",
        ),
    ]
    for options, key, argv, option in cases:
        with pytest.raises(InputError) as error:
            DesignProblem(reference_machine, **options)
        assert error.value.key == key and "--" not in str(error.value)
        completed = run("optimize", *argv)
        assert completed.returncode == 2 and completed.stderr.startswith(f"pneuvib: error: {option} = "), completed.stderr
