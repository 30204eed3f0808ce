"""Pneumatics: pressure as the design input.

Gas-spring stiffness from charge pressure and back, the nonlinear
force–stroke curve, the actuators' force limit from the supply pressure,
and a chamber-pressure model of the drive. Pressures are absolute unless a
name says gauge.
"""

from pneuvib.pneumatics.actuator_supply import max_force, max_force_amplitude, supply_pressure_for
from pneuvib.pneumatics.chamber_drive import ChamberDrive
from pneuvib.pneumatics.gas_spring import GasSpring
from pneuvib.pneumatics.report import gas_springs, pneumatics_report
from pneuvib.pneumatics.valve_flow import mass_flow

__all__ = [
    "ChamberDrive",
    "GasSpring",
    "gas_springs",
    "mass_flow",
    "max_force",
    "max_force_amplitude",
    "pneumatics_report",
    "supply_pressure_for",
]
