"""The periodic orbit by collocation: against the time simulation, and its sensitivities against finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from pneuvib.exceptions import InputError
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.steady_state import PeriodicOrbit
from pneuvib.simulation import SimulationSettings
from pneuvib.steady_state import simulate_machine


@pytest.fixture(scope="module")
def orbit(reference_machine):
    return PeriodicOrbit(reference_machine)


@pytest.mark.parametrize("design", [{}, {"supports.stiffness": 7e4, "drive.phase_offset": 2.042, "drive.force_amplitude": 845.0}])
def test_agrees_with_time_simulation(reference_machine, design):
    machine = reference_machine.with_overrides(design)
    periodic = PeriodicOrbit(machine).solve()
    assert periodic.success and periodic.residual < 1e-8
    simulated = simulate_machine(machine, SimulationSettings(steps_per_period=128), tolerance=1e-8)
    # measured (python benchmarks/accuracy.py periodic): 3.3e-7 relative, alpha 2.0e-7 rad, mean 3.0e-10 m
    for key in ("xa", "za", "a", "b"):
        assert getattr(periodic.ellipse, key) == pytest.approx(getattr(simulated.ellipse, key), rel=3e-6), key
    assert periodic.ellipse.alpha == pytest.approx(simulated.ellipse.alpha, abs=2e-6)
    assert periodic.mean == pytest.approx(simulated.mean, abs=3e-9)


def test_sensitivities_match_finite_differences(orbit, reference_machine):
    p = nominal_vector(reference_machine)
    base = orbit.solve(p)
    for index, name in enumerate(("force_amplitude", "phase_offset", "stiffness", "damping", "angular_frequency")):
        step = 1e-5 * abs(p[index])
        up, down = p.copy(), p.copy()
        up[index] += step
        down[index] -= step
        plus, minus = orbit.solve(up, guess=base.state), orbit.solve(down, guess=base.state)
        for output in ("xa", "za", "a", "b"):
            numeric = (getattr(plus.ellipse, output) - getattr(minus.ellipse, output)) / (2 * step)
            assert base.sensitivity(output, name) == pytest.approx(numeric, rel=1e-4, abs=1e-12), (output, name)


def test_failed_solve_returns_the_last_iterate(reference_machine):
    orbit = PeriodicOrbit(reference_machine, solver_options={"max_iter": 1})
    result = orbit.solve()
    assert not result.success and result.status and result.iterations == 1
    assert result.samples.shape == (orbit.samples, 3) and result.residual > 1e-9


@pytest.mark.parametrize("model", ["gas", "chamber"])
def test_gas_springs_and_the_chamber_drive_agree_with_the_full_chain(reference_machine, model):
    """The new routes through the shared force law against the full chain's time simulation
    (converged in its step: the chambers' valves have time constants near 0.4 ms)."""
    overrides = {"gas": {"supports.model": "gas"}, "chamber": {"drive.model": "chamber", "drive.force_amplitude": 300.0}}[model]
    machine = reference_machine.with_overrides(overrides)
    periodic = PeriodicOrbit(machine).solve()
    assert periodic.success and periodic.auxiliary.shape == (periodic.samples.shape[0], 2 if model == "chamber" else 0)
    simulated = simulate_machine(machine, SimulationSettings(steps_per_period=128))
    measured = {"gas": 4.0e-7, "chamber": 1.1e-4}[model]  # python benchmarks/accuracy.py periodic
    for key in ("xa", "za", "a", "b"):
        assert getattr(periodic.ellipse, key) == pytest.approx(getattr(simulated.ellipse, key), rel=10 * measured), key


@pytest.mark.parametrize("overrides", [{}, {"supports.model": "gas"}, {"drive.model": "chamber", "drive.force_amplitude": 300.0}])
def test_a_batch_solves_the_same_orbits(reference_machine, overrides):
    """solve_batch (Newton on many designs at once) finds the orbits solve (CasADi's rootfinder) finds,
    design by design, with the ideal drive, gas springs and the chamber drive; chunks split anywhere."""
    machine = reference_machine.with_overrides(overrides)
    orbit = PeriodicOrbit(machine)
    nominal = orbit.solve().parameters
    designs = np.tile(nominal, (5, 1))
    designs[:, 0] *= np.linspace(0.8, 1.2, 5)
    designs[:, 1] += np.linspace(-0.3, 0.3, 5)
    batch = orbit.solve_batch(designs, chunk=2)
    for design, state in zip(designs, batch):
        alone = orbit.solve(design)
        assert state.success and alone.success
        assert np.max(np.abs(state.state - alone.state)) < 1e-9 * np.max(np.abs(alone.state))
        assert np.allclose(state.ellipse.to_vector(), alone.ellipse.to_vector(), rtol=1e-9, atol=1e-15)
        assert np.allclose(state.strokes, alone.strokes, rtol=0, atol=1e-12)


def test_a_batch_keeps_a_design_that_fails(reference_machine):
    """Designs whose Newton iterations run out keep their last iterate and say so, as solve does."""
    orbit = PeriodicOrbit(reference_machine, solver_options={"max_iter": 1})
    designs = np.tile(nominal_vector(reference_machine), (2, 1))
    designs[1, 0] *= 1.5
    for state in orbit.solve_batch(designs):
        assert not state.success and state.status == "max_iter reached" and state.iterations == 1
        assert state.samples.shape == (orbit.samples, 3) and np.isfinite(state.residual) and state.residual > 1e-9


def test_the_orbit_says_whether_its_equilibrium_is_stable(reference_machine):
    """The linear model behind the start judges the equilibrium, alone and in a batch (compiled),
    as the damped modes do: 1 N/m supports grow, the reference machine's do not; a given guess is not judged."""
    from pneuvib.linear.linear_model import LinearModel

    orbit = PeriodicOrbit(reference_machine)
    designs = np.array([nominal_vector(reference_machine)] * 2)
    designs[1, 2] = 1.0  # [N/m]
    assert [state.stable for state in orbit.solve_batch(designs)] == [True, False]
    assert orbit.solve(designs[1]).stable is False and orbit.solve(designs[0]).stable is True
    assert orbit.solve(designs[0], guess=orbit.initial_guess(designs[0])).stable is None
    assert LinearModel(reference_machine.with_overrides({"supports.stiffness": 1.0})).modes().stable is False


def test_an_external_load_is_the_load_it_stands_for(reference_machine):
    """A point mass m at the platform's origin (a [load] without inertia, through the URDF and the
    compiled dynamics) against the same mass as an external load, d'Alembert's −m (g + a) at the
    samples of that orbit, on the empty machine's collocation: the same orbit (measured 1e-16 m)."""
    mass = 5.0
    carried = PeriodicOrbit(reference_machine.with_overrides({"load.mass": mass})).solve()
    orbit = PeriodicOrbit(reference_machine)
    acceleration = carried.parameters[4] ** 2 * (orbit.second_derivative @ carried.samples)
    external = np.zeros((orbit.samples, orbit.coordinates))
    external[:, 0] = -mass * acceleration[:, 0]
    external[:, 1] = -mass * (9.81 + acceleration[:, 1])
    loaded = orbit.solve(external=external)
    assert loaded.success and np.max(np.abs(loaded.samples - carried.samples)) < 1e-12
    assert np.max(np.abs(orbit.solve().samples - carried.samples)) > 1e-4  # the load matters
    with pytest.raises(InputError, match="external"):
        orbit.solve(external=np.zeros((3, 3)))
