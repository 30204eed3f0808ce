"""The bed along the deck by DEM: a periodic cell at each deck point of a window, one engine run a
cell, and what they give: the conveying velocity profile, the bed's depth and the load on the deck.

Each cell (:mod:`dem_engine`) is a patch of the deck at its point, periodic along and across the
deck, so a profile of cells samples the deck as the particle model's points do, each in its own
motion. The deck's load is each cell's force per unit area times the deck's area it stands for
(its share of the window's length, across the deck's width), summed into the force on the deck
(deck frame, t along it and n normal to it) and its moment about y at the platform's origin.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from pneuvib.deck.deck_motion import deck_motion, deck_positions
from pneuvib.deck.surface_motion import deck_frame, surface_harmonics
from pneuvib.deck.particle_model import GRAVITY
from pneuvib.dem.dem_engine import CellResult, DemCell, DemEngine, DemMaterial
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.exceptions import InputError
from pneuvib.model.mobility import moves_in_plane, world_poses
from pneuvib.progress import Progress, ProgressCallback

DEFAULT_PARTICLES = 100  # particles in each cell
DEFAULT_DURATION = 1.0  # [s] of machine time
DEFAULT_POINTS = 5  # cells along the window
SPACING = 3.0  # the layer's lattice spacing in particle diameters: a thin layer, particles apart
DEFAULT_DENSITY = 2650.0  # [kg/m³] a mineral's, without a [feed]
DEFAULT_BULK_DENSITY = 1600.0  # [kg/m³] without a [feed]
CONTACT_STEPS = 25  # time steps per Hertz contact
MIN_RESTITUTION = 0.06  # LIGGGHTS' Hertz model needs e > 0.05
MIN_SIZE = 1e-3  # [m] the finest feed class DEM takes


@dataclass(frozen=True)
class DemProfile:
    """The DEM cells along the deck.

    Attributes:
        engine: The engine's name.
        cells: Each cell's result, in deck order (cells not run when interrupted are missing).
        planned: The cells the run was to have.
        particles: Particles in each cell.
        duration: Machine time simulated in each cell [s].
        deck_width: The deck's width [m].
        deck_height: The deck above the platform's origin [m].
        bulk_density: The bed's bulk density for its depth [kg/m³].
        partial: The run was interrupted: fewer cells than planned.
        axes: The deck frame's axes (t, w, n) in the world at the mean pose, as columns, shape (3, 3).
        inclination: The deck's mounting slope β on the platform [rad].
    """

    engine: str
    cells: tuple[CellResult, ...]
    planned: int
    particles: int
    duration: float
    deck_width: float
    deck_height: float
    bulk_density: float
    partial: bool
    axes: np.ndarray
    inclination: float

    @property
    def positions(self) -> np.ndarray:
        """The cells' deck coordinates s [m]."""
        return np.array([c.cell.position for c in self.cells])

    @property
    def velocities(self) -> np.ndarray:
        """The cells' conveying velocities [m/s], shape (cells,), or (cells, 2) along and across."""
        return np.array([c.conveying_velocity for c in self.cells])

    def bed_depth(self, result: CellResult) -> float:
        """A cell's bed depth, its particles' mass per area over the bulk density [m]."""
        return result.bed_mass / (result.cell.side**2 * self.bulk_density)

    def passage(self) -> Optional[list]:
        """With a perforated deck, the share of each size's particles that passed the mesh over the
        cells, [{size [m], fraction [-]}] (one size: the material's); None on a plain deck."""
        if not self.cells or not self.cells[0].cell.aperture:
            return None
        found = []
        for t, size in enumerate(self.cells[0].cell.diameters):
            passed = sum(result.passed_by_type[t] for result in self.cells if result.passed_by_type)
            total = sum(result.count_by_type[t] for result in self.cells if result.count_by_type)
            found.append({"size": size, "fraction": passed / total if total else None, "particles": total})
        return found

    @property
    def mean_conveying_velocity(self):
        """The length-weighted mean over the cells [m/s] (the one cell's, for one): a number, or
        (along, across) where the cells move across too; None for none."""
        if not self.cells:
            return None
        s, v = self.positions, self.velocities
        mean = v[0] if len(s) == 1 else np.trapezoid(v, s, axis=0) / (s[-1] - s[0])
        return np.asarray(mean).tolist() if self.across else float(mean)

    def spans(self) -> np.ndarray:
        """The deck length each cell stands for [m] (halfway to its neighbours; the window's own for one)."""
        s = self.positions
        if len(s) == 1:
            return np.array([self.cells[0].cell.side])
        edges = np.r_[s[0], (s[1:] + s[:-1]) / 2.0, s[-1]]
        return np.diff(edges)

    def shares(self) -> list[tuple[CellResult, float]]:
        """Each cell with the deck's area it stands for over its own (its span across the deck's width)."""
        return [(result, span * self.deck_width / result.cell.side**2) for result, span in zip(self.cells, self.spans())]

    @property
    def across(self) -> bool:
        """Whether the cells move across the deck too (a spatial deck's)."""
        return bool(self.cells) and self.cells[0].cell.across

    def _loads(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The bed's load summed over the cells, scaled to the deck, as mean and first-harmonic
        coefficients: in the deck frame ((t, n), or (t, w, n) where the cells move across too) and
        as the wrench on the platform (force, moment about its origin; world axes), shape (6,) each.

        Each cell stands on the deck's centre line at s along it, at (s + h sin β, 0, h cos β) from
        the platform's origin in the deck frame (h the deck's height above it, β its mounting slope),
        the frame's axes those at the mean pose (``axes``)."""
        size = 3 if self.across else 2
        deck_mean, deck_first = np.zeros(size), np.zeros(size, dtype=complex)
        platform_mean, platform_first = np.zeros(6), np.zeros(6, dtype=complex)
        axes = self.axes if self.across else self.axes[:, [0, 2]]
        height, beta = self.deck_height, self.inclination
        for result, scale in self.shares():
            point = self.axes @ np.array([result.cell.position + height * math.sin(beta), 0.0, height * math.cos(beta)])
            mean, first = (f * scale for f in result.force_harmonics())
            deck_mean, deck_first = deck_mean + mean, deck_first + first
            for total, f in ((platform_mean, mean), (platform_first, first)):
                force = axes @ f
                total += np.r_[force, np.cross(point, force)]
        return deck_mean, deck_first, platform_mean, platform_first

    def platform_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """The bed's load on the platform: its force [N] and its moment about the platform's origin
        [N m], stacked (6,) (on a planar deck the force in the x–z plane and the moment about y), as
        (mean, first-harmonic complex coefficients), W(t) = mean + Re(C e^{iωt})."""
        _, _, mean, first = self._loads()
        return mean, first

    def deck_load(self) -> dict:
        """The bed's load on the deck: force in the deck frame [N] and moment at the platform's origin
        [N m], each as its mean and its first harmonic's amplitude and phase (F = mean + A cos(ωt + φ)):
        on a planar deck the force (t, n) and the moment about y, on a spatial one the force (t, w, n)
        and the moment's vector (world axes)."""
        force_mean, force_first, platform_mean, platform_first = self._loads()
        turn = slice(3, 6) if self.across else 4  # the moment's vector, or its component about y
        first = platform_first[turn]
        moment = {"mean": platform_mean[turn].tolist(), "amplitude": np.abs(first).tolist(), "phase": np.angle(first).tolist()}
        return {
            "force": {
                "mean": force_mean.tolist(),
                "amplitude": np.abs(force_first).tolist(),
                "phase": np.angle(force_first).tolist(),
                "components": ["t", "w", "n"] if self.across else ["t", "n"],
            },
            "moment": moment,
        }

    @property
    def depths(self) -> np.ndarray:
        """The cells' bed depths [m]."""
        return np.array([self.bed_depth(result) for result in self.cells])

    def bed_lumps(self) -> list[tuple[float, float, float]]:
        """The bed as lumps along the deck: (deck coordinate s [m], mass over the deck's area the cell
        stands for [kg], bed depth [m]) a cell."""
        return [(result.cell.position, result.bed_mass * scale, self.bed_depth(result)) for result, scale in self.shares()]

    def bed_weight(self) -> float:
        """The bed's weight on the deck, the cells' particles scaled to the deck [N]."""
        return float(sum(result.bed_mass * scale for result, scale in self.shares()) * GRAVITY)


