"""The compiled reduced dynamics and the reduced-coordinate time simulation (#15 item 4): the
symbolic RNEA against Pinocchio's, the compiled accelerations and Jacobians against the projected
Pinocchio dynamics, and the CVODES steady state against the hand-written platform model, the full
chain's time simulation and the periodic collocation."""

from __future__ import annotations

import casadi
import numpy as np
import pinocchio as pin
import pytest

from pneuvib.dynamics.casadi_dynamics import machine_dynamics_function
from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.ellipse import Ellipse
from pneuvib.exceptions import InputError
from pneuvib.machine import load_machine
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.model import MachineModel
from pneuvib.model.spatial_machine_model import SpatialMachineModel
from pneuvib.model.symbolic_inverse_dynamics import SymbolicInverseDynamics
from pneuvib.simulation import SimulationSettings
from pneuvib.simulation.reduced_time_simulation import ReducedTimeSimulation
from pneuvib.steady_state import PeriodicOrbit, simulate_machine
from reduced_platform_model import ReducedPlatformModel
from test_cli import run
from test_leg_values import OWN
from test_spatial_machine import EXAMPLE

KEYS = ("xa", "za", "a", "b")
REDUCED = SimulationSettings(integrator="reduced")


@pytest.mark.parametrize("kind", ["planar", "spatial", "parametric"])
def test_symbolic_inverse_dynamics_is_pinocchios_rnea(reference_machine, kind):
    """The SX RNEA against Pinocchio's; the parametric one on the model of another geometry (pivots,
    H0, platform mass, a bore), its numbers fed as the input."""
    planar = MachineModel(reference_machine)
    model = (planar if kind != "spatial" else SpatialMachineModel(load_machine(EXAMPLE))).model
    q, v, a = casadi.SX.sym("q", model.nq), casadi.SX.sym("v", model.nv), casadi.SX.sym("a", model.nv)
    inverse_dynamics = SymbolicInverseDynamics(model, parametric=kind == "parametric")
    if kind == "parametric":
        other = planar.tree_model(
            reference_machine.with_overrides(
                {
                    "legs.leg2.base_x": -0.1,
                    "legs.leg6.platform_x": 0.31,
                    "platform.mass": 14.0,
                    "geometry.pivot_height": 0.27,
                    "legs.leg1.bore": 0.05,
                }
            )
        )
        values = inverse_dynamics.values(other)
        assert values is not None and not np.allclose(values, inverse_dynamics.values(model))
        function = casadi.Function("rnea", [q, v, a], [casadi.substitute(inverse_dynamics(q, v, a), inverse_dynamics.parameters, values)])
        model = other
    else:
        function = casadi.Function("rnea", [q, v, a], [inverse_dynamics(q, v, a)])
    data, rng = model.createData(), np.random.default_rng(7)
    for _ in range(10):
        configuration = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))  # unit quaternion, cos² + sin² = 1
        velocity, acceleration = rng.standard_normal(model.nv), rng.standard_normal(model.nv)
        expected = pin.rnea(model, data, configuration, velocity, acceleration)
        assert np.max(np.abs(np.array(function(configuration, velocity, acceleration)).ravel() - expected)) < 1e-12 * np.max(
            np.abs(expected)
        )


