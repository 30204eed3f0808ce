"""The design parameters p: the drive and support values that every dynamics route takes as inputs.

p = (F0 [N], Δφ [rad], k [N/m], c [N s/m], ω [rad/s]), in this order wherever
a route handles it as a vector (the reduced dynamics, the periodic orbit, the
linear model, the optimiser). Designs that differ only in p share one
geometry, and so one model.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from pneuvib.machine.parameters import Machine

NAMES = ("force_amplitude", "phase_offset", "stiffness", "damping", "angular_frequency")
# each entry's index in a design vector p, to read it by name: p[OMEGA] is ω
FORCE_AMPLITUDE, PHASE_OFFSET, STIFFNESS, DAMPING, OMEGA = range(len(NAMES))
UNITS = ("N", "rad", "N/m", "N s/m", "rad/s")
# Where each parameter lives in a machine file (ω is set through drive.frequency = ω / 2π).
MACHINE_KEYS = ("drive.force_amplitude", "drive.phase_offset", "supports.stiffness", "supports.damping", "drive.frequency")


@dataclass(frozen=True)
class DesignParameters:
    """One design's drive and support values.

    Attributes:
        force_amplitude: F0 of the actuators' F0 (sin(ωt − φ) + 1) [N].
        phase_offset: Δφ, the lag of the lagging actuator [rad].
        stiffness: k of every leg whose charge pressure does not fix its own [N/m].
        damping: c of every leg [N s/m].
        angular_frequency: ω = 2π f of the drive [rad/s].
    """

    force_amplitude: float
    phase_offset: float
    stiffness: float
    damping: float
    angular_frequency: float

    @classmethod
    def from_machine(cls, machine: Machine) -> "DesignParameters":
        """The machine's nominal design."""
        return cls(
            force_amplitude=machine.drive.force_amplitude,
            phase_offset=machine.drive.phase_offset,
            stiffness=machine.supports.stiffness,
            damping=machine.supports.damping,
            angular_frequency=machine.drive.angular_frequency,
        )

    @classmethod
    def from_vector(cls, vector: Sequence[float]) -> "DesignParameters":
        """From p = (F0, Δφ, k, c, ω)."""
        return cls(*map(float, vector))

    def to_vector(self) -> np.ndarray:
        """p = (F0, Δφ, k, c, ω), shape (5,)."""
        return np.array([getattr(self, name) for name in NAMES], dtype=float)

    def to_overrides(self) -> dict:
        """Dotted machine keys → values that give a machine this design (ω as drive.frequency [Hz])."""
        values = self.to_vector()
        values[4] = values[4] / (2.0 * math.pi)
        return dict(zip(MACHINE_KEYS, map(float, values)))

    def replace(self, **changes) -> "DesignParameters":
        """A copy with some values changed."""
        return dataclasses.replace(self, **changes)

    @property
    def period(self) -> float:
        """Drive period 2π/ω [s]."""
        return 2.0 * math.pi / self.angular_frequency


def nominal_vector(machine: Machine) -> np.ndarray:
    """The machine's p = (F0, Δφ, k, c, ω) as a vector."""
    return DesignParameters.from_machine(machine).to_vector()


def with_design(machine: Machine, design: DesignParameters) -> Machine:
    """The machine with its design parameters set to ``design``."""
    return machine.with_overrides(design.to_overrides())


def with_design_values(machine: Machine, values: dict) -> Machine:
    """The machine with some design parameters set by their machine keys (``MACHINE_KEYS`` only,
    ``drive.frequency`` in Hz), without validating it again: for a sweep whose ranges of these keys
    were validated once (each value lies between two validated ones, and each key's check is a range).

    Raises:
        InputError: A key that is not a design parameter's.
    """
    from pneuvib.exceptions import InputError

    drive, supports = {}, {}
    for key, value in values.items():
        if key not in MACHINE_KEYS:
            raise InputError("design key", key, "one of " + ", ".join(MACHINE_KEYS))
        section, name = key.split(".")
        (drive if section == "drive" else supports)[name] = float(value)
    return dataclasses.replace(
        machine, drive=dataclasses.replace(machine.drive, **drive), supports=dataclasses.replace(machine.supports, **supports)
    )


def design_vectors(machine: Machine, designs: Sequence[dict]) -> np.ndarray:
    """p = (F0, Δφ, k, c, ω) of the machine with each design's values set by their machine keys
    (``MACHINE_KEYS`` only, ``drive.frequency`` in Hz), shape (n, 5): :func:`with_design_values`
    without a machine per design.

    Raises:
        InputError: A key that is not a design parameter's.
    """
    from pneuvib.exceptions import InputError

    vectors = np.tile(nominal_vector(machine), (len(designs), 1))
    for row, values in zip(vectors, designs):
        for key, value in values.items():
            if key not in MACHINE_KEYS:
                raise InputError("design key", key, "one of " + ", ".join(MACHINE_KEYS))
            index = MACHINE_KEYS.index(key)
            row[index] = 2.0 * math.pi * float(value) if index == 4 else float(value)
    return vectors


def geometry_of(machine: Machine) -> Machine:
    """The machine with its design parameters set to fixed values: designs with equal geometries
    (and so one model) map to equal machines."""
    return dataclasses.replace(
        machine,
        drive=dataclasses.replace(machine.drive, force_amplitude=0.0, phase_offset=0.0, frequency=1.0),
        supports=dataclasses.replace(machine.supports, stiffness=1.0, damping=0.0),
    )
