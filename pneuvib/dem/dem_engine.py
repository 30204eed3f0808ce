"""What a DEM engine is asked and what it answers: a periodic cell of a deck point, or a strip of the deck.

A cell is a patch of the deck at one deck point, periodic along and across the deck, on which
particles are dropped as a layer. It is simulated in the deck point's own frame (t along the deck
toward +x, n normal to it, away from it), which moves with the point's first harmonics
u = A cos(ωt + φ) per axis: in that frame every particle feels gravity minus the deck's
acceleration, g − ü, and the deck is a fixed plane, so the cell sees the deck's translation
exactly and, as the particle model, leaves out its rotation (a few milliradians). What the engine
adds to the particle model: soft (Hertz) contacts, rolling with rolling resistance, and
collisions between particles.

A strip (:class:`DemStrip`) is a length of the deck, periodic across its width, fed at one end or
laid with a layer, in an inertial frame fixed at the deck's mean pose: the deck moves in it as a
rigid body, translation and rotation, as the steady state has it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional, Union

import numpy as np

from pneuvib.deck.particle_model import GRAVITY, DeckHarmonics
from pneuvib.deck.surface_particle_model import SurfaceHarmonics
from pneuvib.ellipse.harmonics import fourier, series_at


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
        position: The deck point's coordinate s [m] (on the deck's centre line).
        harmonics: Its motion in the deck frame: a planar deck's along and normal to it
            (:class:`~pneuvib.deck.particle_model.DeckHarmonics`), or a spatial deck's along,
            across and normal to it (:class:`~pneuvib.deck.surface_particle_model.SurfaceHarmonics`).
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
    harmonics: Union[DeckHarmonics, SurfaceHarmonics]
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
    def across(self) -> bool:
        """Whether the deck point moves, or gravity pulls, across the deck too (a spatial deck's):
        the cell then reports the particles' velocity and their force across it as well."""
        return isinstance(self.harmonics, SurfaceHarmonics)

    @property
    def axes(self) -> tuple[tuple[float, float], ...]:
        """The deck point's motion u = A cos(ωt + φ) along t (along the deck), w (across it) and n
        (normal to it), as (A [m], φ [rad]) per axis."""
        h = self.harmonics
        if self.across:
            return tuple((float(abs(c)), float(np.angle(c))) for c in h.coefficients)
        return (h.tangential_amplitude, h.tangential_phase), (0.0, 0.0), (h.normal_amplitude, h.normal_phase)

    @property
    def gravity(self) -> tuple[float, float, float]:
        """Gravity in the deck frame (g_t, g_w, g_n) [m/s²]."""
        if self.across:
            return tuple(float(g) for g in self.harmonics.gravity)
        return -GRAVITY * math.sin(self.harmonics.inclination), 0.0, -GRAVITY * math.cos(self.harmonics.inclination)

    @property
    def speed(self) -> float:
        """The deck point's largest velocity amplitude, max A ω [m/s]."""
        return max(amplitude for amplitude, _ in self.axes) * self.harmonics.angular_frequency


@dataclass(frozen=True)
class CellResult:
    """What the engine found in one cell.

    Attributes:
        cell: The cell.
        period_velocities: The particles' mean velocity along the deck in each period, relative
            to the deck [m/s], shape (periods,); a cell that moves ``across`` too, along and across
            it, shape (periods, 2).
        times: The sample times of the contact force [s], shape (n,).
        force: The particles' force on the deck in the deck frame (t, n), shape (n, 2) [N]; (t, w, n)
            where the cell moves across too, shape (n, 3).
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
    def conveying_velocity(self):
        """The mean of the period velocities over the second half of the run [m/s]: a number, or
        (along, across) where the cell moves across too."""
        half = len(self.period_velocities) // 2
        mean = np.mean(self.period_velocities[half:], axis=0)
        return mean.tolist() if self.cell.across else float(mean)

    def force_harmonics(self) -> tuple[np.ndarray, np.ndarray]:
        """(the mean force [N], its first harmonic's complex coefficients, F = Re(C e^{iωt})) in the
        deck frame, (t, n) or (t, w, n) as :attr:`force`, over the whole periods of the second half of the run."""
        omega = self.cell.harmonics.angular_frequency
        period = 2.0 * math.pi / omega
        half = len(self.period_velocities) // 2
        keep = self.times >= half * period - 1e-12
        times, force = self.times[keep], self.force[keep]
        weights = np.exp(-1j * omega * times)
        return force.mean(axis=0), 2.0 * (force * weights[:, None]).mean(axis=0)


@dataclass(frozen=True)
class DemStrip:
    """A strip of the deck, periodic across its width, fed at one end at a rate or laid with a layer.

    The strip's frame is inertial, fixed at the deck's mean pose: x along the deck (x = s, the deck
    coordinate), y across it, z normal to it, away from it; gravity is projected on it. The deck
    moves in it as a rigid body: its point (s, w, 0) is at c(t) + Q(t) (s, w, 0) at time t, from the
    steady state's samples. An engine may simulate it in the deck's own frame (with that frame's
    body forces) and report in the strip's. A back wall stands at the feed end; the particles
    that leave the other end are the overs, those that fall through a mesh have passed.

    Attributes:
        low: The strip's lower end, deck coordinate [m].
        high: Its upper end [m].
        width: Its width across the deck [m] (a whole number of mesh pitches with a screen).
        material: The particles (``material.diameter`` the largest class's).
        times: One steady period's sample times, uniform, endpoint excluded [s], shape (n,).
        centre: The deck centre's position c at those times [m], shape (n, 3).
        rotation: The deck's rotation Q at those times, shape (n, 3, 3).
        angular_frequency: ω [rad/s].
        gravity: Gravity in the strip's frame [m/s²], shape (3,).
        periods: Drive periods simulated.
        step: The engine's time step [s].
        feed_end: -1: fed at ``low``, the overs leave at ``high``; +1: the other way round.
        feed_rate: The mass flow fed onto the strip [kg/s]; 0 lays a layer instead.
        particles: The layer's particles; with a feed, the most fed (0: no limit).
        lattice: The layer's lattice spacing [m].
        bins: Bins along the strip for the profile.
        aperture: A square-mesh deck's clear opening w [m]; 0 for a plain deck.
        wire: Its wire diameter c [m].
        sizes: The size classes' diameters [m], one particle type each; empty for the material's one size.
        fractions: Each class's share of the particles by number [-] (summing to 1).
        frames: Snapshots of the particles a period for playback (0: none).
    """

    low: float
    high: float
    width: float
    material: DemMaterial
    times: np.ndarray
    centre: np.ndarray
    rotation: np.ndarray
    angular_frequency: float
    gravity: np.ndarray
    periods: int
    step: float
    feed_end: int = -1
    feed_rate: float = 0.0
    particles: int = 0
    lattice: float = 0.0
    bins: int = 10
    aperture: float = 0.0
    wire: float = 0.0
    sizes: tuple = ()
    fractions: tuple = ()
    frames: int = 0

    @property
    def diameters(self) -> tuple:
        """Each particle type's diameter [m]."""
        return tuple(self.sizes) if self.sizes else (self.material.diameter,)

    @property
    def number_fractions(self) -> tuple:
        """Each particle type's share by number [-]."""
        return tuple(self.fractions) if self.sizes else (1.0,)

    @property
    def mass_shares(self) -> np.ndarray:
        """Each particle type's share by mass [-]."""
        mass = np.asarray(self.number_fractions) * np.asarray(self.diameters) ** 3
        return mass / mass.sum()

    def motion_at(self, times) -> tuple[np.ndarray, np.ndarray]:
        """(c (k, 3) [m], Q (k, 3, 3)) at ``times`` (k,) [s], from the Fourier series of the samples."""
        omega = self.angular_frequency
        centre = series_at(*fourier(self.times, self.centre, omega), omega, times)
        rotation = series_at(*fourier(self.times, self.rotation.reshape(-1, 9), omega), omega, times)
        return centre, rotation.reshape(-1, 3, 3)


@dataclass(frozen=True)
class StripResult:
    """What the engine found on a strip.

    Attributes:
        strip: The strip.
        edges: The profile's bin edges along the deck [m], shape (bins + 1,).
        period_velocities: The particles' mean velocity along the deck, relative to it, in each bin
            over each period [m/s], shape (periods, bins) (NaN where a bin held none).
        period_masses: The particles' mass in each bin, averaged over each period [kg], shape (periods, bins).
        times: The sample times of the deck's load [s], shape (n,).
        force: The particles' force on the deck, strip frame [N], shape (n, 3).
        torque: Their moment on the deck about its centre c(t), strip frame [N m], shape (n, 3).
        wall_s: The engine's wall time [s].
        steps: Time steps run.
        fed_by_type: Each particle type's particles fed or laid.
        passed_by_type: Those that passed the mesh.
        discharged_by_type: Those that left over the discharge end (the overs).
        frame_times: The snapshots' times [s], shape (f,).
        frames: Each snapshot's particles as rows (id, type, s, w, n), positions in the deck's own frame
            (along, across and normal to it, from its centre) [m], a list of (m, 5) arrays.
        partial: The run was interrupted: the periods it finished.
    """

    strip: DemStrip
    edges: np.ndarray
    period_velocities: np.ndarray
    period_masses: np.ndarray
    times: np.ndarray
    force: np.ndarray
    torque: np.ndarray
    wall_s: float
    steps: int
    fed_by_type: tuple
    passed_by_type: tuple
    discharged_by_type: tuple
    frame_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    frames: list = field(default_factory=list)
    partial: bool = False

    def load_harmonics(self) -> tuple[np.ndarray, np.ndarray]:
        """(the mean of (force, torque) stacked, shape (6,), its first harmonic's complex coefficients,
        L = mean + Re(C e^{iωt})), over the whole periods of the second half of the run."""
        omega = self.strip.angular_frequency
        period = 2.0 * math.pi / omega
        keep = self.times >= (self.strip.periods // 2) * period - 1e-12
        times, load = self.times[keep], np.hstack([self.force, self.torque])[keep]
        return load.mean(axis=0), 2.0 * (load * np.exp(-1j * omega * times)[:, None]).mean(axis=0)

    def steady_profile(self) -> tuple[np.ndarray, np.ndarray]:
        """(the bins' velocity along the deck [m/s], their mass [kg]) over the second half of the
        run's periods, the velocity weighted by the mass present (NaN in a bin that held none)."""
        half = self.strip.periods // 2
        velocities, masses = self.period_velocities[half:], self.period_masses[half:]
        held = masses.sum(axis=0)
        weighted = np.where(masses > 0.0, np.nan_to_num(velocities) * masses, 0.0).sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(held > 0.0, weighted / held, np.nan), masses.mean(axis=0)


class DemEngine:
    """A DEM engine that runs cells. Subclasses name themselves and implement :meth:`run`."""

    name = "engine"

    def run(self, cell: DemCell, progress: Optional[callable] = None) -> CellResult:
        """Simulate ``cell``; ``progress(fraction)`` may report how far it is [0, 1]."""
        raise NotImplementedError

    def run_strip(self, strip: DemStrip, progress: Optional[callable] = None) -> StripResult:
        """Simulate ``strip``; ``progress(fraction)`` may report how far it is [0, 1]."""
        raise NotImplementedError
