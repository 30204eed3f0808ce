"""A spatial machine's design problem (#16: optimisation over F0, the phases and k): IPOPT's optimum
checked by the periodic orbit solved on its own (Newton's method) at the optimum and beside it, its
active limits, and bad input."""

from __future__ import annotations

import json

import pytest

from pneuvib.exceptions import InvalidParameterError
from pneuvib.kinematics.spatial_inverse_kinematics import SpatialInverseKinematics
from pneuvib.machine import load_machine
from pneuvib.machine.design_parameters import NAMES, DesignParameters, with_design
from pneuvib.optimisation.spatial_design_problem import SpatialDesignProblem
from pneuvib.steady_state.methods import steady_state_of
from test_cli import run


@pytest.fixture(scope="module")
def problem():
    """The hexapod's problem with the resonance margin left free: the bounds and strokes alone bind."""
    return SpatialDesignProblem(load_machine("hexapod"), resonance_margin=0.0)


def orbit_at(machine, parameters):
    return steady_state_of(with_design(machine, DesignParameters.from_vector(parameters)), "periodic")


def test_the_major_semi_axis_at_its_optimum(problem):
    """Maximising a presses F0, Δφ and k on their upper bounds; the orbit solved on its own there has
    that a, and stepping any of them 1 % back into the box lowers it (the bounds hold it, as KKT says)."""
    result = problem.solve("a")
    assert result.success and set(result.active) == {f"{name}=upper" for name in result.variables}
    assert result.objective > 1.3 * result.nominal_objective
    assert result.steady_state.a == pytest.approx(result.objective, rel=1e-8)
    for name in result.variables:
        inside = result.parameters.copy()
        inside[NAMES.index(name)] *= 0.99
        assert orbit_at(problem.machine, inside).a < result.objective, name


def test_the_x_amplitude_within_the_strokes(problem):
    """Maximising xa: a leg's stroke reaches its limit at the optimum (the constraint binds), the orbit
    solved on its own there has that xa and keeps every stroke within the limits (the strokes from
    the legs' vector loops, not the chart the constraint uses)."""
    machine = problem.machine
    result = problem.solve("xa")
    assert result.success and result.strokes_active and result.objective > result.nominal_objective
    steady = result.steady_state
    assert steady.cm_amplitude[0] == pytest.approx(result.objective, rel=1e-8)
    strokes = SpatialInverseKinematics(machine).strokes(steady.period_poses())
    limits = machine.stroke_limits
    assert limits.shortest - 1e-9 <= strokes.min() and strokes.max() <= limits.longest + 1e-9
    assert max(strokes.max() - limits.longest, limits.shortest - strokes.min()) > -1e-6


def test_bad_input(problem):
    with pytest.raises(InvalidParameterError, match="objective"):
        problem.solve("b")
    with pytest.raises(InvalidParameterError, match="variables"):
        SpatialDesignProblem(problem.machine, variables=("force",))
    completed = run("optimize", "--machine", "hexapod", "--problem", "target")
    assert completed.returncode == 2 and "--problem" in completed.stderr and "Traceback" not in completed.stderr
    completed = run("optimize", "--machine", "hexapod", "--vary", "supports.damping")
    assert completed.returncode == 2 and "--vary" in completed.stderr
    completed = run("optimize", "--objective", "ya")
    assert completed.returncode == 2 and "xa, a" in completed.stderr


def test_the_cli_route():
    completed = run("optimize", "--machine", "hexapod", "--objective", "za", "--bounds", "10%", "--json")
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert data["objective_name"] == "za" and data["success"] and data["objective"] > data["nominal_objective"]
    assert data["steady_state"]["cm"]["amplitude"][2] == pytest.approx(data["objective"], rel=1e-8)
    assert set(data["feasibility"]["items"]) >= {"strokes", "foundation_loads"}


def test_the_default_resonance_margin_holds_the_hexapods_optimum_off_its_resonances(problem):
    """Left free, the paper objective's optimum lands 2.1 % from a natural frequency; with the
    default margin (10 %) it sits on the margin, by the linear model's own modes (scipy's generalised
    eigh, not the constraint's batch), and gives up some of the amplitude for it."""
    from pneuvib.linear import LinearModel

    def margin(parameters):
        modes = LinearModel(with_design(problem.machine, DesignParameters.from_vector(parameters))).modes()
        return float(min(abs(modes.drive_frequency - modes.frequencies) / modes.frequencies))

    free = problem.solve("xa")
    held = SpatialDesignProblem(problem.machine).solve("xa")
    assert free.success and held.success
    assert margin(free.parameters) < 0.05 and margin(held.parameters) == pytest.approx(0.1, abs=1e-6)
    assert held.objective < free.objective
