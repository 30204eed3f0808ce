"""Static equilibrium under gravity against a hand calculation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from pneuvib.dynamics import MachineDynamics
from pneuvib.model import MachineModel
from pneuvib.simulation import TimeSimulation

GRAVITY = 9.81


def test_sag_under_gravity(massless_legs_machine):
    machine = massless_legs_machine.with_overrides(["drive.force_amplitude=0"])
    height = machine.geometry.pivot_height
    k, m = machine.supports.stiffness, machine.platform.mass
    run = [(leg.platform_x - leg.base_x) for leg in machine.legs]
    rest = [math.hypot(dx, height) for dx in run]

    def vertical_force(sag):
        """Sum of the legs' vertical spring forces on the platform lowered by `sag`, plus its weight."""
        total = -m * GRAVITY
        for dx, length0 in zip(run, rest):
            length = math.hypot(dx, height - sag)
            total += -k * (length - length0) * (height - sag) / length
        return total

    # by the left-right symmetry the platform only sinks; solve the exact nonlinear balance
    exact = brentq(vertical_force, 0.0, 0.01, xtol=1e-15)
    linear = m * GRAVITY / sum(k * (height / length0) ** 2 for length0 in rest)
    assert exact == pytest.approx(linear, rel=1e-2)

    model = MachineModel(machine)
    simulation = TimeSimulation(MachineDynamics(model, baumgarte_kp=100.0, baumgarte_kd=20.0))
    trajectory = simulation.run(64 * 24)  # 1.5 s from the reference pose: critically damped modes settle
    x, z, tilt = trajectory.platform_pose[-1]
    assert np.max(np.abs(trajectory.v[-1])) < 1e-9
    assert height - z == pytest.approx(exact, rel=1e-5)
    assert abs(x) < 1e-9 and abs(tilt) < 1e-9  # symmetric machine: no sideways drift
