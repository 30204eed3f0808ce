"""Every result says whether the hardware can do it: the new user's two cases, --strict, and the
foundation loads against a hand balance."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pneuvib.cli.main import main
from pneuvib.feasibility import feasibility_report
from pneuvib.steady_state import steady_state_of
from test_cli import run


@pytest.mark.parametrize(
    "override, item, fragment",
    [
        ("drive.force_amplitude=4000", "strokes", "stroke_limits.longest"),
        ("drive.force_amplitude=4000", "actuator_force", "pneumatics.supply_pressure"),
        ("geometry.pivot_height=0.01", "clearance", "base plate"),
    ],
)
def test_an_unbuildable_result_warns_and_strict_refuses_it(override, item, fragment):
    warned = run("simulate", "--set", override, "--json")
    assert warned.returncode == 0, warned.stderr
    assert f"warning: {item}:" in warned.stderr and fragment in warned.stderr
    data = json.loads(warned.stdout)
    assert data["feasibility"]["ok"] is False and data["feasibility"]["items"][item]["status"] == "violated"
    assert data["feasibility"]["items"][item]["margin"] < 0
    strict = run("simulate", "--set", override, "--strict")
    assert strict.returncode == 2 and item in strict.stderr and "Traceback" not in strict.stderr


def test_a_buildable_design_passes(reference_machine):
    machine = reference_machine.with_overrides({"drive.force_amplitude": 300.0})  # within the 6 bar supply
    report = feasibility_report(machine, steady_state_of(machine, "periodic").period)
    assert report.ok, [check.message for check in report.violations]
    assert {c.name for c in report.checks} == {"strokes", "actuator_force", "clearance", "leg_geometry", "resonance", "foundation_loads"}
    strokes = report.check("strokes")
    assert strokes.margin == pytest.approx(
        min(
            0.0125 - max(l["max"] for l in strokes.details["legs"].values()),
            min(l["min"] for l in strokes.details["legs"].values()) + 0.0125,
        )
    )


def test_foundation_loads_balance_by_hand(reference_machine, massless_legs_machine):
    """The mean vertical force is the weight of every moving part; with massless legs the first
    harmonics are the platform's inertia forces m ω² (x_a, z_a) at the CM's phases."""
    machine = reference_machine
    steady = steady_state_of(machine, "periodic")
    loads = feasibility_report(machine, steady.period).check("foundation_loads").details
    moving = machine.platform.mass + len(machine.legs) * (machine.leg_masses.cylinder + machine.leg_masses.piston)
    assert -loads["force_z"]["mean"] == pytest.approx(moving * 9.81, rel=1e-9)
    assert abs(loads["force_x"]["mean"]) < 1e-6 * moving * 9.81
    light = steady_state_of(massless_legs_machine, "periodic")
    loads = feasibility_report(massless_legs_machine, light.period).check("foundation_loads").details
    mass, omega, e = massless_legs_machine.platform.mass, massless_legs_machine.drive.angular_frequency, light.ellipse
    for name, amplitude, phase in (("force_x", e.xa, e.phase_x), ("force_z", e.za, e.phase_z)):
        assert loads[name]["amplitude"] == pytest.approx(mass * omega**2 * amplitude, rel=1e-3)
        assert math.remainder(loads[name]["phase"] - phase, 2 * math.pi) == pytest.approx(0.0, abs=1e-3)


def test_gas_springs_report_their_pressures(reference_machine):
    machine = reference_machine.with_overrides({"supports.model": "gas", "drive.force_amplitude": 300.0})
    report = feasibility_report(machine, steady_state_of(machine, "periodic").period, foundation=False)
    gas = report.check("gas_pressure")
    assert gas.ok and gas.limit == pytest.approx(101325.0 + 10e5)
    assert all(leg["cap_max"] <= gas.value for leg in gas.details["legs"].values())


def test_optimize_reports_the_optimums_feasibility(capsys):
    assert main(["optimize", "--problem", "target", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    items = data["feasibility"]["items"]
    assert items["strokes"]["status"] == "ok" and items["actuator_force"]["status"] == "ok"  # the optimiser keeps both within
    assert np.isfinite(items["foundation_loads"]["force_z"]["amplitude"])