def test_compiled_dynamics_are_the_full_chains_dynamics(reference_machine):
    """Accelerations of the compiled dynamics against Pinocchio's constraintDynamics on the full
    chain (the closure forces solved, not eliminated), with each leg's own values and a preloaded leg."""
    from pneuvib.dynamics import MachineDynamics
    from pneuvib.kinematics import joint_motion

    machine = reference_machine.with_overrides({**OWN, "legs.leg3.charge_pressure": 3e5, "legs.leg3.rod_pressure": 2e5})
    dynamics = ReducedMachineDynamics(machine)
    function = machine_dynamics_function(machine, dynamics=dynamics)
    model, full = dynamics.machine_model, MachineDynamics(dynamics.machine_model)
    data = model.model.createData()
    rng, design = np.random.default_rng(3), nominal_vector(machine)
    for _ in range(5):
        pose = dynamics.reference_pose + rng.uniform(-1, 1, 3) * [3e-3, 3e-3, 0.01]
        rate, time = rng.normal(size=3) * [0.1, 0.1, 0.5], rng.uniform(0.0, 0.06)
        q = model.configuration_at_pose(*pose)
        v, _ = joint_motion(model, q, rate, np.zeros(3))
        a = full.acceleration(time, q, v)
        pin.forwardKinematics(model.model, data, q, v, a)
        pin.updateFramePlacements(model.model, data)
        linear = pin.getFrameClassicalAcceleration(model.model, data, model.platform_frame, pin.LOCAL_WORLD_ALIGNED).linear
        expected = np.array([linear[0], linear[2], a[model.platform_v.start + 2]])
        value = np.array(function(np.r_[pose, rate], time, design)).ravel()
        assert np.allclose(value[3:], expected, rtol=0, atol=1e-8 * np.max(np.abs(expected)))


def test_reduced_time_simulation_against_the_hand_model(massless_legs_machine):
    machine = massless_legs_machine.with_overrides(OWN)
    expected = Ellipse.from_harmonics(*ReducedPlatformModel(machine).steady_harmonics(periods=12, samples=128))
    ellipse = simulate_machine(machine, REDUCED).ellipse
    for key in KEYS:
        assert getattr(ellipse, key) == pytest.approx(getattr(expected, key), rel=1e-4), key


def test_reduced_time_simulation_against_the_full_chain_and_the_collocation(reference_machine):
    reduced = simulate_machine(reference_machine, REDUCED)
    full = simulate_machine(reference_machine)  # RK4 at 64 steps a period: 6e-6 off the collocation
    periodic = PeriodicOrbit(reference_machine, harmonics=6).solve()
    for key in KEYS:
        assert getattr(reduced.ellipse, key) == pytest.approx(getattr(periodic.ellipse, key), rel=2e-6), key
        assert getattr(reduced.ellipse, key) == pytest.approx(getattr(full.ellipse, key), rel=2e-5), key
    assert np.allclose(reduced.mean, periodic.mean, rtol=0, atol=1e-8)
    assert reduced.periods == full.periods
    # the legs follow the chart: every loop closed at every sample, and the velocities keep them closed
    chain = MachineModel(reference_machine).chain
    data = chain.model.createData()
    from pneuvib.model.assembly import closure_jacobian, closure_violation

    trajectory = reduced.trajectory
    assert reduced.max_constraint_violation < 1e-12
    for k in range(0, len(trajectory), 37):
        assert np.max(np.abs(closure_violation(chain, data, trajectory.q[k]))) < 1e-12
        assert np.max(np.abs(closure_jacobian(chain, data, trajectory.q[k]) @ trajectory.v[k])) < 1e-12


def test_a_reduced_simulation_runs_again_from_rest(reference_machine):
    simulation = ReducedTimeSimulation(reference_machine, SimulationSettings(integrator="reduced", steps_per_period=16))
    first, again = simulation.run(16), simulation.run(16)
    assert np.array_equal(first.platform_pose, again.platform_pose) and len(first) == 17


def test_the_chamber_drive_on_the_compiled_route_against_the_full_chain(reference_machine):
    """The valve-fed chamber drive in SX (its pressures states beside the pose): the reduced time
    simulation (CVODES, BDF) against the full chain's (the same law on Pinocchio's constraint
    dynamics, RK4 at 256 steps a period, converged in its step: the valves' time constants are
    near 0.4 ms): measured 4.9e-7."""
    machine = reference_machine.with_overrides({"drive.model": "chamber", "drive.force_amplitude": 300.0})
    full = simulate_machine(machine, SimulationSettings(steps_per_period=256), tolerance=1e-6)
    settings = SimulationSettings(integrator="reduced", steps_per_period=256, integration_tolerance=1e-10)
    reduced = simulate_machine(machine, settings, tolerance=1e-7)
    for key in ("xa", "za", "a", "b"):
        assert getattr(reduced.ellipse, key) == pytest.approx(getattr(full.ellipse, key), rel=5e-6), key
    assert reduced.trajectory.auxiliary.shape[1] == 2
    with pytest.raises(InputError, match="integrator"):
        SimulationSettings(integrator="rk45")


