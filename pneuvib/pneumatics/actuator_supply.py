"""How much force the actuators' air supply can give.

An actuator pushes with its cap side at the supply pressure and its rod side
vented: F_max = p_supply A1 (gauge pressure). The drive F0 (sin(ωt − φ) + 1)
peaks at 2 F0, so the supply carries force amplitudes F0 ≤ F_max / 2.
"""

from __future__ import annotations

import math

from pneuvib.exceptions import InputError
from pneuvib.machine.parameters import Leg, Machine


def max_force(machine: Machine, leg: Leg) -> float:
    """F_max = p_supply A1 of an actuator [N]."""
    if not leg.is_actuator:
        raise InputError(f"legs.{leg.name}.actuator", None, "an actuator leg ('lead' or 'lag')")
    return machine.pneumatics.supply_pressure * leg.piston_area


def max_force_amplitude(machine: Machine) -> float:
    """The largest design F0 [N] every actuator that follows it (no ``force_amplitude`` of its own)
    can deliver at the stated supply: min F_max / 2 (inf when every actuator has its own)."""
    return (
        min((max_force(machine, leg) for leg in machine.legs if leg.is_actuator and leg.force_amplitude is None), default=2 * math.inf)
        / 2.0
    )


def supply_pressure_for(machine: Machine, force_amplitude: float) -> float:
    """Gauge supply pressure [Pa] whose actuators reach the drive's peak 2 F0."""
    area = min(leg.piston_area for leg in machine.legs if leg.is_actuator)
    return 2.0 * force_amplitude / area
