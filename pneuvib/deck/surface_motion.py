"""How each point of a spatial machine's deck moves, in its deck frame, and the material's 2-D conveying.

The deck is the platform's top face (``deck.height`` above the CM), sloped by ``deck.inclination``
β about the platform's y axis (its +x end up). A deck point at deck coordinates (s, w) (s along the
deck from its centre, toward +x; w across it, toward +y) sits in the platform frame at
P = (s cos β, w, h + s sin β). Its world position over the steady period is r + R P (exact, from
the route's pose samples: the CM and the attitude's rotation vector, world frame z up); its
displacement is projected on the deck frame at the mean attitude R̄: t₁ = R̄ (cos β, 0, sin β)
along the deck, t₂ = R̄ (0, 1, 0) across it and n = R̄ (−sin β, 0, cos β) normal to it, away from
it; gravity is projected on the same frame. The first harmonics C per axis share the time origin of
the steady state's phases. The deck frame's own rotation (the attitude's swing, milliradians) is
the one part of the motion the particle model leaves out, as for planar machines.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneuvib.deck.particle_model import GRAVITY
from pneuvib.deck.placement_ensemble import PlacementEnsemble, checked_placements, placement_ensemble
from pneuvib.deck.surface_particle_model import SurfaceHarmonics, SurfaceParticleModel
from pneuvib.exceptions import InputError
from pneuvib.interruption import raise_if_interrupted
from pneuvib.machine.spatial_layout import attitudes


@dataclass(frozen=True)
class SurfacePoint:
    """One deck point of a spatial machine: its place, motion and the material's regime there.

    Attributes:
        position: (s, w), along and across the deck from its centre [m], shape (2,).
        harmonics: Its motion and gravity in the deck frame.
        conveying: The particle model from its placement phases there
            (:class:`~pneuvib.deck.placement_ensemble.PlacementEnsemble` of
            :class:`~pneuvib.deck.surface_particle_model.SurfaceConveying`: its ``conveying_velocity``
            along t₁ and t₂, the share-weighted mean of the motions reached).
    """

    position: np.ndarray
    harmonics: SurfaceHarmonics
    conveying: PlacementEnsemble

    @property
    def throw_number(self) -> float:
        """Γ = |C_n| ω² / |g_n|."""
        return self.harmonics.throw_number


def deck_frame(machine, mean_rotation: np.ndarray) -> np.ndarray:
    """The deck frame's axes (t₁, t₂, n) as the columns of a matrix, world frame, at the mean attitude."""
    beta = machine.deck.inclination
    mounted = np.array([[math.cos(beta), 0.0, -math.sin(beta)], [0.0, 1.0, 0.0], [math.sin(beta), 0.0, math.cos(beta)]])
    return attitudes(np.r_[np.zeros(3), mean_rotation])[0] @ mounted


def surface_harmonics(machine, poses: np.ndarray, angular_frequency: float, positions: np.ndarray) -> list[SurfaceHarmonics]:
    """The deck points' motion in the deck frame from the steady poses (n, c) in the chart's
    coordinates at uniform times over one period, at ``positions`` (k, 2) = (s, w) [m]."""
    from pneuvib.model.mobility import world_poses

    poses, positions = world_poses(machine, poses), np.atleast_2d(np.asarray(positions, dtype=float))
    frame = deck_frame(machine, poses[:, 3:].mean(axis=0))
    beta, height = machine.deck.inclination, machine.deck_height
    rotations = attitudes(poses)
    phases = 2.0 * np.pi * np.arange(len(poses)) / len(poses)
    weights = 2.0 * np.exp(-1j * phases) / len(poses)  # c = (2/n) Σ y e^{−iθ}
    gravity = frame.T @ np.array([0.0, 0.0, -GRAVITY])
    result = []
    for s, w in positions:
        point = np.array([s * math.cos(beta), w, height + s * math.sin(beta)])
        world = poses[:, :3] + rotations @ point  # (n, 3)
        result.append(SurfaceHarmonics(weights @ (world @ frame), angular_frequency, gravity))
    return result


def surface_positions(machine, along: int, across: int) -> np.ndarray:
    """A grid of deck points, ``along`` from end to end and ``across`` from side to side, as (s, w)
    rows [m], shape (along · across, 2), w varying fastest; the sides a particle's size in from the edge.

    Raises:
        InputError: Fewer than 2 points along, or fewer than 1 across.
    """
    if not (isinstance(along, int) and along >= 2):
        raise InputError("points", along, "an integer >= 2")
    if not (isinstance(across, int) and across >= 1):
        raise InputError("across", across, "an integer >= 1")
    half_length, half_width = machine.deck_length / 2.0, machine.platform.width / 2.0 - machine.material.particle_size
    widths = np.zeros(1) if across == 1 else np.linspace(-half_width, half_width, across)
    return np.array([(s, w) for s in np.linspace(-half_length, half_length, along) for w in widths])


def surface_profile(machine, poses: np.ndarray, positions: np.ndarray, placements: int = 1) -> list[SurfacePoint]:
    """The material's regime at each deck point of a spatial machine's steady poses (n, c), from
    ``placements`` placement phases a point (1: at rest at t = 0).

    Raises:
        InputError: ``placements`` is not an integer >= 1.
    """
    placements = checked_placements(placements)
    model = SurfaceParticleModel(machine.material.friction, machine.material.restitution)
    harmonics = surface_harmonics(machine, poses, machine.drive.angular_frequency, positions)
    points = []
    for position, h in zip(np.atleast_2d(positions), harmonics):
        raise_if_interrupted()  # a signal that a library caught ends the profile at the next point
        points.append(SurfacePoint(np.asarray(position, dtype=float), h, placement_ensemble(model, h, placements)))
    return points


@dataclass(frozen=True)
class DeckLine:
    """A spatial deck along its length, the points across each of its positions taken together: what
    a planar deck profile's plots read.

    Attributes:
        positions: The grid's positions s along the deck [m], ascending, shape (k,).
        velocities: The across-mean of v_t₁ there [m/s], shape (k,).
        multistable: Some point across it reaches more than one motion, shape (k,).
    """

    positions: np.ndarray
    velocities: np.ndarray
    multistable: np.ndarray


def deck_line(points: list[SurfacePoint]) -> DeckLine:
    """The :class:`DeckLine` of deck points on a grid (:func:`surface_positions`: w varying fastest)."""
    positions = np.unique([point.position[0] for point in points])
    shape = (len(positions), len(points) // len(positions))
    velocities = np.array([point.conveying.conveying_velocity[0] for point in points]).reshape(shape)
    multistable = np.array([point.conveying.multistable for point in points]).reshape(shape)
    return DeckLine(positions, velocities.mean(axis=1), multistable.any(axis=1))
