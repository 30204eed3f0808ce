"""The forces the legs exert: pneumatic springs, viscous dampers and the drive.

Every leg carries a spring of stiffness k, at rest at the reference pose, and
a viscous damper c along its slide. The actuators add
F_lead = F0 (sin ωt + 1) and F_lag = F0 (sin(ωt − Δφ) + 1), which push the
leg longer (the "+1" keeps a pneumatic cylinder's force ≥ 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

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

    def replace(self, **changes) -> "ForceParameters":
        """A copy with some fields changed."""
        return replace(self, **changes)

    @property
    def period(self) -> float:
        """Drive period 2π/ω [s]."""
        return 2.0 * math.pi / self.angular_frequency


class LegForces:
    """Generalised forces of the legs on a machine model.

    Args:
        machine_model: The model whose slide joints carry the forces.
        parameters: k, c, F0, Δφ and ω.
    """

    def __init__(self, machine_model: MachineModel, parameters: ForceParameters):
        self.parameters = parameters
        self.nv = machine_model.model.nv
        self.slide_q = np.array([leg.slide_q for leg in machine_model.legs])
        self.slide_v = np.array([leg.slide_v for leg in machine_model.legs])
        legs = machine_model.machine.legs
        self.n_legs = len(legs)
        # (leg index, phase lag [rad]) of each actuator
        self.actuators = [
            (i, parameters.phase_offset if leg.actuator == "lag" else 0.0)
            for i, leg in enumerate(legs)
            if leg.is_actuator
        ]

    def actuator_forces(self, t: float) -> np.ndarray:
        """Drive force of each leg at time t [N], zero for supports, shape (n_legs,)."""
        p = self.parameters
        forces = np.zeros(self.n_legs)
        for index, lag in self.actuators:
            forces[index] = p.force_amplitude * (math.sin(p.angular_frequency * t - lag) + 1.0)
        return forces

    def slide_forces(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Total force along each leg, positive lengthening [N], shape (n_legs,)."""
        p = self.parameters
        return self.actuator_forces(t) - p.stiffness * q[self.slide_q] - p.damping * v[self.slide_v]

    def generalised_forces(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The legs' forces as joint torques/forces, shape (nv,)."""
        tau = np.zeros(self.nv)
        tau[self.slide_v] = self.slide_forces(t, q, v)
        return tau

    def spring_energy(self, q: np.ndarray) -> float:
        """Elastic energy stored in the leg springs [J]."""
        return 0.5 * self.parameters.stiffness * float(np.sum(q[self.slide_q] ** 2))
