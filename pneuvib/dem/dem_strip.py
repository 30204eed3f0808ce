"""A strip of the deck by DEM: the deck's rigid motion from the steady state, the feed at its rate or
a settled layer, and what comes out: the velocity and depth along the deck, the passage per size
class, the overs and the load on the deck.

The strip (:class:`DemStrip`) is a length of the deck (the whole deck, or a window of it), periodic
across its width, in an inertial frame fixed at the deck's mean pose. The deck's motion is the
platform's, exact from the steady state's pose samples for either mobility: a deck point at
(s, w) of the deck sits in the platform frame at P = (0, 0, h) + M_β (s, w, 0), with M_β the
mounting slope about y, and in the world at p(t) + R(t) P. With F = R̄ M_β the deck frame at the
mean attitude and D̄ = p̄ + R̄ (0, 0, h) the deck centre at the mean pose, the strip's frame is
X = Fᵀ (world − D̄), in which the deck moves as c(t) + Q(t) (s, w, 0), c = Fᵀ (p + R (0, 0, h) − D̄)
and Q = Fᵀ R M_β. A planar machine is one whose rotation turns about y only.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from pneuvib.deck.particle_model import GRAVITY
from pneuvib.dem.dem_engine import DemEngine, DemStrip, StripResult
from pneuvib.dem.dem_profile import DEFAULT_BULK_DENSITY, DEFAULT_DURATION, MIN_SIZE, SPACING, contact_step, dem_material, feed_classes
from pneuvib.exceptions import InputError
from pneuvib.model.mobility import moves_in_plane
from pneuvib.progress import Progress, ProgressCallback

FILLS = ("feed", "layer")
DEFAULT_BINS = 10
STRIP_WIDTH = 6.0  # the default strip width in the largest particle diameters
FRAMES = 16  # snapshots a period for playback, over the run's last periods


def platform_motion(machine, period) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(times [s] (n,), the platform origin's world position p (n, 3) [m], its attitude R (n, 3, 3),
    ω [rad/s]) over one steady period: a planar machine's poses (x, z, γ), the tilt γ lifting +x (a
    turn about −y), or a spatial machine's (x, y, z, rotation vector)."""
    from pneuvib.model.mobility import platform_frames

    position, rotation = platform_frames(machine, period.poses)
    return np.asarray(period.times, dtype=float), position, rotation, float(period.angular_frequency)


def mean_attitude(rotation: np.ndarray) -> np.ndarray:
    """The rotation nearest the attitudes' mean."""
    u, _, vt = np.linalg.svd(rotation.mean(axis=0))
    return u @ vt


def mounting(inclination: float) -> np.ndarray:
    """M_β: the deck's axes (along, across, normal) in the platform frame, as columns."""
    c, s = math.cos(inclination), math.sin(inclination)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


@dataclass(frozen=True)
class StripFrame:
    """The strip's frame in the world.

    Attributes:
        axes: F, the deck's axes (along, across, normal) at the mean attitude, world frame, as columns.
        origin: D̄, the deck centre at the mean pose, world frame [m].
        lever: Fᵀ R̄ (0, 0, h), from the platform's origin to the deck centre, strip frame [m].
    """

    axes: np.ndarray
    origin: np.ndarray
    lever: np.ndarray


def strip_frame(machine, period) -> tuple[StripFrame, np.ndarray, np.ndarray, np.ndarray, float]:
    """(the strip's frame, the times (n,), the deck centre c (n, 3) and rotation Q (n, 3, 3) in it, ω)
    of the machine's steady ``period``."""
    times, position, rotation, omega = platform_motion(machine, period)
    mounted = mounting(machine.deck.inclination)
    height = np.array([0.0, 0.0, machine.deck_height])
    mean = mean_attitude(rotation)
    axes = mean @ mounted
    origin = position.mean(axis=0) + mean @ height
    centre = (position + rotation @ height - origin) @ axes
    turned = np.einsum("ji,njk,kl->nil", axes, rotation, mounted)
    return StripFrame(axes, origin, axes.T @ mean @ height), times, centre, turned, omega


