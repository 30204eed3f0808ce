"""Pneumatics: gas springs against calculus and Boyle's law, pressure round trips, the gas model, valves."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pneuvib.cli.main import main
from pneuvib.exceptions import HardwareLimitError
from pneuvib.pneumatics import ChamberDrive, GasSpring, mass_flow, max_force
from pneuvib.steady_state import simulate_machine
from test_cli import run


@pytest.mark.parametrize("index", [1.0, 1.2, 1.4])
@pytest.mark.parametrize("leg_name", ["leg1", "leg2"])
def test_small_signal_stiffness_is_the_slope_of_the_force_curve(reference_machine, index, leg_name):
    machine = reference_machine.with_overrides({"pneumatics.polytropic_index": index})
    for pressure in (2e5, 5e5, 8e5):
        spring = GasSpring.of_leg(machine, machine.leg(leg_name), charge_pressure=pressure)
        h = 1e-6
        slope = -(spring.force(h) - spring.force(-h)) / (2 * h)
        assert spring.stiffness == pytest.approx(slope, rel=1e-6)
        assert spring.force(0.0) == pytest.approx(0.0, abs=1e-9)  # at rest at the reference pose
        # energy is the force's potential
        s = 3e-3
        assert -(spring.energy(s + h) - spring.energy(s - h)) / (2 * h) == pytest.approx(spring.force(s), rel=1e-6)


def test_isothermal_spring_obeys_boyle(reference_machine):
    machine = reference_machine.with_overrides({"pneumatics.polytropic_index": 1.0})
    leg = machine.leg("leg1")
    spring = GasSpring.of_leg(machine, leg, charge_pressure=5e5)
    # by hand: Ø32 bore, Ø12 rod, 25 mm cylinder at mid-stroke, 2 cm³ dead volume
    a1 = math.pi * 0.032**2 / 4
    a2 = a1 - math.pi * 0.012**2 / 4
    v10, v20 = a1 * 0.0125 + 2e-6, a2 * 0.0125 + 2e-6
    p20 = (5e5 * a1 - 101325.0 * (a1 - a2)) / a2
    s = 4e-3
    v1, v2 = a1 * (0.0125 + s) + 2e-6, a2 * (0.0125 - s) + 2e-6
    p1, p2 = spring.pressures(s)
    assert p1 * v1 == pytest.approx(5e5 * v10, rel=1e-12)
    assert p2 * v2 == pytest.approx(p20 * v20, rel=1e-12)
    assert spring.force(s) == pytest.approx(p1 * a1 - p2 * a2 - 101325.0 * (a1 - a2), rel=1e-12)


def test_pressure_for_100_n_per_mm_and_round_trip(reference_machine):
    support = GasSpring.of_leg(reference_machine, reference_machine.leg("leg1"))
    # by hand: k = n (p10 A1²/V10 + p20 A2²/V20), p20 = (p10 A1 − p_atm A_rod)/A2, solved for p10
    n, atmosphere = 1.4, 101325.0
    a1, rod = math.pi * 0.032**2 / 4, math.pi * 0.012**2 / 4
    a2 = a1 - rod
    v10, v20 = a1 * 0.0125 + 2e-6, a2 * 0.0125 + 2e-6
    p10 = (1e5 / n + atmosphere * rod * a2 / v20) / (a1**2 / v10 + a1 * a2 / v20)
    assert support.stiffness == pytest.approx(1e5, rel=1e-12)
    assert support.charge_pressure == pytest.approx(p10, rel=1e-12)
    for pressure in np.linspace(1.2e5, 9.5e5, 9):
        k = support.charged(pressure).stiffness
        assert support.charge_pressure_for(k) == pytest.approx(pressure, rel=1e-9)


def test_out_of_range_pressures(reference_machine):
    support = GasSpring.of_leg(reference_machine, reference_machine.leg("leg1"))
    with pytest.raises(HardwareLimitError) as caught:
        support.charge_pressure_for(2e5)
    assert caught.value.reachable[0] < 1e5 < caught.value.reachable[1] < 2e5
    with pytest.raises(HardwareLimitError):
        support.charged(12e5)
    with pytest.raises(HardwareLimitError):
        support.force(0.013)


def test_charge_pressure_sets_a_legs_stiffness(reference_machine):
    machine = reference_machine.with_overrides({"legs.leg1.charge_pressure": 5e5, "legs.leg3.charge_pressure": 5e5})
    from pneuvib.dynamics import MachineDynamics
    from pneuvib.model import MachineModel

    dynamics = MachineDynamics(MachineModel(machine))
    stiffness = dynamics.law.reference_stiffness(dynamics.design)
    # by hand: Ø32 bore, Ø12 rod, 25 mm cylinder at mid-stroke, 2 cm³ dead volume, n = 1.4
    a1 = math.pi * 0.032**2 / 4
    a2 = a1 - math.pi * 0.012**2 / 4
    v1, v2 = a1 * 0.0125 + 2e-6, a2 * 0.0125 + 2e-6
    p2 = (5e5 * a1 - 101325.0 * (a1 - a2)) / a2
    expected = 1.4 * (5e5 * a1**2 / v1 + p2 * a2**2 / v2)
    assert stiffness[0] == pytest.approx(expected, rel=1e-12)
    assert stiffness[1] == pytest.approx(expected, rel=1e-12)  # leg3, its pair
    assert stiffness[2] == 1e5  # leg2 keeps supports.stiffness
    # and the force law's spring at leg1 has that slope
    h = 1e-7
    strokes = np.zeros((2, 6))
    strokes[:, 0] = [h, -h]
    forces = dynamics.law.forces(strokes, np.zeros((2, 6)), np.zeros(2), dynamics.design, sinusoid=False)
    assert -(forces[0, 0] - forces[1, 0]) / (2 * h) == pytest.approx(expected, rel=1e-6)


def test_gas_model_matches_linear_springs_at_small_amplitude(reference_machine):
    machine = reference_machine.with_overrides({"drive.force_amplitude": 50.0})
    linear = simulate_machine(machine).ellipse
    gas = simulate_machine(machine.with_overrides({"supports.model": "gas"})).ellipse
    for key in ("xa", "za", "a", "b"):
        assert getattr(gas, key) == pytest.approx(getattr(linear, key), rel=1e-2)


def test_actuator_force_from_supply(reference_machine):
    actuator = reference_machine.leg("leg2")
    assert max_force(reference_machine, actuator) == pytest.approx(6e5 * math.pi * 0.04**2 / 4)
    assert max_force(reference_machine, actuator) == pytest.approx(754, abs=1)


def test_iso6358_flow_by_hand():
    c, b, t = 2e-8, 0.3, 293.15
    choked = mass_flow(c, b, 7e5, 1e5, t)
    assert choked == pytest.approx(c * 1.185 * 7e5)
    subsonic = mass_flow(c, b, 7e5, 5e5, t)
    assert subsonic == pytest.approx(c * 1.185 * 7e5 * math.sqrt(1 - ((5 / 7 - b) / (1 - b)) ** 2))
    assert mass_flow(c, b, 5e5, 7e5, t) == pytest.approx(-subsonic)
    assert mass_flow(c, b, 4e5, 4e5, t) == pytest.approx(0.0)


def test_closed_chamber_is_polytropic(reference_machine):
    """With the valve shut (no conductance), the chamber ODE is p V^n = const."""
    machine = reference_machine.with_overrides({"pneumatics.valve_sonic_conductance": 1e-30})
    drive = ChamberDrive(machine)
    ideal = lambda t: 300.0 * (np.sin(2 * math.pi * 16 * t - np.array([0.0, 1.0])) + 1.0)  # noqa: E731
    stroke = lambda t: 3e-3 * np.sin(40 * t) * np.ones(drive.size)  # noqa: E731
    rate = lambda t: 0.12 * np.cos(40 * t) * np.ones(drive.size)  # noqa: E731
    start = drive.initial_pressures(ideal(0.0))
    solution = solve_ivp(lambda t, p: drive.pressure_rates(ideal(t), p, stroke(t), rate(t)), (0, 0.2), start, rtol=1e-11, atol=1e-6)
    area = drive.area
    volume = lambda s: area * (drive.reference_position + s) + drive.dead_volume  # noqa: E731
    n = machine.pneumatics.polytropic_index
    assert solution.y[:, -1] * volume(stroke(0.2)) ** n == pytest.approx(start * volume(stroke(0.0)) ** n, rel=1e-7)


def test_chamber_drive_follows_the_ideal_force_when_the_supply_allows(reference_machine):
    machine = reference_machine.with_overrides({"drive.force_amplitude": 300.0})
    ideal = simulate_machine(machine).ellipse
    chamber = simulate_machine(machine.with_overrides({"drive.model": "chamber"}))
    assert chamber.trajectory.auxiliary.shape[1] == 2
    assert chamber.ellipse.a == pytest.approx(ideal.a, rel=0.1)  # lag and distortion cost a few per cent


def test_cli_json_and_errors(capsys):
    assert main(["pneumatics", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for leg in report["legs"].values():
        assert {"charge_pressure", "stiffness", "polytropic_index", "piston_area", "chamber_volume"} <= set(leg)
    assert {"supply_pressure", "max_force"} <= set(report["actuator"])
    for argv, fragment in [
        (["--set", "legs.leg1.charge_pressure=5e4"], "charge pressure"),
        (["--set", "legs.leg1.charge_pressure=2e6"], "charge pressure"),
        (["--set", "supports.stiffness=5e5"], "reachable"),
        (["--set", "pneumatics.dead_volume=-1e-6"], "pneumatics.dead_volume"),
        (["--strokes=-0.02:0.0:5"], "stroke"),
    ]:
        completed = run("pneumatics", *argv)
        assert completed.returncode == 2 and fragment in completed.stderr and "Traceback" not in completed.stderr
