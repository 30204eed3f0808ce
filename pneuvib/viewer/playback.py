"""What a viewer plays: magnified, assembled configurations and the CM path.

The machine moves millimetres on a 0.85 m frame, so displacements are
magnified about the centre of oscillation (×50 by default): each pose
becomes centre + M (pose − centre), and the legs are solved again on the
loop closures, so every frame is a real assembly of the machine (the viewer
draws each leg stretched between its pivots, :mod:`leg_drawing`). Two caps
keep the picture readable, each with a note: the tilt is magnified at most so
far that it swings ±``MAX_SHOWN_TILT``, and the CM at most so far that it
moves ``MAX_SHOWN_DISPLACEMENT`` of the pivot height. World frame z up; a
planar machine's motion is in the x–z plane, a spatial machine's in 3-D
(:meth:`Playback.from_steady_state`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Optional

import numpy as np

from pneuvib.deck.deck_motion import deck_motion, deck_positions
from pneuvib.deck.particle_model import ParticleModel
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.exceptions import InputError
from pneuvib.machine.parameters import Machine
from pneuvib.kinematics.inverse_kinematics import KinematicsResult
from pneuvib.model.mobility import chart_of, plane_period
from pneuvib.steady_state.steady_motion import SteadyState

DEFAULT_MAGNIFICATION = 50.0
MAX_SHOWN_TILT = math.radians(5.0)  # [rad]: beyond, the platform's ends sweep through its legs and the base
MAX_SHOWN_DISPLACEMENT = 0.4  # of the pivot height H0: beyond, the platform nears the base
MIN_DEM_RADIUS = 0.003  # [m] a DEM particle drawn no smaller
MAX_DEM_PARTICLES = 400  # a DEM run's particles drawn at most (each is a meshcat object and a track a frame)


@dataclass(frozen=True)
class Playback:
    """A sampled motion ready to display.

    Attributes:
        time: Sample times [s], shape (n,).
        configurations: Magnified, assembled configurations, shape (n, nq).
        cm_path: Magnified CM positions (x, z) [m], shape (n, 2); a spatial machine's (x, y, z), shape (n, 3).
        ellipse: Magnified ellipse outline (x, z) [m], shape (k, 2) (a spatial machine's (x, y, z), shape (k, 3)), or None.
        magnification: Displacement factor M asked for [-].
        label: What is shown, e.g. "steady state, nominal drive".
        translation_magnification: The factor applied to the CM's displacement [-] (M unless capped).
        tilt_magnification: The factor applied to the tilt [-] (M unless capped).
        notes: What was capped and why, one sentence each.
        poses: The magnified platform poses (x, z, γ), shape (n, 3); a spatial machine's (x, y, z,
            rotation vector), shape (n, 6).
        particles: Particles on the deck, world (x, z) per frame [m], shape (n, k, 2), or (x, y, z),
            shape (n, k, 3), NaN where a particle is absent; or None (see :meth:`with_particles`
            and :meth:`with_dem_particles`).
        particle_radii: Each particle's drawn radius [m], shape (k,); None draws them all alike.
    """

    time: np.ndarray
    configurations: np.ndarray
    cm_path: np.ndarray
    ellipse: Optional[np.ndarray]
    magnification: float
    label: str
    translation_magnification: float = 0.0
    tilt_magnification: float = 0.0
    notes: tuple = ()
    poses: Optional[np.ndarray] = None
    particles: Optional[np.ndarray] = None
    particle_radii: Optional[np.ndarray] = None

    @property
    def period(self) -> float:
        """Duration covered by the samples, one sample spacing included [s]."""
        return float(self.time[-1] - self.time[0]) * len(self.time) / max(len(self.time) - 1, 1)

    def caption(self, time_scale: float) -> str:
        """A one-line description of the view."""
        speed = "real time" if time_scale == 1 else f"slowed ×{1 / time_scale:g}"
        if self.translation_magnification == self.tilt_magnification == self.magnification:
            scale = f"displacements ×{self.magnification:g}"
        else:
            scale = f"CM displacement ×{self.translation_magnification:.3g}, tilt ×{self.tilt_magnification:.3g}"
        return f"pneuvib · {self.label} · {scale} about the centre of oscillation · {speed}"

    def with_particles(self, machine: Machine, period: PlatformPeriod, count: int = 9) -> "Playback":
        """The playback with ``count`` particles riding on the deck, evenly spaced along it, each
        following the particle model's own trajectory on its deck point (flights and slips, the
        conveyed distance over the period included), magnified like the CM's displacement.

        Args:
            machine: The machine (its deck and material).
            period: The unmagnified steady period this playback shows.
            count: Particles; 0 leaves the playback as it is.
        """
        if count <= 0:
            return self
        positions = deck_positions(machine, count + 2)[1:-1]  # not on the very ends
        points = deck_motion(machine, period, positions)
        model = ParticleModel(machine.material.friction, machine.material.restitution)
        beta, height = machine.deck.inclination, machine.deck_height
        slope = points[0].harmonics.inclination
        tangent, normal = np.array([math.cos(slope), math.sin(slope)]), np.array([-math.sin(slope), math.cos(slope)])
        poses = plane_period(machine, PlatformPeriod(self.time, self.poses, period.angular_frequency)).poses  # (x, z, γ)
        c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
        paths = np.empty((len(self.time), count, 2))
        for j, point in enumerate(points):
            along, gap, _ = model.trajectory(point.harmonics, self.time)
            px, pz = point.position * math.cos(beta), height + point.position * math.sin(beta)
            deck = np.column_stack([poses[:, 0] + c * px - s * pz, poses[:, 1] + s * px + c * pz])
            offset = self.translation_magnification * (np.outer(along, tangent) + np.outer(gap, normal))
            paths[:, j] = deck + offset
        return replace(self, particles=paths)

    def with_surface_particles(self, machine, period: PlatformPeriod, count: int = 9) -> "Playback":
        """A spatial machine's playback with ``count`` particles riding on its deck's centre line,
        evenly spaced along it, each on the surface particle model's own trajectory on its deck point
        (:meth:`~pneuvib.deck.surface_particle_model.SurfaceParticleModel.trajectory`: its travel in
        the deck's plane and its gap, the conveyed distance over the period included), magnified like
        the CM's displacement and carried by the magnified platform.

        Args:
            machine: The spatial machine (its deck and material).
            period: The unmagnified steady period (x, y, z, rotation vector) this playback shows.
            count: Particles; 0 leaves the playback as it is.
        """
        from pneuvib.deck.surface_motion import surface_harmonics, surface_positions
        from pneuvib.deck.surface_particle_model import SurfaceParticleModel
        from pneuvib.model.mobility import platform_frames

        if count <= 0:
            return self
        positions = surface_positions(machine, count + 2, 1)[1:-1]  # not on the very ends
        model = SurfaceParticleModel(machine.material.friction, machine.material.restitution)
        beta, height = machine.deck.inclination, machine.deck_height
        along, across, normal = (
            np.array([math.cos(beta), 0.0, math.sin(beta)]),
            np.array([0.0, 1.0, 0.0]),
            np.array([-math.sin(beta), 0.0, math.cos(beta)]),
        )
        origins, turns = platform_frames(machine, self.poses)
        paths = np.empty((len(self.time), count, 3))
        for j, ((s, w), harmonics) in enumerate(
            zip(positions, surface_harmonics(machine, period.poses, period.angular_frequency, positions))
        ):
            travel, gap, _ = model.trajectory(harmonics, self.time)
            point = s * along + w * across + height * np.array([0.0, 0.0, 1.0])
            offset = self.translation_magnification * (
                np.outer(travel[:, 0], along) + np.outer(travel[:, 1], across) + np.outer(gap, normal)
            )
            paths[:, j] = origins + np.einsum("kij,kj->ki", turns, point + offset)
        return replace(self, particles=paths)

    def with_dem_particles(
        self, machine: Machine, snapshots: np.ndarray, diameters: np.ndarray, most: int = MAX_DEM_PARTICLES
    ) -> "Playback":
        """The playback with a DEM run's particles on the deck, one snapshot a frame: each particle's
        (id, type, s, w, n) in the deck's own frame (NaN where absent), placed on the magnified deck,
        its gap to the deck magnified like the CM's displacement (so that its hops show), at its true
        size but no smaller than ``MIN_DEM_RADIUS`` (to be seen on the whole machine); ``most`` of them
        at most, evenly by id.

        Args:
            machine: The machine (its deck).
            snapshots: (frames, particles, 5), one frame of this playback each [m].
            diameters: Each particle type's diameter [m].
            most: Particles drawn at most.
        """
        snapshots = np.asarray(snapshots, dtype=float)
        if len(snapshots) != len(self.time):
            raise InputError("snapshots", len(snapshots), f"one a frame, {len(self.time)}")
        ids = np.unique(snapshots[..., 0][np.isfinite(snapshots[..., 0])]).astype(int)
        if len(ids) > most:
            ids = ids[np.linspace(0, len(ids) - 1, most).round().astype(int)]
        index = {pid: j for j, pid in enumerate(ids)}
        beta, height = machine.deck.inclination, machine.deck_height
        from pneuvib.model.mobility import platform_frames

        origins, turns = platform_frames(machine, self.poses)
        paths = np.full((len(self.time), len(ids), 3), np.nan)
        radii = np.zeros(len(ids))
        for k, rows in enumerate(snapshots):
            for pid, kind, along, across, normal in rows[np.isfinite(rows[:, 0])]:
                j = index.get(int(pid))
                if j is None:
                    continue
                radius = 0.5 * diameters[int(kind) - 1]
                drawn = max(radius, MIN_DEM_RADIUS)
                lift = drawn + self.translation_magnification * (normal - radius)  # its gap to the deck magnified
                on_platform = np.array(
                    [along * math.cos(beta) - lift * math.sin(beta), across, height + along * math.sin(beta) + lift * math.cos(beta)]
                )
                paths[k, j] = origins[k] + turns[k] @ on_platform
                radii[j] = drawn
        return replace(self, particles=paths, particle_radii=radii)

    @classmethod
    def from_steady_state(
        cls, machine_model, steady_state: SteadyState, *, magnification: float = DEFAULT_MAGNIFICATION, label: str = "steady state"
    ) -> "Playback":
        """A steady period (:class:`~pneuvib.steady_state.steady_motion.SteadyState`, any route) magnified
        about its mean pose, with the CM's first-harmonic ellipse: in the world x–z plane, or where the
        CM moves in 3-D, in 3-D (the CM's displacement and the attitude's rotation vector capped as
        for planar machines, the rotation by its norm; the legs from the closed-form chart, every
        loop closed).

        Args:
            machine_model: The machine's Pinocchio model.
            steady_state: Its steady state.
            magnification: M >= 1.
            label: Description for the caption.
        """
        period = steady_state.resampled(64)
        theta = np.linspace(0.0, 2.0 * math.pi, 97)
        outline = steady_state.cm_amplitude * np.cos(theta[:, None] + steady_state.cm_phase)
        return cls.from_poses(
            machine_model,
            period.times,
            period.poses,
            centre=steady_state.mean_pose,
            ellipse=outline if steady_state.cm_axes[1] is not None else outline[:, [0, 2]],
            magnification=magnification,
            label=label,
        )

    @classmethod
    def from_poses(
        cls,
        machine_model,
        time: np.ndarray,
        poses: np.ndarray,
        *,
        centre: Optional[np.ndarray] = None,
        ellipse: Optional[np.ndarray] = None,
        magnification: float = DEFAULT_MAGNIFICATION,
        label: str = "motion",
    ) -> "Playback":
        """Magnify any machine's poses in its chart's coordinates (n, c) about ``centre`` (default:
        their mean; the CM's coordinates by one factor, the turns by another, capped by their norms)
        and assemble them by the closed-form chart, every loop closed.

        Args:
            machine_model: The machine's model (either mobility).
            time: Sample times [s], shape (n,).
            poses: Platform poses in the chart's coordinates, shape (n, c).
            centre: The pose to magnify about, shape (c,).
            ellipse: The unmagnified CM outline relative to the centre [m], (k, 2) in the x–z plane
                where the CM moves in it, else (k, 3); or None.
            magnification: M >= 1.
            label: Description for the caption.
        """
        if not magnification >= 1.0:
            raise InputError("magnify", magnification, "a number >= 1")
        chart = chart_of(machine_model)
        cm = [axis for axis in chart.cm_axes if axis is not None]
        poses = np.asarray(poses, dtype=float)
        centre = poses.mean(axis=0) if centre is None else np.asarray(centre, dtype=float)
        swing = poses - centre
        turns = [i for i in range(swing.shape[1]) if i not in cm]
        translation_factor, tilt_factor, notes = cls._capped(
            machine_model, magnification, np.linalg.norm(swing[:, cm], axis=1), np.linalg.norm(swing[:, turns], axis=1)
        )
        factors = np.full(swing.shape[1], tilt_factor)
        factors[cm] = translation_factor
        magnified = centre + swing * factors
        configurations, _ = chart.states(magnified, np.zeros_like(magnified))
        axes = [0, 2] if chart.cm_axes[1] is None else [0, 1, 2]  # the CM's world axes it moves along: x–z, or all three
        path, middle = machine_model.layout.world_poses(magnified)[:, axes], machine_model.layout.world_poses(centre)[0, axes]
        return cls(
            time=np.asarray(time, dtype=float),
            configurations=configurations,
            cm_path=path,
            ellipse=None if ellipse is None else middle + translation_factor * np.asarray(ellipse),
            magnification=magnification,
            label=label,
            translation_magnification=translation_factor,
            tilt_magnification=tilt_factor,
            notes=notes,
            poses=magnified,
        )

    @staticmethod
    def _capped(machine_model, magnification: float, shifts: np.ndarray, tilts: np.ndarray) -> tuple[float, float, tuple]:
        """(translation factor, tilt factor, notes): ``magnification`` capped so that the tilt swings
        ±``MAX_SHOWN_TILT`` and the CM moves ``MAX_SHOWN_DISPLACEMENT`` of the pivot height at most,
        for the swings' sizes (the CM's shifts [m] and the tilts [rad] from the centre)."""
        notes = []
        tilt_factor, translation_factor = magnification, magnification
        largest_tilt = float(np.max(tilts))
        if magnification * largest_tilt > MAX_SHOWN_TILT:
            tilt_factor = max(1.0, MAX_SHOWN_TILT / largest_tilt)
            notes.append(
                f"the tilt is shown ×{tilt_factor:.3g}, not ×{magnification:g}, so that it swings "
                f"±{math.degrees(MAX_SHOWN_TILT):g}° instead of ±{math.degrees(magnification * largest_tilt):.3g}°"
            )
        largest_shift = float(np.max(shifts))
        room = MAX_SHOWN_DISPLACEMENT * float(machine_model.layout.platform_origin_in_world[2])
        if magnification * largest_shift > room:
            translation_factor = max(1.0, room / largest_shift)
            notes.append(
                f"the CM's displacement is shown ×{translation_factor:.3g}, not ×{magnification:g}, so that it moves "
                f"{room * 1e3:.0f} mm ({MAX_SHOWN_DISPLACEMENT:.0%} of the pivot height) at most"
            )
        return translation_factor, tilt_factor, tuple(notes)

    @classmethod
    def from_kinematics(
        cls,
        machine_model,
        result: KinematicsResult,
        *,
        magnification: float = DEFAULT_MAGNIFICATION,
        label: str = "prescribed path",
    ) -> "Playback":
        """A prescribed platform motion (in the chart's coordinates); the CM's path itself is the outline."""
        poses = result.motion.pose
        centre = poses.mean(axis=0)
        axes = [0, 2] if chart_of(machine_model).cm_axes[1] is None else [0, 1, 2]
        world = machine_model.layout.world_poses(np.vstack([poses, poses[:1]]))
        outline = world[:, axes] - machine_model.layout.world_poses(centre)[0, axes]
        return cls.from_poses(
            machine_model,
            result.motion.time,
            poses,
            centre=centre,
            ellipse=outline,
            magnification=magnification,
            label=label,
        )
