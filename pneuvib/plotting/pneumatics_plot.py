"""Plots of the pneumatic design data: pressure ↔ stiffness, force–stroke, supply limit."""

from __future__ import annotations

from pathlib import Path
from typing import Union

import numpy as np

from pneuvib.machine.parameters import Machine
from pneuvib.plotting.figure_file import new_figure, save_figure
from pneuvib.pneumatics.actuator_supply import max_force
from pneuvib.pneumatics.report import gas_springs

BAR = 1e5  # [Pa]


def pneumatics_figure(machine: Machine):
    """Three panels: stiffness against charge pressure, force against stroke, F_max against supply."""
    figure = new_figure(figsize=(13, 4.2))
    axes = figure.subplots(1, 3)
    springs = gas_springs(machine)
    atmosphere = machine.pneumatics.atmospheric_pressure
    shown = {}
    for name, spring in springs.items():
        shown.setdefault(round(spring.cap_area, 12), (name, spring))  # one curve per bore
    for name, spring in shown.values():
        low, high = spring.pressure_range
        pressures = np.linspace(low, high, 100)
        stiffness = [spring.charged(p).stiffness for p in pressures]
        bore = 2e3 * np.sqrt(spring.cap_area / np.pi)
        axes[0].plot((pressures - atmosphere) / BAR, np.array(stiffness) / 1e3, label=f"Ø{bore:.0f} ({name})")
        axes[0].plot((spring.charge_pressure - atmosphere) / BAR, spring.stiffness / 1e3, "o", color="black")
        strokes = np.linspace(-spring.reference_position + 1e-4, spring.cylinder_stroke - spring.reference_position - 1e-4, 200)
        axes[1].plot(strokes * 1e3, spring.force(strokes), label=f"gas, Ø{bore:.0f}")
        axes[1].plot(strokes * 1e3, -spring.stiffness * strokes, ":", color="0.4")
    axes[0].axhline(machine.supports.stiffness / 1e3, color="0.5", lw=0.8, ls="--")
    axes[0].set_xlabel("cap-side charge pressure [bar gauge]")
    axes[0].set_ylabel("small-signal stiffness [N/mm]")
    axes[0].set_title(f"n = {machine.pneumatics.polytropic_index:g}; dots: the machine's charge")
    axes[1].set_xlabel("stroke [mm]")
    axes[1].set_ylabel("spring force, lengthening [N]")
    axes[1].set_title("force–stroke (dotted: linear at the same k)")
    actuator = next(leg for leg in machine.legs if leg.is_actuator)
    supply = np.linspace(0.0, 12.0, 50) * BAR
    limit = supply * actuator.piston_area
    axes[2].plot(supply / BAR, limit, label=f"F_max = p_supply A1 (Ø{actuator.bore * 1e3:.0f})")
    axes[2].plot(supply / BAR, limit / 2, label="largest F0 (peak 2 F0 = F_max)")
    axes[2].axvline(machine.pneumatics.supply_pressure / BAR, color="0.5", ls="--", lw=0.8)
    axes[2].axhspan(600, 850, color="tab:red", alpha=0.15, label="paper's F0 600–850 N")
    axes[2].plot(machine.pneumatics.supply_pressure / BAR, max_force(machine, actuator), "o", color="black")
    axes[2].set_xlabel("supply pressure [bar gauge]")
    axes[2].set_ylabel("force [N]")
    axes[2].set_title("actuator force from the supply")
    for axis in axes:
        axis.grid(True, lw=0.3)
        axis.legend(fontsize="small")
    return figure


def plot_pneumatics(machine: Machine, path: Union[str, Path]) -> Path:
    """Write :func:`pneumatics_figure` to ``path`` atomically."""
    return save_figure(pneumatics_figure(machine), path)
