"""The actuators' drive as air in a chamber instead of an ideal force.

Each actuator's cap chamber is fed by a proportional valve that tracks the
pressure giving the ideal force, p_ref = p_atm + F0 (sin(ωt − φ) + 1)/A1:
its opening u = clip((p_ref − p)/Δp_band, −1, 1) connects the chamber to the
supply (u > 0) or to the exhaust (u < 0). The rod chamber is vented, so the
force is F = (p − p_atm) A1. The net inflow is written

    ṁ = u (ṁ_in + ṁ_out)/2 + |u| (ṁ_in − ṁ_out)/2,

which is u ṁ_in when filling and u ṁ_out when venting, and whose derivative by u at the
shut valve (u = 0) is the mean of the two gains: the first harmonic (describing function)
of that asymmetric valve for small signals, which the linear model takes. The chamber
pressure follows Richer & Hurmuzlu (2000):

    ṗ = (R T / V)(α_in ṁ_in − α_out ṁ_out) − α (p / V) V̇,   V = A1 (x0 + s) + V_dead,

with α_in = α_out = α = the polytropic index and ṁ from ISO 6358
(:mod:`pneuvib.pneumatics.valve_flow`). The valve and supply data are in
``[pneumatics]``; ``drive.model = "chamber"`` turns this model on. Every
method takes numbers (numpy arrays) or CasADi symbols (:func:`~pneuvib.pneumatics.valve_flow.operations`):
the full chain's time simulation and the compiled dynamics run the same law.
"""

from __future__ import annotations

import numpy as np

from pneuvib.machine.parameters import Machine
from pneuvib.pneumatics.valve_flow import GAS_CONSTANT_AIR, mass_flow, operations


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

    SHARED = ("atmosphere", "supply", "reference_position", "dead_volume", "index", "temperature", "conductance", "critical_ratio", "band")

    def constants(self) -> np.ndarray:
        """The drive's numbers, as :meth:`pressure_rates` takes them: each actuator's piston area
        [m²], then ``SHARED`` (p_atm and the supply [Pa abs], x0 [m], the dead volume [m³], the
        polytropic index, the gas temperature [K], the valve's sonic conductance [m³/(s Pa)], its
        critical ratio and its pressure band [Pa])."""
        return np.r_[self.area, [getattr(self, name) for name in self.SHARED]]

    def pressure_rates(self, ideal_forces, pressures, strokes, stroke_rates, constants=None):
        """ṗ [Pa/s] of each chamber, from the ideal forces it tracks [N], its pressure [Pa abs] and
        its actuator's stroke [m] and stroke rate [m/s]: numbers with the actuators on the last
        axis, or CasADi symbols (n_a,); ``constants`` (shaped as :meth:`constants`, numbers or a
        symbol) replace the drive's own."""
        ops = operations(ideal_forces, pressures, strokes, stroke_rates, constants)
        if constants is None:
            area, shared = self.area, [getattr(self, name) for name in self.SHARED]
        else:
            area = constants[: self.size] if ops.where is np.where else casadi_vector(constants[: self.size])
            shared = [constants[self.size + i] for i in range(len(self.SHARED))]
        atmosphere, supply, reference_position, dead_volume, index, temperature, conductance, critical_ratio, band = shared
        opening = ops.minimum(ops.maximum((atmosphere + ideal_forces / area - pressures) / band, -1.0), 1.0)
        inflow = ops.maximum(mass_flow(conductance, critical_ratio, supply, pressures, temperature), 0.0)
        outflow = ops.maximum(mass_flow(conductance, critical_ratio, pressures, atmosphere, temperature), 0.0)
        net = 0.5 * opening * (inflow + outflow) + 0.5 * ops.abs(opening) * (inflow - outflow)
        volume = area * (reference_position + strokes) + dead_volume
        return index * (GAS_CONSTANT_AIR * temperature * net - pressures * area * stroke_rates) / volume


def casadi_vector(values):
    """A column of CasADi entries."""
    import casadi

    return casadi.vertcat(*values) if isinstance(values, (list, tuple)) else values
