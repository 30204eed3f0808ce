"""The design problems on a spatial machine (the one DesignProblem, #25): IPOPT's optimum checked by
the periodic orbit solved on its own (Newton's method) at the optimum and beside it, by the legs'
vector loops, by the supply's closed form and by the reduced time simulation; its active limits,
and bad input."""

from __future__ import annotations

import json
import math

import pytest

from pneuvib.exceptions import InputError
from pneuvib.kinematics.spatial_inverse_kinematics import SpatialInverseKinematics
from pneuvib.machine import load_machine
from pneuvib.machine.design_parameters import NAMES, DesignParameters, with_design
from pneuvib.optimisation.design_problem import DesignProblem, Target
from pneuvib.steady_state.methods import steady_state_of
from test_cli import run


@pytest.fixture(scope="module")
def problem():
    """The hexapod's problem with the resonance margin left free: the bounds and strokes alone bind."""
    return DesignProblem(load_machine("hexapod"), resonance_margin=0.0)


def orbit_at(machine, parameters):
    return steady_state_of(with_design(machine, DesignParameters.from_vector(parameters)), "periodic")


def test_the_major_semi_axis_at_its_optimum(problem):
    """Maximising a (the CM's ellipse in space) presses F0, Δφ and k on their upper bounds; the orbit
    solved on its own there has that a, and stepping any of them 1 % back into the box lowers it
    (the bounds hold it, as KKT says)."""
    result = problem.solve_paper("a")
    assert result.success and result.active_bounds == {name: "upper" for name in problem.variables}
    assert result.objective > 1.3 * result.nominal_objective
    parameters = result.steady_state.parameters
    assert orbit_at(problem.machine, parameters).a == pytest.approx(result.objective, rel=1e-8)
    for name in problem.variables:
        inside = parameters.copy()
        inside[NAMES.index(name)] *= 0.99
        assert orbit_at(problem.machine, inside).a < result.objective, name


def test_the_x_amplitude_within_the_strokes(problem):
    """Maximising xa: a leg's stroke reaches its limit at the optimum (the constraint binds), the orbit
    solved on its own there has that xa and keeps every stroke within the limits (the strokes from
    the legs' vector loops, not the chart the constraint uses)."""
    machine = problem.machine
    result = problem.solve_paper("xa")
    assert result.success and result.objective > result.nominal_objective
    steady = orbit_at(machine, result.steady_state.parameters)
    assert steady.cm_amplitude[0] == pytest.approx(result.objective, rel=1e-8)
    strokes = SpatialInverseKinematics(machine).strokes(steady.period_poses())
    limits = machine.stroke_limits
    assert limits.shortest - 1e-9 <= strokes.min() and strokes.max() <= limits.longest + 1e-9
    assert max(strokes.max() - limits.longest, limits.shortest - strokes.min()) > -1e-6


def test_a_target_the_supply_holds_back(problem):
    """A target ellipse (the CM's, projected on the x–z plane) beyond the supply: the closest design
    sits on F0's bound, p_supply π D² / 8 of the Ø40 mm actuators at 6 bar gauge (written here), the
    verdict names it, and the orbit solved on its own there has the result's ellipse."""
    machine = problem.machine
    result = problem.solve_target(Target(a=1.5e-3, b=0.4e-3, alpha=math.radians(30.0)), starts=1)
    assert result.success and result.verdict == "unreachable"
    assert result.design["force_amplitude"] == pytest.approx(6e5 * math.pi * 0.04**2 / 8.0, rel=1e-9)
    assert "force_amplitude" in result.limiting[0] and "supply" in result.limiting[0]
    steady = orbit_at(machine, result.steady_state.parameters)
    for key in ("xa", "za", "a", "b", "alpha"):
        assert getattr(steady.ellipse, key) == pytest.approx(getattr(result.ellipse, key), rel=1e-8), key


def test_a_held_tilt_by_the_time_simulation(problem):
    """Holding the mean tilt at 0.5° (about −y, lifting the +x end): the reduced time simulation of
    the optimum's machine (another integrator, from rest) settles at that tilt."""
    held = DesignProblem(problem.machine, tilt=math.radians(0.5), resonance_margin=0.0)
    result = held.solve_paper("xa")
    assert result.success and math.degrees(result.motion.mean_tilt) == pytest.approx(0.5, abs=1e-12)
    steady = steady_state_of(with_design(problem.machine, DesignParameters.from_vector(result.steady_state.parameters)), "time")
    assert math.degrees(steady.mean_tilt) == pytest.approx(0.5, abs=1e-5)


def test_bad_input(problem):
    with pytest.raises(InputError, match="objective"):
        problem.solve_paper("b")
    with pytest.raises(InputError, match="variables"):
        DesignProblem(problem.machine, variables=("force",))
    completed = run("optimize", "--machine", "hexapod", "--problem", "convey")
    assert completed.returncode == 2 and "--problem" in completed.stderr and "Traceback" not in completed.stderr
    completed = run("optimize", "--machine", "hexapod", "--vary", "legs.leg1.depth_y")
    assert completed.returncode == 2 and "--vary" in completed.stderr
    completed = run("optimize", "--machine", "hexapod", "--vary", "stiffness,legs.leg1.base_y", "--mirror")
    assert completed.returncode == 2 and "--mirror" in completed.stderr and "Traceback" not in completed.stderr
    completed = run("optimize", "--objective", "ya")
    assert completed.returncode == 2 and "xa, za, a" in completed.stderr


