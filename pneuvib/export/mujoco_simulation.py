"""Running the machine's MJCF in MuJoCo, an independent engine, to its steady state.

MuJoCo is optional: ``pip install mujoco`` (it is in pneuvib's ``dev`` extra).
"""

from __future__ import annotations

import time as clock
from dataclasses import dataclass

import numpy as np

from pneuvib.exceptions import BackendNotInstalledError
from pneuvib.export.mjcf import actuator_name, machine_mjcf
from pneuvib.forces.leg_force_law import LegForceLaw
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.machine.parameters import Machine
from pneuvib.ellipse.ellipse import Ellipse
from pneuvib.ellipse.harmonics import first_harmonic


def _import_mujoco():
    try:
        import mujoco
    except ImportError:
        raise BackendNotInstalledError("mujoco", "pip install mujoco, or pip install -e .[dev]") from None
    return mujoco


@dataclass(frozen=True)
class MujocoSteadyState:
    """MuJoCo's periodic CM response.

    Attributes:
        ellipse: First-harmonic ellipse of the platform CM (world x–z plane).
        mean: Centre of oscillation (x̄, z̄) [m], shape (2,).
        max_constraint_violation: Largest closure residual in the last period [m].
        wall_s: Wall time of the stepping [s].
    """

    ellipse: Ellipse
    mean: np.ndarray
    max_constraint_violation: float
    wall_s: float


class MujocoMachine:
    """The machine in MuJoCo, driven by F0 (sin(ωt − φ) + 1) on its actuators.

    Args:
        machine: The machine description.
        timestep: MuJoCo's step [s]; rounded so that a period is a whole number of steps.
        closure_time_constant: Softness of the loop closures [s]; None takes
            twice the step, MuJoCo's stiffest safe choice.
    """

    def __init__(self, machine: Machine, *, timestep: float = 1e-4, closure_time_constant: float = None):
        mujoco = _import_mujoco()
        self.machine = machine
        self.steps_per_period = max(8, round(machine.drive.period / timestep))
        self.timestep = machine.drive.period / self.steps_per_period
        xml = machine_mjcf(machine, timestep=self.timestep, closure_time_constant=closure_time_constant or 2.0 * self.timestep)
        self.model = mujoco.MjModel.from_xml_string(xml)
        self._mujoco = mujoco
        self.law = LegForceLaw(machine)
        self.design = nominal_vector(machine)
        self.actuators = [self.model.actuator(actuator_name(machine.legs[i].name)).id for i in self.law.actuators]
        self.cm_address = [self.model.joint(name).qposadr[0] for name in ("platform_x", "platform_z")]
        self.height = machine.geometry.pivot_height

    def steady_state_rollout(self, tolerance: float = 1e-6, max_periods: int = 200) -> tuple[MujocoSteadyState, int]:
        """From rest, period by period, with pneuvib's own stopping rule (:func:`period_change`), each
        period's steps run in C by ``mujoco.rollout`` on the drive sampled at mid-step beforehand.

        Returns:
            The steady state of the last period, and the periods simulated.

        Raises:
            SteadyStateNotReachedError: Still changing after ``max_periods``.
        """
        from mujoco import rollout

        from pneuvib.exceptions import SteadyStateNotReachedError
        from pneuvib.steady_state.time_domain import period_change

        mujoco, model = self._mujoco, self.model
        data = mujoco.MjData(model)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, data, state, spec)
        n, dt, omega = self.steps_per_period, self.timestep, self.machine.drive.angular_frequency
        steps = (np.arange(n) + 0.5) * dt
        columns = [1 + address for address in self.cm_address]  # FULLPHYSICS: time, then qpos
        previous, start = None, clock.perf_counter()
        for period in range(1, max_periods + 1):
            times = (period - 1) * n * dt + steps
            control = np.zeros((1, n, model.nu))
            control[0][:, self.actuators] = self.law.ideal_drive(times, self.design)
            states, _ = rollout.rollout(model, data, state[None], control)
            samples = np.column_stack(
                [
                    np.r_[state[0], states[0, :-1, 0]],
                    np.r_[state[columns[0]], states[0, :-1, columns[0]]],
                    np.r_[state[columns[1]], states[0, :-1, columns[1]]],
                ]
            )
            state = states[0, -1].copy()
            cm = samples[:, 1:]
            if previous is not None and period_change(previous, cm) < tolerance:
                break
            previous = cm
        else:
            raise SteadyStateNotReachedError(max_periods, period_change(previous, cm), tolerance)
        wall = clock.perf_counter() - start
        x_mean, xa, phase_x = first_harmonic(samples[:, 0], samples[:, 1], omega)
        z_mean, za, phase_z = first_harmonic(samples[:, 0], samples[:, 2], omega)
        result = MujocoSteadyState(
            Ellipse.from_harmonics(xa, phase_x, za, phase_z), np.array([x_mean, self.height + z_mean]), float("nan"), wall
        )
        return result, period

    def steady_state(self, periods: int = 12) -> MujocoSteadyState:
        """Step ``periods`` periods from rest; fit the last one."""
        mujoco, model = self._mujoco, self.model
        data = mujoco.MjData(model)
        omega, dt = self.machine.drive.angular_frequency, self.timestep
        n = self.steps_per_period
        samples = np.empty((n, 3))
        worst = 0.0
        start = clock.perf_counter()
        for step in range(periods * n):
            t = data.time
            data.ctrl[self.actuators] = self.law.ideal_drive(np.array([t + 0.5 * dt]), self.design)[0]  # at mid-step: second order in dt
            row = step - (periods - 1) * n
            if row >= 0:
                samples[row] = (t, data.qpos[self.cm_address[0]], data.qpos[self.cm_address[1]])
            mujoco.mj_step(model, data)
            if row >= 0 and data.nefc:
                worst = max(worst, float(np.max(np.abs(data.efc_pos[: data.ne]))) if data.ne else 0.0)
        wall = clock.perf_counter() - start
        x_mean, xa, phase_x = first_harmonic(samples[:, 0], samples[:, 1], omega)
        z_mean, za, phase_z = first_harmonic(samples[:, 0], samples[:, 2], omega)
        return MujocoSteadyState(
            ellipse=Ellipse.from_harmonics(xa, phase_x, za, phase_z),
            mean=np.array([x_mean, self.height + z_mean]),
            max_constraint_violation=worst,
            wall_s=wall,
        )