def dem_material(machine) -> DemMaterial:
    """The machine's ``[material]`` (and ``[feed]``'s particle density) as the DEM's particles.

    Warns:
        UserWarning: ``material.restitution`` below the engine's least, ``MIN_RESTITUTION``, which the
            DEM then takes (its Hertz model's damping needs e > 0.05).
    """
    material, feed = machine.material, getattr(machine, "feed", None)
    restitution = material.restitution
    if restitution < MIN_RESTITUTION:
        warnings.warn(
            f"material.restitution = {restitution:g} is below the DEM engine's least, {MIN_RESTITUTION:g} (its Hertz damping "
            f"needs e > 0.05): the DEM runs with e = {MIN_RESTITUTION:g}",
            stacklevel=2,
        )
        restitution = MIN_RESTITUTION
    return DemMaterial(
        diameter=material.particle_size,
        density=DEFAULT_DENSITY if feed is None else feed.particle_density,
        friction=material.friction,
        restitution=restitution,
        youngs_modulus=material.youngs_modulus,
        poisson_ratio=material.poisson_ratio,
        rolling_friction=material.rolling_friction,
    )


def feed_classes(machine) -> tuple[tuple, tuple]:
    """(diameters [m], number fractions [-]) of the ``[feed]``'s size classes from ``MIN_SIZE`` up, each
    class one particle type, by number in proportion to its mass share over d³; ((), ()) without a
    ``[feed]``. Finer classes are left out: they would set a time step some times shorter, and on a
    mesh they pass at once.

    Raises:
        InputError: No class of ``MIN_SIZE`` or more.
    """
    if machine.feed is None:
        return (), ()
    from pneuvib.deck.screening import SizeClasses

    classes = SizeClasses.of(machine.feed)
    keep = (classes.sizes >= MIN_SIZE) & (classes.shares > 0.0)
    if not keep.any():
        raise InputError("feed.sizes", list(machine.feed.sizes), f"a size class of {MIN_SIZE * 1e3:g} mm or more for DEM")
    numbers = classes.shares[keep] / classes.sizes[keep] ** 3
    return tuple(float(d) for d in classes.sizes[keep]), tuple(float(x) for x in numbers / numbers.sum())