def test_the_cli_route():
    """The same top-level keys as the reference machine's, and the CM's motion in 3-D in the steady state."""
    completed = run("optimize", "--machine", "hexapod", "--objective", "za", "--bounds", "10%", "--json")
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert data["objective_name"] == "za" and data["success"] and data["objective"] > data["nominal_objective"]
    assert data["steady_state"]["cm"]["amplitude"][2] == pytest.approx(data["objective"], rel=1e-8)
    assert set(data["feasibility"]["items"]) >= {"strokes", "foundation_loads"}
    planar = json.loads(run("optimize", "--objective", "za", "--bounds", "10%", "--json").stdout)
    assert set(data) == set(planar)


def test_the_default_resonance_margin_holds_the_hexapods_optimum_off_its_resonances(problem):
    """Left free, the paper objective's optimum lands 2.1 % from a natural frequency; with the
    default margin (10 %) it sits on the margin, by the linear model's own modes (scipy's generalised
    eigh, not the constraint's batch), and gives up some of the amplitude for it."""
    from pneuvib.linear import LinearModel

    def margin(parameters):
        modes = LinearModel(with_design(problem.machine, DesignParameters.from_vector(parameters))).modes()
        return float(min(abs(modes.drive_frequency - modes.frequencies) / modes.frequencies))

    free = problem.solve_paper("xa")
    held = DesignProblem(problem.machine).solve_paper("xa")
    assert free.success and held.success
    assert margin(free.steady_state.parameters) < 0.05 and margin(held.steady_state.parameters) == pytest.approx(0.1, abs=1e-6)
    assert held.objective < free.objective


def test_machine_value_derivatives_against_the_whole_periodic_solve(problem):
    """On the hexapod with gas supports, ∂(a, b, α1)/∂g in a bore, a pivot along y and one along x,
    the pivot height and a support's charge, through the rootfinder and the parametric Functions
    (only the values' map to the chart's geometry and the tree differenced), against central
    differences of the whole periodic solve, machine rebuilt at g ± h, to 1e-6 of each output's
    scale (measured 4e-8)."""
    from test_machine_design import assert_machine_value_derivatives

    machine = problem.machine.with_overrides(
        {f"legs.{leg.name}.charge_pressure": 4.0e5 for leg in problem.machine.legs if not leg.is_actuator}
    )
    keys = ["legs.leg1.bore", "legs.leg2.base_y", "legs.leg4.platform_x", "geometry.pivot_height", "legs.leg3.charge_pressure"]
    assert_machine_value_derivatives(machine, keys, tolerance=1e-6, harmonics=3)


def symmetric_hexapod(machine):
    """The hexapod's first three legs and their mirror images about y = 0 (the x–z plane): a machine
    with a plane of symmetry, its lag actuator the lead's mirror."""
    from pneuvib.machine.machine_file import machine_from_dict

    data = machine.to_dict()
    first = data["legs"][:3]
    mirrored = [
        {**leg, "name": name, "base": [leg["base"][0], -leg["base"][1], 0.0], "platform": [leg["platform"][0], -leg["platform"][1], 0.0]}
        | ({"actuator": "lag"} if "actuator" in leg else {})
        for leg, name in zip(first, ("leg4", "leg5", "leg6"))
    ]
    return machine_from_dict({**data, "legs": first + mirrored})


def test_mirrored_pivots_keep_the_plane_of_symmetry(problem):
    """--mirror on a spatial machine with a plane of symmetry (y = 0): each varied pivot's mirror leg
    takes the value reflected in it (opposite across, equal along), the optimum's machine keeps
    every leg's mirror image to 1e-12 m, and the layout with its legs moved by the design is the
    one the problem's orbit ran on (the reported ellipse, by Newton's method on its own)."""
    from pneuvib.optimisation.design_space import DesignSpace

    machine = symmetric_hexapod(problem.machine)
    keys = ("force_amplitude", "phase_offset", "stiffness", "legs.leg1.base_y", "legs.leg3.platform_x")
    space = DesignSpace(machine, keys[3:], mirror=True)
    assert [(v.mirror, v.mirror_sign) for v in space.variables] == [("legs.leg4.base_y", -1.0), ("legs.leg6.platform_x", 1.0)]
    result = DesignProblem(machine, variables=keys, mirror=True).solve_paper("xa")
    assert result.success
    designed = machine.with_overrides(result.overrides)
    legs = {leg.name: leg for leg in designed.legs}
    for name, image in (("leg1", "leg4"), ("leg2", "leg5"), ("leg3", "leg6")):
        for pivot in ("base", "platform"):
            here, there = getattr(legs[name], pivot), getattr(legs[image], pivot)
            assert abs(here[0] - there[0]) < 1e-12 and abs(here[1] + there[1]) < 1e-12 and here[2] == there[2]
    assert legs["leg1"].base_y != machine.legs[0].base_y or legs["leg3"].platform_x != machine.legs[2].platform_x
    assert steady_state_of(designed, "periodic").cm_amplitude[0] == pytest.approx(result.objective, rel=1e-7)
    with pytest.raises(InputError, match="mirror"):
        DesignSpace(problem.machine, ["legs.leg1.base_y"], mirror=True)  # the hexapod has no plane of symmetry


def test_pivot_components_as_overrides(problem):
    """legs.<name>.base_x (…_y, …_z, platform_…) set one component of a spatial leg's pivot; a
    planar leg has no y to vary."""
    machine = problem.machine.with_overrides(["legs.leg1.base_y=0.15", "legs.leg2.platform_x=0.39"])
    assert machine.legs[0].base == (problem.machine.legs[0].base[0], 0.15, 0.0)
    assert machine.legs[1].platform[0] == 0.39 and machine.legs[1].platform[1:] == problem.machine.legs[1].platform[1:]
    with pytest.raises(InputError, match="variables"):
        DesignProblem(load_machine("reference"), variables=("legs.leg1.base_y",))
