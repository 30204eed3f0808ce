"""What a DEM engine is asked and what it answers: one periodic cell of a deck point.

A cell is a patch of the deck at one deck point, periodic along and across the deck, on which
particles are dropped as a layer. It is simulated in the deck point's own frame (t along the deck
toward +x, n normal to it, away from it), which moves with the point's first harmonics
u = A cos(ωt + φ) per axis: in that frame every particle feels gravity minus the deck's
acceleration, g − ü, and the deck is a fixed plane, so the cell sees the deck's translation
exactly and, as the particle model, leaves out its rotation (a few milliradians). What the engine
adds to the particle model: soft (Hertz) contacts, rolling with rolling resistance, and
collisions between particles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.deck.particle_model import GRAVITY, DeckHarmonics


@dataclass(frozen=True)
class DemMaterial:
    """The particles and their contacts.

    Attributes:
        diameter: Particle diameter d [m].
        density: Particle density [kg/m³].
        friction: Coulomb μ, particle–particle and particle–deck [-].
        restitution: Normal coefficient of restitution e [-] (the engine needs e > 0).
        youngs_modulus: Young's modulus E [Pa].
        poisson_ratio: Poisson's ratio ν [-].
        rolling_friction: The rolling resistance coefficient μ_r (torque μ_r R F_n) [-].
    """

    diameter: float
    density: float
    friction: float
    restitution: float
    youngs_modulus: float
    poisson_ratio: float
    rolling_friction: float

    @property
    def mass(self) -> float:
        """One particle's mass [kg]."""
        return self.density * math.pi * self.diameter**3 / 6.0


@dataclass(frozen=True)
class DemCell:
    """One deck point's periodic cell.

    Attributes:
        position: The deck point's coordinate s [m].
        harmonics: Its motion in the deck frame.
        material: The particles.
        particles: Particles in the cell, on a simple-cubic lattice of ``(side / lattice)²`` a layer.
        side: The cell's side along and across the deck [m].
        lattice: The lattice's spacing the particles are dropped from [m].
        periods: Drive periods simulated.
        step: The engine's time step [s].
        aperture: A square-mesh deck's clear opening w [m]; 0 for a plain deck.
        wire: Its wire diameter c [m] (the cell's side a whole number of pitches w + c).
        sizes: The size classes' diameters [m], one particle type each; empty for the material's one size.
        fractions: Each class's share of the particles by number [-] (summing to 1).
    """

    position: float
    harmonics: DeckHarmonics
    material: DemMaterial
    particles: int
    side: float
    periods: int
    step: float
    lattice: float = 0.0
    aperture: float = 0.0
    wire: float = 0.0
    sizes: tuple = ()
    fractions: tuple = ()

    @property
    def diameters(self) -> tuple:
        """Each particle type's diameter [m]."""
        return tuple(self.sizes) if self.sizes else (self.material.diameter,)

    @property
    def gravity(self) -> tuple[float, float]:
        """Gravity in the deck frame (g_t, g_n) [m/s²]."""
        return -GRAVITY * math.sin(self.harmonics.inclination), -GRAVITY * math.cos(self.harmonics.inclination)


@dataclass(frozen=True)
class CellResult:
    """What the engine found in one cell.

    Attributes:
        cell: The cell.
        period_velocities: The particles' mean velocity along the deck in each period, relative
            to the deck [m/s], shape (periods,).
        times: The sample times of the contact force [s], shape (n,).
        force: The particles' force on the deck in the deck frame (t, n), shape (n, 2) [N].
        wall_s: The engine's wall time [s].
        steps: Time steps run.
        passed: Particles that passed the mesh by the run's end (0 on a plain deck).
        passed_by_type: Those of each particle type.
        count_by_type: Each particle type's particles in the cell.
    """

    cell: DemCell
    period_velocities: np.ndarray
    times: np.ndarray
    force: np.ndarray
    wall_s: float
    steps: int
    passed: int = 0
    passed_by_type: tuple = ()
    count_by_type: tuple = ()

    @property
    def passage(self) -> float:
        """The share of the cell's particles that passed the mesh [-]."""
        return self.passed / self.cell.particles

    @property
    def bed_mass(self) -> float:
        """The cell's particles' mass [kg] (each type's count and diameter)."""
        m = self.cell.material
        counts = self.count_by_type or (self.cell.particles,)
        return float(sum(n * m.density * math.pi * d**3 / 6.0 for n, d in zip(counts, self.cell.diameters)))

    @property
    def conveying_velocity(self) -> float:
        """The mean of the period velocities over the second half of the run [m/s]."""
        half = len(self.period_velocities) // 2
        return float(np.mean(self.period_velocities[half:]))

    def force_harmonics(self) -> tuple[np.ndarray, np.ndarray]:
        """(the mean force (t, n) [N], its first harmonic's complex coefficients (t, n), F = Re(C e^{iωt}))
        over the whole periods of the second half of the run."""
        omega = self.cell.harmonics.angular_frequency
        period = 2.0 * math.pi / omega
        half = len(self.period_velocities) // 2
        keep = self.times >= half * period - 1e-12
        times, force = self.times[keep], self.force[keep]
        weights = np.exp(-1j * omega * times)
        return force.mean(axis=0), 2.0 * (force * weights[:, None]).mean(axis=0)


class DemEngine:
    """A DEM engine that runs cells. Subclasses name themselves and implement :meth:`run`."""

    name = "engine"

    def run(self, cell: DemCell, progress: Optional[callable] = None) -> CellResult:
        """Simulate ``cell``; ``progress(fraction)`` may report how far it is [0, 1]."""
        raise NotImplementedError
