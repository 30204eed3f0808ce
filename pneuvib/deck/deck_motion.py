"""How each point of the deck moves: the CM's motion plus the tilt's lever arm, in the deck's frame.

A deck point at deck coordinate s (from the deck's centre, positive toward its
+x end) sits in the platform frame at (0, h) + s (cos β, sin β), with h the
deck's height above the platform's CM and β its mounting slope. Its world
position over the steady period is r + R(γ) P (exact, from the route's pose
samples); its displacement from the mean is projected on the deck frame at
the mean pose: t = R(γ̄)(cos β, sin β) along the deck and n = R(γ̄)(−sin β,
cos β) normal to it, away from the deck. So the deck's working slope is the
static tilt plus the mounting angle, α = γ̄ + β. The first harmonics
u_t = A_t cos(ωt + φ_t), u_n = A_n cos(ωt + φ_n) share the time origin of every
reported phase. The deck frame's own rotation (the tilt's swing, a few mrad)
is the one part of the motion the particle model leaves out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneuvib.deck.particle_model import DeckHarmonics
from pneuvib.ellipse.ellipse import Ellipse
from pneuvib.ellipse.harmonics import first_harmonic
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.exceptions import InvalidParameterError
from pneuvib.machine.parameters import Machine


@dataclass(frozen=True)
class DeckPoint:
    """One deck point's steady motion.

    Attributes:
        position: s, the deck coordinate from its centre, positive toward +x [m].
        harmonics: u_t, u_n and the deck's slope α in the world.
        ellipse: The local path in the deck frame: its semi-axes a ≥ b [m] and ``alpha``, the major
            axis' inclination to the deck [rad].
    """

    position: float
    harmonics: DeckHarmonics
    ellipse: Ellipse

    @property
    def throw_number(self) -> float:
        """Γ = A_n ω² / (g cos α)."""
        return self.harmonics.throw_number


def deck_positions(machine: Machine, points: int) -> np.ndarray:
    """``points`` deck coordinates from one end of the deck to the other [m].

    Raises:
        InvalidParameterError: Fewer than 2 points.
    """
    if not (isinstance(points, int) and points >= 2):
        raise InvalidParameterError("--points", points, "an integer >= 2")
    half = machine.deck_length / 2.0
    return np.linspace(-half, half, points)


def deck_motion(machine: Machine, period: PlatformPeriod, positions: np.ndarray) -> list[DeckPoint]:
    """The steady motion of the deck points at ``positions`` [m] over ``period``."""
    beta, height = machine.deck.inclination, machine.deck_height
    times, poses, omega = period.times, period.poses, period.angular_frequency
    mean_tilt = float(np.mean(poses[:, 2]))
    slope = mean_tilt + beta
    tangent = np.array([math.cos(slope), math.sin(slope)])
    normal = np.array([-math.sin(slope), math.cos(slope)])
    c, s = np.cos(poses[:, 2]), np.sin(poses[:, 2])
    result = []
    for position in np.asarray(positions, dtype=float):
        px, pz = position * math.cos(beta), height + position * math.sin(beta)  # in the platform frame
        world = np.column_stack([poses[:, 0] + c * px - s * pz, poses[:, 1] + s * px + c * pz])
        along, across = world @ tangent, world @ normal
        _, at, pt = first_harmonic(times, along, omega)
        _, an, pn = first_harmonic(times, across, omega)
        harmonics = DeckHarmonics(at, pt, an, pn, omega, slope)
        result.append(DeckPoint(float(position), harmonics, Ellipse.from_harmonics(at, pt, an, pn)))
    return result