@dataclass(frozen=True)
class StripProfile:
    """The bed on a strip of the deck by DEM.

    Attributes:
        engine: The engine's name.
        result: The engine's result.
        frame: The strip's frame in the world.
        deck_width: The deck's width [m] (the strip's load scales to it).
        bulk_density: The bed's bulk density for its depth [kg/m³].
        fill: "feed" (fed at the feed end at the feed's rate) or "layer" (a layer laid at the start).
    """

    engine: str
    result: StripResult
    frame: StripFrame
    deck_width: float
    bulk_density: float
    fill: str

    @property
    def partial(self) -> bool:
        """The run was interrupted (its finished periods are kept)."""
        return self.result.partial

    @property
    def strip(self) -> DemStrip:
        """The strip simulated."""
        return self.result.strip

    @property
    def duration(self) -> float:
        """Machine time simulated [s]."""
        return self.result.steps * strip_step(self.strip)

    @property
    def particles(self) -> int:
        """Particles fed or laid."""
        return int(sum(self.result.fed_by_type))

    @property
    def positions(self) -> np.ndarray:
        """The bins' centres along the deck [m]."""
        edges = self.result.edges
        return (edges[1:] + edges[:-1]) / 2.0

    def bins(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(velocity along the deck [m/s], mass [kg], bed depth [m]) in each bin over the run's second half."""
        velocity, mass = self.result.steady_profile()
        width = self.result.edges[1] - self.result.edges[0]
        return velocity, mass, mass / (width * self.strip.width * self.bulk_density)

    @property
    def velocities(self) -> np.ndarray:
        """The bins' velocities along the deck [m/s] (NaN where a bin held none)."""
        return self.bins()[0]

    @property
    def depths(self) -> np.ndarray:
        """The bins' bed depths [m]."""
        return self.bins()[2]

    def bed_lumps(self) -> list[tuple[float, float, float]]:
        """The bed as lumps along the deck: (deck coordinate s [m], the bin's mass over the deck's
        width [kg], bed depth [m]) a bin that holds particles."""
        _, mass, depth = self.bins()
        return [(float(s), float(m * self.scale), float(d)) for s, m, d in zip(self.positions, mass, depth) if m > 0.0]

    @property
    def mean_conveying_velocity(self) -> Optional[float]:
        """The mean over the bins that held particles [m/s]; None where none did."""
        velocity, _, _ = self.bins()
        held = np.isfinite(velocity)
        return float(velocity[held].mean()) if held.any() else None

    @property
    def scale(self) -> float:
        """The deck's width over the strip's: the strip's load times this is the deck's."""
        return self.deck_width / self.strip.width

    def passage(self, kinetic: Optional[np.ndarray] = None) -> Optional[list]:
        """With a perforated deck, per size class: ``size`` [m], ``fraction`` passed of those fed [-],
        ``recovery`` passed of those that left the deck (through or over it) [-], and their counts;
        ``kinetic`` beside them, the kinetic model's fraction through the mesh per class; None on a plain deck."""
        if not self.strip.aperture:
            return None
        r = self.result
        found = []
        for t, size in enumerate(self.strip.diameters):
            fed, passed, over = r.fed_by_type[t], r.passed_by_type[t], r.discharged_by_type[t]
            found.append(
                {
                    "size": size,
                    "fraction": passed / fed if fed else None,
                    "recovery": passed / (passed + over) if passed + over else None,
                    "particles": fed,
                    "passed": passed,
                    "discharged": over,
                    "kinetic_fraction": None if kinetic is None else float(kinetic[t]),
                }
            )
        return found

    def _loads(self) -> tuple[np.ndarray, np.ndarray]:
        """The bed's load on the deck scaled to the deck's width: the force and the moment about the
        platform's origin, strip frame, stacked (6,), as (mean, first-harmonic coefficients)."""
        mean, first = self.result.load_harmonics()
        lever = self.frame.lever

        def about_origin(load):
            force, moment = load[:3], load[3:]
            return np.r_[force, moment + np.cross(lever, force)] * self.scale

        return about_origin(mean), about_origin(first)

    def load_series(self) -> tuple[np.ndarray, np.ndarray]:
        """The bed's load on the deck over the run, scaled to the deck's width, at ``result.times``:
        (the force in the strip's frame (t, w, n) [N], the moment about the platform's origin, world
        axes [N m]), each shape (n, 3)."""
        force, torque = self.result.force * self.scale, self.result.torque * self.scale
        moment = (torque + np.cross(self.frame.lever, force)) @ self.frame.axes.T
        return force, moment

    def platform_wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """The bed's load on the platform: its force [N] and moment about the platform's origin [N m],
        world axes, stacked (6,), as (mean, first-harmonic coefficients), W(t) = mean + Re(C e^{iωt})."""
        axes = self.frame.axes
        return tuple(np.r_[axes @ load[:3], axes @ load[3:]] for load in self._loads())

    def deck_load(self) -> dict:
        """The bed's load on the deck: the force in the strip frame (t, w, n) [N] and the moment about
        the platform's origin (world axes) [N m], each as its mean and first harmonic's amplitude and phase
        (L = mean + A cos(ωt + φ)); for a planar machine the force (t, n) and the moment about y."""
        (mean, first) = self._loads()
        world = np.r_[mean[3:] @ self.frame.axes.T], np.r_[first[3:] @ self.frame.axes.T]
        planar = np.allclose(self.strip.rotation[:, 1, [0, 2]], 0.0) and np.allclose(self.strip.centre[:, 1], 0.0)
        picks = [0, 2] if planar else [0, 1, 2]
        force = {
            "mean": mean[:3][picks].tolist(),
            "amplitude": np.abs(first[:3][picks]).tolist(),
            "phase": np.angle(first[:3][picks]).tolist(),
            "components": ["t", "n"] if planar else ["t", "w", "n"],
        }
        if planar:
            moment = {"mean": float(world[0][1]), "amplitude": float(abs(world[1][1])), "phase": float(np.angle(world[1][1]))}
        else:
            moment = {"mean": world[0].tolist(), "amplitude": np.abs(world[1]).tolist(), "phase": np.angle(world[1]).tolist()}
        return {"force": force, "moment": moment}

    def bed_weight(self) -> float:
        """The bed's weight on the deck, the bins' mass over the second half scaled to the deck [N]."""
        _, mass, _ = self.bins()
        return float(mass.sum() * self.scale * GRAVITY)


def strip_step(strip: DemStrip) -> float:
    """The step the engine takes [s] (a whole multiple of steps a period)."""
    from pneuvib.dem.liggghts_cell import steps_per_period

    return steps_per_period(2.0 * math.pi / strip.angular_frequency, strip.step)[1]


def conveying_end(velocities: np.ndarray) -> int:
    """The feed end of a deck whose particle-model velocities are ``velocities``: -1, the low end
    (the material's mean velocity toward +x), or +1."""
    return -1 if float(np.mean(velocities)) >= 0.0 else 1


def dem_strip(
    machine,
    period,
    engine: DemEngine,
    *,
    fill: Optional[str] = None,
    particles: Optional[int] = None,
    duration: float = DEFAULT_DURATION,
    window: Optional[tuple[float, float]] = None,
    width: Optional[float] = None,
    points: int = DEFAULT_BINS,
    feed_end: Optional[int] = None,
    frames: int = 0,
    progress: Optional[ProgressCallback] = None,
) -> StripProfile:
    """A strip of the deck (its ``window`` (LO, HI) of deck coordinates [m], or all of it) by DEM for
    ``duration`` of machine time in the machine's steady ``period``, ``points`` bins along it.

    Args:
        fill: "feed": the ``[feed]``'s size classes of 1 mm and more, fed at the feed end at their
            share of the feed's mass flow over the strip's share of the deck's width (``particles``,
            if given, the most fed); "layer": ``particles`` spheres laid over the strip at the start
            (by default a thin layer, ``SPACING`` diameters apart). None: "feed" with a ``[feed]``, else "layer".
        width: The strip's width [m] (a whole number of mesh pitches with a ``[screen]``); None takes
            ``STRIP_WIDTH`` of the largest diameters.
        feed_end: -1 feeds the low end (the overs leave at the high end), +1 the high end; None
            the end upstream of the particle model's mean conveying velocity over the strip.
        frames: Snapshots a period of the particles over the run's last periods, for playback (0: none).

    Raises:
        InputError: A fill, duration, width, window or count out of range.
        ComputationError: The engine failed (its own last error line).
    """
    feed = getattr(machine, "feed", None)
    screen = getattr(machine, "screen", None)
    fill = ("feed" if feed is not None else "layer") if fill is None else fill
    if fill not in FILLS:
        raise InputError("fill", fill, "one of " + ", ".join(FILLS))
    if fill == "feed" and feed is None:
        raise InputError("fill", fill, "a machine with a [feed] to feed at its rate (or fill = layer)")
    if not (math.isfinite(duration) and duration > 0.0):
        raise InputError("duration", duration, "a time > 0 [s]")
    if not (isinstance(points, int) and points >= 1):
        raise InputError("points", points, "an integer >= 1 (bins along the strip)")
    if feed_end not in (-1, 1, None):
        raise InputError("feed_end", feed_end, "-1 (the low end), +1 (the high end) or None (upstream)")
    if particles is not None and not (isinstance(particles, int) and particles >= 1):
        raise InputError("particles", particles, "an integer >= 1")
    half = machine.deck_length / 2.0
    low, high = (-half, half) if window is None else window
    if not (-half <= low < high <= half):
        raise InputError("window", f"{low}:{high}", f"LO:HI with -{half:g} <= LO < HI <= {half:g} [m] (the deck)")
    material = dem_material(machine)
    sizes, fractions = feed_classes(machine) if feed is not None else ((), ())
    if sizes:  # the largest class sets the geometry, the smallest the time step
        material = replace(material, diameter=max(sizes))
    dmax = material.diameter
    side = STRIP_WIDTH * dmax if width is None else width
    if not (math.isfinite(side) and side >= 3.0 * dmax):
        raise InputError("width", side, f"a width of at least 3 of the largest particle diameters, {3 * dmax:g} m [m]")
    aperture = wire = 0.0
    if screen is not None:
        aperture, wire = screen.aperture, screen.wire_diameter
        pitch = aperture + wire
        side = pitch * max(2, math.ceil(side / pitch - 1e-9))
        high = low + pitch * max(2, math.floor((high - low) / pitch + 1e-9))  # the strip a whole number of pitches long
    if feed_end is None:
        feed_end = conveying_end(model_profile(machine, period, np.linspace(low, high, 5), material)[0])
    frame, times, centre, rotation, omega = strip_frame(machine, period)
    gravity = frame.axes.T @ np.array([0.0, 0.0, -GRAVITY])
    frequency = omega / (2.0 * math.pi)
    periods = max(2, int(math.ceil(duration * frequency)))
    speed = float(np.max(np.linalg.norm(np.gradient(centre, times, axis=0), axis=1))) + omega * float(
        np.max(np.abs(rotation - np.eye(3)))
    ) * max(abs(low), abs(high))
    smallest = replace(material, diameter=min(sizes)) if sizes else material
    step = min(contact_step(smallest, 2.0 * speed + math.sqrt(2.0 * GRAVITY * 10.0 * dmax)), 2.0 * math.pi / omega / 500.0)
    lattice = SPACING * dmax
    if fill == "feed":
        from pneuvib.deck.screening import SizeClasses

        kept = SizeClasses.of(feed)
        taken = float(kept.shares[(kept.sizes >= min(sizes)) & (kept.shares > 0.0)].sum())
        rate = feed.mass_flow * taken * side / machine.deck_width
        limit = 0 if particles is None else particles
    else:
        rate = 0.0
        across = max(1, int(side / lattice))
        limit = particles if particles is not None else max(1, int((high - low) / lattice)) * across
    strip = DemStrip(
        low=float(low),
        high=float(high),
        width=float(side),
        material=material,
        times=times,
        centre=centre,
        rotation=rotation,
        angular_frequency=omega,
        gravity=gravity,
        periods=periods,
        step=step,
        feed_end=feed_end,
        feed_rate=rate,
        particles=int(limit),
        lattice=lattice,
        bins=points,
        aperture=aperture,
        wire=wire,
        sizes=sizes,
        fractions=fractions,
        frames=frames,
    )

    def report(fraction):
        if progress is not None:
            done = int(round(fraction * periods))
            progress(Progress(done, periods, "periods", {"machine time": f"{done / frequency:.2f} s"}))

    result = engine.run_strip(strip, report)
    if not result.partial and fill == "feed" and result.discharged_by_type and sum(result.discharged_by_type) == 0:
        warnings.warn(
            f"nothing left the strip over its discharge end in {periods / frequency:.3g} s: the bed had not crossed it, so the "
            "passage per class counts particles still on the deck; run longer (duration) for the steady screen",
            stacklevel=2,
        )
    bulk = DEFAULT_BULK_DENSITY if feed is None else feed.bulk_density
    return StripProfile(engine.name, result, frame, machine.deck_width, bulk, fill)


def model_profile(machine, period, positions, material) -> tuple[np.ndarray, np.ndarray]:
    """(the particle model's conveying velocity along the deck [m/s], the throw number [-]) at the
    deck coordinates ``positions`` on the deck's centre line, with the DEM's μ and e: the placement
    ensemble of a deck that moves in the x–z plane, the surface model of a spatial one."""
    if not moves_in_plane(machine):
        from pneuvib.deck.surface_motion import surface_profile

        on_line = np.column_stack([positions, np.zeros(len(positions))])
        points = surface_profile(
            replace(machine, material=replace(machine.material, restitution=material.restitution)), period.poses, on_line
        )
        return np.array([p.conveying.conveying_velocity[0] for p in points]), np.array([p.throw_number for p in points])
    from pneuvib.deck.deck_motion import deck_motion
    from pneuvib.deck.particle_model import ParticleModel
    from pneuvib.deck.placement_ensemble import placement_ensemble

    model = ParticleModel(material.friction, material.restitution)
    points = deck_motion(machine, period, np.asarray(positions, dtype=float))
    found = [placement_ensemble(model, p.harmonics).conveying_velocity for p in points]
    return np.array(found), np.array([p.harmonics.throw_number for p in points])


def kinetic_passage(machine, period, strip: DemStrip) -> Optional[np.ndarray]:
    """The kinetic screening model's fraction through the mesh of each DEM size class (the feed's
    classes of 1 mm and more) over the strip's length from its feed end, at the feed's rate, the
    particle model beside it with the DEM's μ and e; None without a [feed] and a [screen], or where
    the flow does not run one way over the strip."""
    if getattr(machine, "feed", None) is None or getattr(machine, "screen", None) is None or not moves_in_plane(machine):
        return None
    from pneuvib.deck.deck_motion import deck_motion
    from pneuvib.deck.deck_profile import one_way
    from pneuvib.deck.particle_model import ParticleModel
    from pneuvib.deck.placement_ensemble import placement_ensemble
    from pneuvib.deck.screening import DeckPath, ScreeningModel, SizeClasses

    model = ParticleModel(strip.material.friction, strip.material.restitution)
    positions = np.linspace(strip.low, strip.high, 9)
    found = [placement_ensemble(model, point.harmonics) for point in deck_motion(machine, period, positions)]
    velocities = np.array([f.conveying_velocity for f in found])
    if not one_way(velocities) or np.sign(velocities.mean()) != -strip.feed_end:
        return None
    path = DeckPath.of(positions, velocities, [f.landings_per_period for f in found], period.angular_frequency / (2.0 * np.pi))
    classes = SizeClasses.of(machine.feed)
    keep = (classes.sizes >= MIN_SIZE) & (classes.shares > 0.0)
    return ScreeningModel(machine).passage(path, machine.feed.mass_flow)[keep]
