"""The actuators' drive as air in a chamber instead of an ideal force.

Each actuator's cap chamber is fed by a proportional valve that tracks the
pressure giving the ideal force, p_ref = p_atm + F0 (sin(ωt − φ) + 1)/A1:
its opening u = clip((p_ref − p)/Δp_band, −1, 1) connects the chamber to the
supply (u > 0) or to the exhaust (u < 0). The rod chamber is vented, so the
force is F = (p − p_atm) A1. The chamber pressure follows Richer & Hurmuzlu
(2000):

    ṗ = (R T / V)(α_in ṁ_in − α_out ṁ_out) − α (p / V) V̇,   V = A1 (x0 + s) + V_dead,

with α_in = α_out = α = the polytropic index and ṁ from ISO 6358
(:mod:`pneuvib.pneumatics.valve_flow`). The valve and supply data are in
``[pneumatics]``; ``drive.model = "chamber"`` turns this model on.
"""

from __future__ import annotations

import numpy as np

from pneuvib.machine.parameters import Machine
from pneuvib.pneumatics.valve_flow import GAS_CONSTANT_AIR, mass_flow


class ChamberDrive:
    """Cap-chamber pressures of the actuators as states, tracking the ideal drive forces.

    The ideal forces F0 (sin(ωt − φ) + 1) come from the leg-force law
    (:mod:`pneuvib.forces`), which owns the drive; this model turns them into
    the chambers' reference pressures and integrates the air. Every call is
    vectorised over samples (leading axis).

    Args:
        machine: The machine (legs, cylinders, air data).
    """

    def __init__(self, machine: Machine):
        air = machine.pneumatics
        self.legs = [i for i, leg in enumerate(machine.legs) if leg.is_actuator]
        self.area = np.array([machine.legs[i].piston_area for i in self.legs])
        self.atmosphere = air.atmospheric_pressure
        self.supply = air.atmospheric_pressure + air.supply_pressure
        self.reference_position = -machine.stroke_limits.shortest
        self.dead_volume = air.dead_volume
        self.index = air.polytropic_index
        self.temperature = air.gas_temperature
        self.conductance = air.valve_sonic_conductance
        self.critical_ratio = air.valve_critical_ratio
        self.band = air.valve_pressure_band

    @property
    def size(self) -> int:
        """Number of pressure states."""
        return len(self.legs)

    def reference_pressure(self, ideal_forces: np.ndarray) -> np.ndarray:
        """Pressures [Pa abs] that would give the ideal forces [N] (actuators on the last axis)."""
        return self.atmosphere + ideal_forces / self.area

    def initial_pressures(self, ideal_forces: np.ndarray) -> np.ndarray:
        """The chamber pressures that give the ideal forces at the start, within the supply [Pa abs]."""
        return np.minimum(self.reference_pressure(ideal_forces), self.supply)

    def forces(self, pressures: np.ndarray) -> np.ndarray:
        """Actuator forces [N], lengthening."""
        return (pressures - self.atmosphere) * self.area

    def pressure_rates(self, ideal_forces: np.ndarray, pressures: np.ndarray, strokes: np.ndarray, stroke_rates: np.ndarray) -> np.ndarray:
        """ṗ [Pa/s] of each chamber, from the ideal forces it tracks [N], its pressure [Pa abs] and
        its actuator's stroke [m] and stroke rate [m/s]."""
        opening = np.clip((self.reference_pressure(ideal_forces) - pressures) / self.band, -1.0, 1.0)
        inflow = np.maximum(opening, 0.0) * np.maximum(
            mass_flow(self.conductance, self.critical_ratio, self.supply, pressures, self.temperature), 0.0
        )
        outflow = np.maximum(-opening, 0.0) * np.maximum(
            mass_flow(self.conductance, self.critical_ratio, pressures, self.atmosphere, self.temperature), 0.0
        )
        volume = self.area * (self.reference_position + strokes) + self.dead_volume
        volume_rate = self.area * stroke_rates
        gas = GAS_CONSTANT_AIR * self.temperature
        return self.index * (gas * (inflow - outflow) - pressures * volume_rate) / volume