def test_the_cli_integrator_option():
    completed = run("simulate", "--integrator", "reduced", "--json")
    assert completed.returncode == 0, completed.stderr
    completed = run("simulate", "--integrator", "reduced", "--method", "periodic")
    assert completed.returncode == 2 and "--integrator" in completed.stderr and "Traceback" not in completed.stderr, completed.stderr


PRELOADED_GAS = ["supports.model=gas"] + [
    f"legs.{leg}.{key}={value}"
    for leg, rod in (("leg1", 6.4e5), ("leg3", 6.4e5), ("leg4", 8.6e5), ("leg6", 8.6e5))
    for key, value in (("charge_pressure", 6.8e5), ("rod_pressure", rod))
]


@pytest.mark.parametrize("overrides", [["supports.model=gas"], PRELOADED_GAS], ids=["gas", "gas-preloaded"])
def test_gas_springs_on_the_compiled_route_against_the_full_chain(reference_machine, overrides):
    """The gas springs' polytropic law in SX: the reduced time simulation against the full chain's
    (the numeric law on Pinocchio's constraint dynamics, 128 steps a period), each leg charged for
    k or preloaded by its own cap and rod charges; measured 3.8e-7 (ellipse) and 2.3e-10 m (mean)."""
    from pneuvib.steady_state import simulate_machine

    machine = reference_machine.with_overrides(overrides)
    full = simulate_machine(machine, SimulationSettings(steps_per_period=128), tolerance=1e-8)
    reduced = simulate_machine(machine, SimulationSettings(integrator="reduced"), tolerance=1e-8)
    for key in ("xa", "za", "a", "b"):
        assert getattr(reduced.ellipse, key) == pytest.approx(getattr(full.ellipse, key), rel=4e-6), key
    assert reduced.mean == pytest.approx(full.mean, abs=3e-9)


def test_the_compiled_gas_law_checks_what_its_expressions_cannot(reference_machine):
    """A k beyond the springs' chargeable range is refused before the compiled batch solves it;
    a piston driven out of its cylinder ends the reduced time simulation, as it ends the full chain's."""
    from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
    from pneuvib.exceptions import HardwareLimitError
    from pneuvib.linear.linear_batch import LinearBatch
    from pneuvib.machine.design_parameters import nominal_vector
    from pneuvib.steady_state import simulate_machine

    machine = reference_machine.with_overrides(["supports.model=gas"])
    design = nominal_vector(machine)
    design[2] = 1e8  # [N/m]: beyond any charge of these cylinders
    with pytest.raises(HardwareLimitError):
        LinearBatch(ReducedMachineDynamics(machine), design[None, :])
    overdriven = machine.with_overrides(["drive.force_amplitude=8000"])  # the strokes pass ±12.5 mm
    for integrator in ("full", "reduced"):
        with pytest.raises(HardwareLimitError):
            simulate_machine(overdriven, SimulationSettings(integrator=integrator))


def test_a_spatial_machine_on_gas_springs_by_every_compiled_route():
    """The hexapod on gas springs: the reduced time simulation against the full chain's (measured
    6.5e-7 in the CM amplitudes) and the collocation, with its default harmonics for gas springs,
    against the reduced time simulation (measured 2.3e-7)."""
    from pneuvib.machine import load_machine
    from pneuvib.steady_state.methods import steady_state_of
    from pneuvib.steady_state.time_domain import simulate_machine

    machine = load_machine("hexapod", ["supports.model=gas"])
    reduced = simulate_machine(machine, SimulationSettings(integrator="reduced"), tolerance=1e-9)
    full = simulate_machine(machine, SimulationSettings(steps_per_period=128), tolerance=1e-6)
    assert np.allclose(reduced.cm_amplitude, full.cm_amplitude, rtol=6e-6, atol=0)
    periodic = steady_state_of(machine, "periodic")
    assert np.allclose(periodic.cm_amplitude, reduced.cm_amplitude, rtol=2.5e-6, atol=0)
