"""A closed double-acting cylinder as a polytropic gas spring.

The cap chamber (area A1) grows and the rod chamber (A2 = A1 − A_rod) shrinks
as the leg lengthens by the stroke s:

    V1 = A1 (x0 + s) + V_dead,   V2 = A2 (L − x0 − s) + V_dead,
    p_i V_i^n = p_i0 V_i0^n,
    F = p1 A1 − p2 A2 − p_atm (A1 − A2)        (positive lengthening)
    k = −dF/ds at s = 0 = n (p10 A1²/V10 + p20 A2²/V20)

with L the cylinder's stroke (``stroke_limits.longest − shortest``) and x0
the piston's position at the reference pose (mid-stroke). The cap chamber is
charged to p10. By default the rod chamber is charged so that F = 0 at the
reference pose, p20 = (p10 A1 − p_atm A_rod)/A2, so the gas spring rests
where the linear spring does; a leg's own ``rod_pressure`` fixes p20 instead,
and the spring then pushes with the preload F(0) = p10 A1 − p20 A2 − p_atm A_rod
at the reference pose, which is how differently charged supports tilt the
platform. Pressures are absolute.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.exceptions import HardwareLimitError, InputError
from pneuvib.machine.parameters import Leg, Machine


def charged_stiffnesses(machine: Machine) -> np.ndarray:
    """Per leg, the stiffness its own ``stiffness`` or ``charge_pressure`` fixes [N/m], NaN where
    the leg follows ``supports.stiffness`` (the design variable k)."""
    return np.array(
        [
            leg.stiffness
            if leg.stiffness is not None
            else np.nan
            if leg.charge_pressure is None
            else GasSpring.of_leg(machine, leg).stiffness
            for leg in machine.legs
        ]
    )


@dataclass(frozen=True)
class GasSpring:
    """One leg's cylinder as a gas spring.

    Attributes:
        leg: Leg name.
        cap_area: A1 [m²].
        rod_area: A2, the annulus [m²].
        cylinder_stroke: L [m].
        reference_position: x0, the piston's distance from the retracted end at the reference pose [m].
        dead_volume: Per chamber [m³].
        polytropic_index: n [-].
        atmospheric_pressure: [Pa].
        max_pressure: Highest absolute chamber pressure allowed [Pa].
        charge_pressure: p10, absolute [Pa].
        rod_charge: p20, absolute [Pa], when the leg fixes it (``legs.<name>.rod_pressure``);
            None: p20 follows p10 and balances the spring at the reference pose.
    """

    leg: str
    cap_area: float
    rod_area: float
    cylinder_stroke: float
    reference_position: float
    dead_volume: float
    polytropic_index: float
    atmospheric_pressure: float
    max_pressure: float
    charge_pressure: float
    rod_charge: Optional[float] = None

    @classmethod
    def of_leg(cls, machine: Machine, leg: Leg, charge_pressure: float = None) -> "GasSpring":
        """The gas spring of ``leg``: charged to ``charge_pressure`` [Pa abs], the leg's own,
        or the pressure that gives ``supports.stiffness``.

        Raises:
            InputError: The rod is not thinner than the bore.
            HardwareLimitError: The pressure is out of range.
        """
        air = machine.pneumatics
        rod = air.actuator_rod_diameter if leg.is_actuator else air.support_rod_diameter
        key = "pneumatics.actuator_rod_diameter" if leg.is_actuator else "pneumatics.support_rod_diameter"
        if not rod < leg.bore:
            raise InputError(key, rod, f"a diameter below {leg.name}'s bore {leg.bore} m")
        cap = leg.piston_area
        limits = machine.stroke_limits
        spring = cls(
            leg=leg.name,
            cap_area=cap,
            rod_area=cap - math.pi * rod**2 / 4.0,
            cylinder_stroke=limits.longest - limits.shortest,
            reference_position=-limits.shortest,
            dead_volume=air.dead_volume,
            polytropic_index=air.polytropic_index,
            atmospheric_pressure=air.atmospheric_pressure,
            max_pressure=air.atmospheric_pressure + air.max_pressure,
            charge_pressure=air.atmospheric_pressure,
            rod_charge=leg.rod_pressure,
        )
        pressure = charge_pressure if charge_pressure is not None else leg.charge_pressure
        if pressure is None:
            pressure = spring.charge_pressure_for(machine.supports.stiffness if leg.stiffness is None else leg.stiffness)
        return spring.charged(pressure)

    def charged(self, charge_pressure: float) -> "GasSpring":
        """The same cylinder charged to ``charge_pressure`` [Pa abs].

        Raises:
            HardwareLimitError: Either chamber would be below atmospheric or above the maximum.
        """
        spring = GasSpring(**{**self.__dict__, "charge_pressure": float(charge_pressure)})
        low, high = self.pressure_range
        if not (low <= charge_pressure <= high):
            raise HardwareLimitError.pressure(self.leg, "charge pressure", charge_pressure, (low, high), "Pa (absolute)")
        if self.rod_charge is not None and not (self.atmospheric_pressure <= self.rod_charge <= self.max_pressure):
            raise HardwareLimitError.pressure(
                self.leg, "rod pressure", self.rod_charge, (self.atmospheric_pressure, self.max_pressure), "Pa (absolute)"
            )
        return spring

    @property
    def pressure_range(self) -> tuple[float, float]:
        """Cap-side charge pressures [Pa abs] that keep both chambers within [p_atm, p_max]."""
        if self.rod_charge is not None:
            return self.atmospheric_pressure, self.max_pressure
        rod = self.cap_area - self.rod_area
        # p20 = (p10 A1 − p_atm A_rod)/A2 grows with p10 and exceeds p10: it reaches p_max first
        high = (self.max_pressure * self.rod_area + self.atmospheric_pressure * rod) / self.cap_area
        return self.atmospheric_pressure, min(high, self.max_pressure)

    @property
    def rod_side_pressure(self) -> float:
        """p20 [Pa abs]: the leg's own, or the one that balances the cylinder at the reference pose."""
        return self.rod_side_pressure_for(self.charge_pressure)

    def rod_side_pressure_for(self, charge_pressure):
        """p20 [Pa abs] for a cap-side charge p10 (arrays too): the fixed ``rod_charge``, or
        (p10 A1 − p_atm A_rod) / A2."""
        if self.rod_charge is not None:
            return np.zeros_like(np.asarray(charge_pressure, dtype=float)) + self.rod_charge
        return (charge_pressure * self.cap_area - self.atmospheric_pressure * (self.cap_area - self.rod_area)) / self.rod_area

    @property
    def volumes_at_reference(self) -> tuple[float, float]:
        """(V10, V20) [m³]."""
        return self.volumes(0.0)

    def volumes(self, stroke):
        """(V1, V2) [m³] at stroke(s) s [m].

        Raises:
            HardwareLimitError: The piston would leave the cylinder.
        """
        stroke = np.asarray(stroke, dtype=float)
        position = self.reference_position + stroke
        outside = (position < 0.0) | (position > self.cylinder_stroke)
        if np.any(outside):
            bad = float(np.ravel(stroke)[np.argmax(np.ravel(outside))])  # strokes of any shape: (m,), (m, 1)
            limit = -self.reference_position if bad < 0 else self.cylinder_stroke - self.reference_position
            raise HardwareLimitError.stroke(self.leg, None, bad, limit)
        return (
            self.cap_area * position + self.dead_volume,
            self.rod_area * (self.cylinder_stroke - position) + self.dead_volume,
        )

    def pressures(self, stroke, charge_pressure=None):
        """(p1, p2) [Pa abs] at stroke(s) s [m], by p V^n = const; charged to ``charge_pressure``
        [Pa abs] (an array broadcast with the strokes) instead of this spring's own charge."""
        p10 = self.charge_pressure if charge_pressure is None else np.asarray(charge_pressure, dtype=float)
        p20 = self.rod_side_pressure_for(p10)
        v10, v20 = self.volumes_at_reference
        v1, v2 = self.volumes(stroke)
        n = self.polytropic_index
        return p10 * (v10 / v1) ** n, p20 * (v20 / v2) ** n

    def force(self, stroke, charge_pressure=None):
        """Lengthening force [N] at stroke(s) s [m]: the nonlinear force–stroke curve (see :meth:`pressures`)."""
        p1, p2 = self.pressures(stroke, charge_pressure)
        return p1 * self.cap_area - p2 * self.rod_area - self.atmospheric_pressure * (self.cap_area - self.rod_area)

    def charge_pressure_slope(self) -> tuple[float, float]:
        """(slope [N/m per Pa], offset [N/m]) of the small-signal stiffness k = slope p10 + offset."""
        v10, v20 = self.volumes_at_reference
        n, a1, a2 = self.polytropic_index, self.cap_area, self.rod_area
        if self.rod_charge is not None:
            return n * a1**2 / v10, n * self.rod_charge * a2**2 / v20
        return n * (a1**2 / v10 + a1 * a2 / v20), -n * self.atmospheric_pressure * (a1 - a2) * a2 / v20

    @property
    def preload(self) -> float:
        """F at the reference pose [N], lengthening positive: 0 unless the leg fixes its rod-side pressure."""
        return float(self.force(0.0))

    @property
    def stiffness(self) -> float:
        """Small-signal stiffness at the reference pose [N/m]."""
        v10, v20 = self.volumes_at_reference
        return self.polytropic_index * (self.charge_pressure * self.cap_area**2 / v10 + self.rod_side_pressure * self.rod_area**2 / v20)

    def stiffness_range(self) -> tuple[float, float]:
        """(lowest, highest) small-signal stiffness over the allowed charge pressures [N/m]."""
        low, high = self.pressure_range
        return self.charged(low).stiffness, self.charged(high).stiffness

    def charge_pressure_for(self, stiffness: float) -> float:
        """The cap-side charge pressure [Pa abs] that gives ``stiffness`` [N/m].

        k is affine in p10 (p20 is), so this is exact.

        Raises:
            HardwareLimitError: That pressure is outside the allowed range.
        """
        slope, offset = self.charge_pressure_slope()
        pressure = (stiffness - offset) / slope
        low, high = self.pressure_range
        if not (low <= pressure <= high):
            reachable = (slope * low + offset, slope * high + offset)
            raise HardwareLimitError.pressure(self.leg, "stiffness", stiffness, reachable, "N/m")
        return pressure

    def energy(self, stroke):
        """Potential energy stored from the reference pose [J]: −∫₀ˢ F ds."""
        n = self.polytropic_index
        work = 0.0
        for pressure, start, end in zip((self.charge_pressure, self.rod_side_pressure), self.volumes_at_reference, self.volumes(stroke)):
            # ∫ p dV along p V^n = p0 V0^n
            if n == 1.0:
                work = work + pressure * start * np.log(end / start)
            else:
                work = work + pressure * start * (1.0 - (start / end) ** (n - 1.0)) / (n - 1.0)
        return self.atmospheric_pressure * (self.cap_area - self.rod_area) * np.asarray(stroke) - work
