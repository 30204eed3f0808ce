"""Energy: conserved without drive and damping; balanced by the legs' work with them."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import simpson

from pneuvib.dynamics import MachineDynamics
from pneuvib.model import MachineModel
from pneuvib.simulation import SimulationSettings, TimeSimulation


def simulate(machine, steps_per_period, periods, pose=(5e-4, 0.2503, 2e-3)):
    settings = SimulationSettings(steps_per_period=steps_per_period)
    model = MachineModel(machine)
    dynamics = MachineDynamics(model, baumgarte_kp=settings.baumgarte_kp, baumgarte_kd=settings.baumgarte_kd)
    simulation = TimeSimulation(dynamics, settings)
    q0 = model.configuration_at_pose(*pose)
    trajectory = simulation.run(steps_per_period * periods, q0=q0)
    energy = np.array([dynamics.energy(q, v) for q, v in zip(trajectory.q, trajectory.v)])
    return dynamics, trajectory, energy


def test_energy_is_conserved_without_drive_and_damping(reference_machine):
    """Free vibration from a displaced pose for 1 s (16 periods).

    What the tolerance rests on: RK4 damps an oscillation numerically, by an
    energy fraction per unit time that scales as h^4 to h^5, so the drift must
    (a) shrink at least 16x when the step halves, which proves it is the
    discretisation and not a force missing from the energy (that would not
    shrink), and (b) at 128 steps per period stay below 2e-5 of the
    oscillation energy (the largest kinetic energy of the run); 8e-6 was
    measured there.
    """
    machine = reference_machine.with_overrides(["drive.force_amplitude=0", "supports.damping=0"])
    drifts = []
    for steps in (64, 128):
        dynamics, trajectory, energy = simulate(machine, steps, 16)
        assert trajectory.max_constraint_violation < 1e-6
        drifts.append(np.max(np.abs(energy - energy[0])))
    kinetic = max(
        pin.computeKineticEnergy(dynamics.machine_model.model, dynamics.machine_model.model.createData(), q, v)
        for q, v in zip(trajectory.q, trajectory.v)
    )
    assert kinetic > 0.05  # [J]: the test moves something
    assert drifts[1] < drifts[0] / 16
    assert drifts[1] < 2e-5 * kinetic


def test_energy_balance_with_drive_and_damping(reference_machine):
    """E(t) - E(0) = integral of (drive force - damper force) times stroke rate, summed over legs."""
    dynamics, trajectory, energy = simulate(reference_machine, 256, 4)
    slide_v = dynamics.slide_v
    drive, damping = reference_machine.drive, reference_machine.supports.damping
    lags = np.array([drive.phase_offset if leg.actuator == "lag" else 0.0 for leg in reference_machine.legs])
    driven = np.array([leg.is_actuator for leg in reference_machine.legs])

    def drive_forces(t):  # F0 (sin(ωt − φ) + 1) on the actuators, written out here
        return np.where(driven, drive.force_amplitude * (np.sin(drive.angular_frequency * t - lags) + 1.0), 0.0)

    power = np.array([np.dot(drive_forces(t) - damping * v[slide_v], v[slide_v]) for t, v in zip(trajectory.time, trajectory.v)])
    work = simpson(power, x=trajectory.time)
    dissipated = simpson(damping * np.sum(trajectory.v[:, slide_v] ** 2, axis=1), x=trajectory.time)
    assert dissipated > 1.0  # [J]: the balance is not trivially zero
    assert energy[-1] - energy[0] == pytest.approx(work, rel=1e-5, abs=1e-6 * dissipated)
