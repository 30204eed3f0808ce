"""The pneumatic data of a machine in one table: per leg and for the actuators' supply."""

from __future__ import annotations

import numpy as np

from pneuvib.machine.parameters import Machine
from pneuvib.pneumatics.actuator_supply import max_force, max_force_amplitude, supply_pressure_for
from pneuvib.pneumatics.gas_spring import GasSpring


def gas_springs(machine: Machine) -> dict[str, GasSpring]:
    """Each leg's gas spring at its charge (its own, or the one giving ``supports.stiffness``)."""
    return {leg.name: GasSpring.of_leg(machine, leg) for leg in machine.legs}


def pneumatics_report(machine: Machine, strokes: np.ndarray = None) -> dict:
    """Pressure ↔ stiffness, force–stroke curve and actuator limits, as JSON-ready SI data.

    Args:
        machine: The machine.
        strokes: Strokes of the force–stroke curve [m]; None spans the cylinder
            (within 0.1 mm of its ends).

    ``charge_pressure`` is absolute, ``supply_pressure`` gauge.
    """
    springs = gas_springs(machine)
    legs = {}
    for name, spring in springs.items():
        curve = strokes
        if curve is None:
            low, high = -spring.reference_position, spring.cylinder_stroke - spring.reference_position
            curve = np.linspace(low + 1e-4, high - 1e-4, 21)
        (v1, v2), (k_low, k_high), (p_low, p_high) = spring.volumes_at_reference, spring.stiffness_range(), spring.pressure_range
        legs[name] = {
            "charge_pressure": spring.charge_pressure,
            "rod_side_pressure": spring.rod_side_pressure,
            "preload": spring.preload,
            "stiffness": spring.stiffness,
            "polytropic_index": spring.polytropic_index,
            "piston_area": spring.cap_area,
            "rod_side_area": spring.rod_area,
            "chamber_volume": v1,
            "rod_side_volume": v2,
            "charge_pressure_range": {"min": p_low, "max": p_high},
            "stiffness_range": {"min": k_low, "max": k_high},
            "force_stroke": {"stroke": [float(s) for s in curve], "force": [float(f) for f in spring.force(curve)]},
        }
    drive = machine.drive
    return {
        "legs": legs,
        "actuator": {
            "supply_pressure": machine.pneumatics.supply_pressure,
            "max_force": min(max_force(machine, leg) for leg in machine.legs if leg.is_actuator),
            "max_force_amplitude": max_force_amplitude(machine),
            "force_amplitude": drive.force_amplitude,
            "supply_pressure_needed": supply_pressure_for(machine, drive.force_amplitude),
        },
        "atmospheric_pressure": machine.pneumatics.atmospheric_pressure,
    }
