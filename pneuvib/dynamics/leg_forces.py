"""The forces the legs exert: pneumatic springs, viscous dampers and the drive.

Every leg carries a spring of stiffness k, at rest at the reference pose, and
a viscous damper c along its slide. The actuators add
F_lead = F0 (sin ωt + 1) and F_lag = F0 (sin(ωt − Δφ) + 1), which push the
leg longer (the "+1" keeps a pneumatic cylinder's force ≥ 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.machine.parameters import Machine
from pneuvib.model.machine_model import MachineModel


@dataclass(frozen=True)
class ForceParameters:
    """The design parameters the leg forces depend on.

    Attributes:
        force_amplitude: F0 [N].
        phase_offset: Δφ [rad].
        angular_frequency: ω [rad/s].
        stiffness: k of every leg [N/m].
        damping: c of every leg [N s/m].
    """

    force_amplitude: float
    phase_offset: float
    angular_frequency: float
    stiffness: float
    damping: float

    @classmethod
    def from_machine(cls, machine: Machine) -> "ForceParameters":
        """The nominal parameters of a machine."""
        return cls(
            force_amplitude=machine.drive.force_amplitude,
            phase_offset=machine.drive.phase_offset,
            angular_frequency=machine.drive.angular_frequency,
            stiffness=machine.supports.stiffness,
            damping=machine.supports.damping,
        )

    @property
    def period(self) -> float:
        """Drive period 2π/ω [s]."""
        return 2.0 * math.pi / self.angular_frequency


class LegForces:
    """Generalised forces of the legs on a machine model.

    Springs are linear with stiffness k per leg (``parameters.stiffness``, or
    the stiffness a leg's ``charge_pressure`` gives), or with
    ``supports.model = "gas"`` the legs' polytropic gas springs charged to
    that stiffness. With ``drive.model = "chamber"`` the actuators' forces
    come from chamber pressures, which are auxiliary states of the
    simulation; otherwise they are the ideal F0 (sin(ωt − φ) + 1).

    Args:
        machine_model: The model whose slide joints carry the forces.
        parameters: k, c, F0, Δφ and ω.
    """

    def __init__(self, machine_model: MachineModel, parameters: ForceParameters):
        from pneuvib.pneumatics.chamber_drive import ChamberDrive
        from pneuvib.pneumatics.gas_spring import GasSpring, charged_stiffnesses

        machine = machine_model.machine
        self.parameters = parameters
        self.nv = machine_model.model.nv
        self.slide_q = np.array([leg.slide_q for leg in machine_model.legs])
        self.slide_v = np.array([leg.slide_v for leg in machine_model.legs])
        legs = machine.legs
        self.n_legs = len(legs)
        # (leg index, phase lag [rad]) of each actuator
        self.actuators = [
            (i, parameters.phase_offset if leg.actuator == "lag" else 0.0)
            for i, leg in enumerate(legs)
            if leg.is_actuator
        ]
        charged = charged_stiffnesses(machine)
        self.stiffness = np.where(np.isnan(charged), parameters.stiffness, charged)
        self.gas_springs = None
        if machine.supports.model == "gas":  # charged to the design k, or to the leg's own pressure
            stiffened = machine.with_overrides({"supports.stiffness": parameters.stiffness})
            self.gas_springs = [GasSpring.of_leg(stiffened, leg) for leg in legs]
        self.chambers = (
            ChamberDrive(machine, parameters.force_amplitude, parameters.phase_offset, parameters.angular_frequency)
            if machine.drive.model == "chamber"
            else None
        )

    @property
    def auxiliary_size(self) -> int:
        """Number of auxiliary states (chamber pressures)."""
        return 0 if self.chambers is None else self.chambers.size

    def initial_auxiliary(self) -> np.ndarray:
        """Auxiliary states at t = 0."""
        return np.zeros(0) if self.chambers is None else self.chambers.initial_pressures()

    def actuator_forces(self, t: float, auxiliary: Optional[np.ndarray] = None) -> np.ndarray:
        """Drive force of each leg at time t [N], zero for supports, shape (n_legs,)."""
        forces = np.zeros(self.n_legs)
        if self.chambers is not None:
            forces[self.chambers.legs] = self.chambers.forces(auxiliary)
            return forces
        p = self.parameters
        for index, lag in self.actuators:
            forces[index] = p.force_amplitude * (math.sin(p.angular_frequency * t - lag) + 1.0)
        return forces

    def spring_forces(self, strokes: np.ndarray) -> np.ndarray:
        """Spring force along each leg [N], lengthening, shape (n_legs,)."""
        if self.gas_springs is None:
            return -self.stiffness * strokes
        return np.array([float(spring.force(s)) for spring, s in zip(self.gas_springs, strokes)])

    def slide_forces(self, t: float, q: np.ndarray, v: np.ndarray, auxiliary: Optional[np.ndarray] = None) -> np.ndarray:
        """Total force along each leg, positive lengthening [N], shape (n_legs,)."""
        return (
            self.actuator_forces(t, auxiliary)
            + self.spring_forces(q[self.slide_q])
            - self.parameters.damping * v[self.slide_v]
        )

    def generalised_forces(self, t: float, q: np.ndarray, v: np.ndarray, auxiliary: Optional[np.ndarray] = None) -> np.ndarray:
        """The legs' forces as joint torques/forces, shape (nv,)."""
        tau = np.zeros(self.nv)
        tau[self.slide_v] = self.slide_forces(t, q, v, auxiliary)
        return tau

    def auxiliary_rates(self, t: float, q: np.ndarray, v: np.ndarray, auxiliary: np.ndarray) -> np.ndarray:
        """Time derivative of the auxiliary states."""
        if self.chambers is None:
            return np.zeros(0)
        legs = self.chambers.legs
        return self.chambers.pressure_rates(t, auxiliary, q[self.slide_q[legs]], v[self.slide_v[legs]])

    def spring_energy(self, q: np.ndarray) -> float:
        """Elastic energy stored in the leg springs [J]."""
        strokes = q[self.slide_q]
        if self.gas_springs is None:
            return 0.5 * float(np.sum(self.stiffness * strokes**2))
        return float(sum(spring.energy(s) for spring, s in zip(self.gas_springs, strokes)))