def contact_step(material: DemMaterial, speed: float) -> float:
    """A time step of 1/``CONTACT_STEPS`` of the Hertz contact time of two particles meeting at ``speed``
    [m/s]: t_c = 2.87 (m*² / (R* E*² v))^(1/5) with m* = m/2, R* = R/2, E* = E / (2 (1 − ν²)) [s]."""
    mass, radius = material.mass / 2.0, material.diameter / 4.0
    modulus = material.youngs_modulus / (2.0 * (1.0 - material.poisson_ratio**2))
    return 2.87 * (mass**2 / (radius * modulus**2 * max(speed, 0.05))) ** 0.2 / CONTACT_STEPS


def dem_profile(
    machine,
    period: PlatformPeriod,
    engine: DemEngine,
    *,
    particles: int = DEFAULT_PARTICLES,
    duration: float = DEFAULT_DURATION,
    window: Optional[tuple[float, float]] = None,
    points: int = DEFAULT_POINTS,
    cell: Optional[float] = None,
    progress: Optional[ProgressCallback] = None,
) -> DemProfile:
    """The bed along the deck (or its ``window`` (LO, HI) of deck coordinates [m]) by DEM, at ``points``
    cells of ``particles`` each for ``duration`` of machine time, in the machine's steady ``period``.
    ``cell`` is the cells' side [m]: None takes a thin layer's, the particles ``SPACING`` diameters
    apart in one layer; a side given stacks the particles in as many layers as they need (a bed, at
    least 1.2 diameters apart as they drop). With a ``[screen]`` the deck is its square mesh (the
    cell a whole number of pitches), and the particles that fall through it have passed.
    Interrupted, it returns the cells it finished, marked ``partial``.

    Raises:
        InputError: Particles, duration, points or the window out of range.
        ComputationError: The engine failed (its own last error line).
    """
    if not (isinstance(particles, int) and particles >= 1):
        raise InputError("particles", particles, "an integer >= 1")
    if not (math.isfinite(duration) and duration > 0.0):
        raise InputError("duration", duration, "a time > 0 [s]")
    if not (isinstance(points, int) and points >= 1):
        raise InputError("points", points, "an integer >= 1")
    half = machine.deck_length / 2.0
    low, high = (-half, half) if window is None else window
    if not (-half <= low <= high <= half):
        raise InputError("window", f"{low}:{high}", f"LO:HI with -{half:g} <= LO <= HI <= {half:g} [m] (the deck)")
    if window is None:
        positions = deck_positions(machine, points)
    else:
        positions = np.array([(low + high) / 2.0]) if points == 1 else np.linspace(low, high, points)
    harmonics = deck_harmonics(machine, period, positions)
    world = world_poses(machine, period.poses)
    material = dem_material(machine)
    sizes, fractions = feed_classes(machine)
    if sizes:  # the feed's size classes: the lattice for the largest, the time step for the smallest
        material = replace(material, diameter=max(sizes))
    frequency = period.angular_frequency / (2.0 * math.pi)
    periods = max(2, int(math.ceil(duration * frequency)))
    if cell is None:
        side, lattice = SPACING * material.diameter * math.ceil(math.sqrt(particles)), SPACING * material.diameter
    else:
        if not (math.isfinite(cell) and cell >= 3.0 * material.diameter):
            raise InputError("cell", cell, f"a side of at least 3 particle diameters, {3 * material.diameter:g} m [m]")
        across = max(1, min(math.ceil(math.sqrt(particles)), int(cell / (1.2 * material.diameter))))
        side, lattice = cell, cell / across
    aperture = wire = 0.0
    if machine.screen is not None:  # the deck perforated: the cell a whole number of mesh pitches, at least two
        aperture, wire = machine.screen.aperture, machine.screen.wire_diameter
        pitch = aperture + wire
        side = pitch * max(2, math.ceil(side / pitch - 1e-9))
        lattice = side / max(1, min(math.ceil(math.sqrt(particles)), int(side / (1.2 * material.diameter))))
    per_layer = round(side / lattice) ** 2
    count = per_layer * math.ceil(particles / per_layer)
    results = []
    partial = False
    for index, (position, h) in enumerate(zip(positions, harmonics)):
        patch = DemCell(float(position), h, material, count, side, periods, 0.0, lattice, aperture, wire, sizes, fractions)
        smallest = replace(material, diameter=min(sizes)) if sizes else material
        patch = replace(patch, step=min(contact_step(smallest, 2.0 * patch.speed), 2.0 * math.pi / h.angular_frequency / 500.0))
        try:
            results.append(engine.run(patch))
        except KeyboardInterrupt:  # Ctrl-C, or the latched signal (Interrupted) of the command line
            partial = True
            break
        if progress is not None:
            found = results[-1]
            progress(
                Progress(
                    index + 1,
                    len(positions),
                    "deck cells",
                    {
                        "s": f"{patch.position:+.3f} m",
                        "v": f"{np.ravel(found.conveying_velocity)[0] * 1e3:.2f} mm/s",
                        "engine": f"{found.wall_s:.1f} s",
                    },
                )
            )
    bulk = DEFAULT_BULK_DENSITY if machine.feed is None else machine.feed.bulk_density
    return DemProfile(
        engine.name,
        tuple(results),
        len(positions),
        count,
        periods / frequency,
        machine.deck_width,
        machine.deck_height,
        bulk,
        partial,
        deck_frame(machine, world[:, 3:].mean(axis=0)),
        machine.deck.inclination,
    )


def deck_harmonics(machine, period: PlatformPeriod, positions: np.ndarray) -> list:
    """The motion of the deck points at ``positions`` s [m] on the deck's centre line: a deck in the
    x–z plane's along and normal to it (:func:`~pneuvib.deck.deck_motion.deck_motion`), another's
    along, across and normal to it (:func:`~pneuvib.deck.surface_motion.surface_harmonics`)."""
    if moves_in_plane(machine):
        return [point.harmonics for point in deck_motion(machine, period, positions)]
    on_line = np.column_stack([positions, np.zeros(len(positions))])
    return surface_harmonics(machine, period.poses, period.angular_frequency, on_line)
