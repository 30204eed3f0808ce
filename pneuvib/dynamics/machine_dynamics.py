"""The machine's equations of motion: closed-chain dynamics driven by the leg forces."""

from __future__ import annotations

from typing import Optional

import numpy as np
import pinocchio as pin

from pneuvib.dynamics.closed_chain_dynamics import ClosedChainDynamics
from pneuvib.dynamics.leg_forces import ForceParameters, LegForces
from pneuvib.model.machine_model import MachineModel


class MachineDynamics:
    """Accelerations and energies of a machine under gravity (−z) and its leg forces.

    Args:
        machine_model: The machine's closed-chain model.
        parameters: Force parameters; None takes the machine's nominal ones.
        baumgarte_kp: Closure drift position gain [1/s²].
        baumgarte_kd: Closure drift velocity gain [1/s].
    """

    def __init__(
        self,
        machine_model: MachineModel,
        parameters: Optional[ForceParameters] = None,
        *,
        baumgarte_kp: float = 0.0,
        baumgarte_kd: float = 0.0,
    ):
        self.machine_model = machine_model
        self.parameters = parameters or ForceParameters.from_machine(machine_model.machine)
        self.forces = LegForces(machine_model, self.parameters)
        self.closed_chain = ClosedChainDynamics(
            machine_model.chain, baumgarte_kp=baumgarte_kp, baumgarte_kd=baumgarte_kd
        )
        self._data = machine_model.model.createData()

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, auxiliary: Optional[np.ndarray] = None) -> np.ndarray:
        """Joint accelerations at time t [s], shape (nv,).

        ``auxiliary`` are the leg forces' extra states (chamber pressures), if any.
        """
        tau = self.forces.generalised_forces(t, q, v, auxiliary)
        return self.closed_chain.acceleration(q, v, tau)

    @property
    def auxiliary_size(self) -> int:
        """Number of auxiliary states the leg forces carry."""
        return self.forces.auxiliary_size

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic + gravitational + spring energy [J] (gravity's zero at z = 0)."""
        model, data = self.machine_model.model, self._data
        kinetic = pin.computeKineticEnergy(model, data, q, v)
        gravity = pin.computePotentialEnergy(model, data, q)
        return kinetic + gravity + self.forces.spring_energy(q)
