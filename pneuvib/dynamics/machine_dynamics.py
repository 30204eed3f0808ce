"""The machine's equations of motion on its full chain: Pinocchio's constraint dynamics driven by the leg forces."""

from __future__ import annotations

from typing import Optional

import numpy as np
import pinocchio as pin

from pneuvib.dynamics.closed_chain_dynamics import ClosedChainDynamics
from pneuvib.forces.leg_force_law import LegForceLaw
from pneuvib.machine.design_parameters import DesignParameters
from pneuvib.model.machine_model import MachineModel


class MachineDynamics:
    """Accelerations and energies of a machine under gravity (−z) and its leg forces (:mod:`pneuvib.forces`).

    Args:
        machine_model: The machine's closed-chain model.
        parameters: The design; None takes the machine's nominal one.
        baumgarte_kp: Closure drift position gain [1/s²].
        baumgarte_kd: Closure drift velocity gain [1/s].
    """

    def __init__(
        self,
        machine_model: MachineModel,
        parameters: Optional[DesignParameters] = None,
        *,
        baumgarte_kp: float = 0.0,
        baumgarte_kd: float = 0.0,
    ):
        self.machine_model = machine_model
        self.parameters = parameters or DesignParameters.from_machine(machine_model.machine)
        self.design = self.parameters.to_vector()
        self.law = LegForceLaw(machine_model.machine)
        if self.law.gas is not None:
            self.law.charge_pressures(self.design, 1)  # a stiffness no charge reaches fails here, not mid-run
        self.slide_q = np.array([leg.slide_q for leg in machine_model.legs])
        self.slide_v = np.array([leg.slide_v for leg in machine_model.legs])
        self.closed_chain = ClosedChainDynamics(machine_model.chain, baumgarte_kp=baumgarte_kp, baumgarte_kd=baumgarte_kd)
        self._data = machine_model.model.createData()

    @property
    def auxiliary_size(self) -> int:
        """Number of auxiliary states the leg forces carry (chamber pressures)."""
        return self.law.auxiliary_size

    def initial_auxiliary(self) -> np.ndarray:
        """The auxiliary states at t = 0."""
        return self.law.initial_auxiliary(self.design)

    def generalised_forces(self, t: float, q: np.ndarray, v: np.ndarray, auxiliary: Optional[np.ndarray] = None) -> np.ndarray:
        """The legs' forces as joint forces on their slides, shape (nv,)."""
        tau = np.zeros(self.machine_model.model.nv)
        tau[self.slide_v] = self.law.forces(q[self.slide_q], v[self.slide_v], np.array([t]), self.design, auxiliary)[0]
        return tau

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, auxiliary: Optional[np.ndarray] = None) -> np.ndarray:
        """Joint accelerations at time t [s], shape (nv,); ``auxiliary`` are the chamber pressures, if any."""
        return self.closed_chain.acceleration(q, v, self.generalised_forces(t, q, v, auxiliary))

    def auxiliary_rates(self, t: float, q: np.ndarray, v: np.ndarray, auxiliary: np.ndarray) -> np.ndarray:
        """Time derivative of the auxiliary states."""
        return self.law.auxiliary_rates(q[self.slide_q], v[self.slide_v], np.array([t]), self.design, auxiliary)[0]

    def energy(self, q: np.ndarray, v: np.ndarray) -> float:
        """Kinetic + gravitational + spring energy [J] (gravity's zero at z = 0)."""
        model, data = self.machine_model.model, self._data
        kinetic = pin.computeKineticEnergy(model, data, q, v)
        gravity = pin.computePotentialEnergy(model, data, q)
        return kinetic + gravity + self.law.spring_energy(q[self.slide_q], self.design)
