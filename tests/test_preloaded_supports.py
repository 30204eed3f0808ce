"""Supports charged on both sides (``legs.<name>.rod_pressure``): their preload tilts the platform, and
the static pose every route finds is held by the leg forces of a static balance written here by hand."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pneuvib.cli.main import main
from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.exceptions import HardwareLimitError, InputError
from pneuvib.forces.leg_force_law import LegForceLaw
from pneuvib.linear.linear_batch import LinearBatch
from pneuvib.machine.design_parameters import nominal_vector

GRAVITY = 9.81
# the −x pair pushes up at the reference pose and the +x pair pulls down: the platform tilts
CHARGES = {
    "leg1": (6.8e5, 6.4e5),
    "leg3": (6.8e5, 6.4e5),
    "leg4": (6.8e5, 8.6e5),
    "leg6": (6.8e5, 8.6e5),
    "leg2": (4.1e5, None),
    "leg5": (4.1e5, None),
}


def charged(machine, model="gas"):
    overrides = ["leg_masses.cylinder=1e-9", "leg_masses.piston=1e-9", f"supports.model={model}"]
    for name, (cap, rod) in CHARGES.items():
        overrides.append(f"legs.{name}.charge_pressure={cap}")
        if rod is not None:
            overrides.append(f"legs.{name}.rod_pressure={rod}")
    return machine.with_overrides(overrides)


def hand_leg_force(machine, leg, stroke, charges=CHARGES):
    """The polytropic gas spring of one leg along it [N], lengthening positive, from the machine's numbers
    and its (cap, rod) charges at the reference pose [Pa abs] (rod None: balanced there)."""
    air, limits = machine.pneumatics, machine.stroke_limits
    cap_pressure, rod_pressure = charges[leg.name]
    rod = air.actuator_rod_diameter if leg.actuator else air.support_rod_diameter
    a1 = math.pi * leg.bore**2 / 4
    a2 = a1 - math.pi * rod**2 / 4
    if rod_pressure is None:  # balanced at the reference pose
        rod_pressure = (cap_pressure * a1 - air.atmospheric_pressure * (a1 - a2)) / a2
    travel, start = limits.longest - limits.shortest, -limits.shortest
    v10, v20 = a1 * start + air.dead_volume, a2 * (travel - start) + air.dead_volume
    v1, v2 = a1 * (start + stroke) + air.dead_volume, a2 * (travel - start - stroke) + air.dead_volume
    n = air.polytropic_index
    return cap_pressure * (v10 / v1) ** n * a1 - rod_pressure * (v20 / v2) ** n * a2 - air.atmospheric_pressure * (a1 - a2)


def hand_resultant(machine, pose, spring_force=None):
    """Net force (x, z) [N] and moment about y [N m] on the platform at rest at pose (x, z, γ): the legs
    along their lines (pivots on the platform's CM line, base pivots at z = 0), the actuators' mean force
    F0 and gravity. World x–z plane, z up; the moment is z × x-positive, as γ. ``spring_force(leg, stroke)``
    gives each spring's force along its leg (default: :func:`hand_leg_force`)."""
    spring_force = spring_force or (lambda leg, stroke: hand_leg_force(machine, leg, stroke))
    x, z, gamma = pose
    height = machine.geometry.pivot_height
    force, moment = np.array([0.0, -machine.platform.mass * GRAVITY]), 0.0
    for leg in machine.legs:
        arm = leg.platform_x * np.array([math.cos(gamma), math.sin(gamma)])
        line = np.array([x, z]) + arm - np.array([leg.base_x, 0.0])
        length = np.linalg.norm(line)
        along = spring_force(leg, length - math.hypot(leg.platform_x - leg.base_x, height))
        along += machine.drive.force_amplitude if leg.actuator else 0.0
        pushed = along * line / length
        force += pushed
        moment += arm[0] * pushed[1] - arm[1] * pushed[0]
    return force, moment


def test_preloaded_supports_hold_the_platform_at_its_static_pose(reference_machine):
    machine = charged(reference_machine)
    pose = LinearBatch(ReducedMachineDynamics(machine), nominal_vector(machine), tolerance=1e-12).equilibrium[0]
    assert abs(pose[2]) > math.radians(0.1)  # the preloads tilt it, by about 0.15°
    force, moment = hand_resultant(machine, pose)
    weight = machine.platform.mass * GRAVITY
    assert np.max(np.abs(force)) < 1e-6 * weight
    assert abs(moment) < 1e-6 * weight * machine.platform.length / 2
    level = hand_resultant(machine, np.array([pose[0], pose[1], 0.0]))[1]
    assert abs(level) > 1e-2 * weight * machine.platform.length / 2  # the balance can tell: level is not held


def test_every_route_finds_the_tilt(reference_machine, capsys):
    """simulate's mean tilt: the static tilt (linear) and the means of the periodic and time orbits,
    which a nonlinear spring shifts a little from it."""
    machine = charged(reference_machine)
    static = LinearBatch(ReducedMachineDynamics(machine), nominal_vector(machine)).equilibrium[0][2]
    overrides = [
        f"legs.{name}.{key}={value}"
        for name, (cap, rod) in CHARGES.items()
        for key, value in (("charge_pressure", cap), ("rod_pressure", rod))
        if value is not None
    ]
    tilts = {}
    for method in ("linear", "periodic", "time"):
        argv = [
            "simulate",
            "--method",
            method,
            "--json",
            "--set",
            "supports.model=gas",
            "--set",
            "leg_masses.cylinder=1e-9",
            "--set",
            "leg_masses.piston=1e-9",
        ]
        assert main(argv + [item for override in overrides for item in ("--set", override)]) == 0
        tilts[method] = json.loads(capsys.readouterr().out)["mean"]["tilt"]
    assert tilts["linear"] == pytest.approx(static, rel=1e-6)
    assert tilts["periodic"] == pytest.approx(tilts["time"], rel=1e-5)
    assert tilts["periodic"] == pytest.approx(static, rel=0.05)


def test_the_linear_spring_is_the_gas_springs_linearisation(reference_machine):
    """With supports.model = "linear" a preloaded leg pushes F(0) − k s: its force and slope at the
    reference pose equal the gas spring's, and its energy is −∫ f ds (central differences)."""
    gas, linear = LegForceLaw(charged(reference_machine)), LegForceLaw(charged(reference_machine, "linear"))
    machine = charged(reference_machine)
    p = nominal_vector(machine)
    zero = np.zeros((1, 6))
    expected = [hand_leg_force(machine, leg, 0.0) for leg in machine.legs]
    for law in (gas, linear):
        springs = law.forces(zero, zero, np.zeros(1), p, sinusoid=False)[0] - np.where(np.isin(np.arange(6), law.actuators), p[0], 0.0)
        assert springs == pytest.approx(expected, rel=1e-12, abs=1e-9)

    def slopes(law, step=1e-6):  # ∂f/∂s of every leg at the reference pose, by central differences
        return (
            law.forces(zero + step, zero, np.zeros(1), p, sinusoid=False) - law.forces(zero - step, zero, np.zeros(1), p, sinusoid=False)
        )[0] / (2 * step)

    assert slopes(linear) == pytest.approx(slopes(gas), rel=1e-6)  # the differences' error on the gas curve: about 1e-8
    strokes, h = np.random.default_rng(3).uniform(-2e-3, 2e-3, 6), 1e-7
    for law in (gas, linear):
        forces = law.forces(strokes[None], np.zeros((1, 6)), np.zeros(1), p, sinusoid=False)[0]
        springs = forces - np.where(np.isin(np.arange(6), law.actuators), p[0], 0.0)
        for i in range(6):
            step = np.zeros(6)
            step[i] = h
            slope = (law.spring_energy(strokes + step, p) - law.spring_energy(strokes - step, p)) / (2 * h)
            assert -slope == pytest.approx(springs[i], rel=1e-6, abs=1e-6)


@pytest.mark.parametrize(
    "overrides, error, fragment",
    [
        (["legs.leg1.rod_pressure=6e5"], InputError, "legs.leg1.rod_pressure"),
        (["legs.leg1.charge_pressure=6e5", "legs.leg1.rod_pressure=-1"], InputError, "legs.leg1.rod_pressure"),
        (["legs.leg1.charge_pressure=6e5", "legs.leg1.rod_pressure=2e6"], HardwareLimitError, "rod pressure"),
    ],
)
def test_bad_rod_pressures_name_their_key(reference_machine, overrides, error, fragment):
    with pytest.raises(error) as caught:
        LegForceLaw(reference_machine.with_overrides(overrides))
    assert fragment in str(caught.value)
