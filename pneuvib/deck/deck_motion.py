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
from types import SimpleNamespace

import casadi
import numpy as np

from pneuvib.deck.particle_model import GRAVITY, DeckHarmonics
from pneuvib.ellipse.ellipse import Ellipse
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.exceptions import InputError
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
        InputError: Fewer than 2 points.
    """
    if not (isinstance(points, int) and points >= 2):
        raise InputError("points", points, "an integer >= 2")
    half = machine.deck_length / 2.0
    return np.linspace(-half, half, points)


NUMERIC = SimpleNamespace(cos=np.cos, sin=np.sin, mean=np.mean, dot=np.dot)
SYMBOLIC = SimpleNamespace(
    cos=casadi.cos, sin=casadi.sin, mean=lambda v: casadi.sum1(v) / v.numel(), dot=lambda weights, v: casadi.dot(casadi.DM(weights), v)
)


def deck_coefficients(x, z, tilt, phases: np.ndarray, positions, inclination: float, height: float, functions=NUMERIC):
    """The first harmonics of deck points' motion as Fourier coefficients, numbers or CasADi expressions.

    Args:
        x, z, tilt: The platform's poses at ``phases``: CM x [m], z [m] and tilt γ [rad] (numpy
            arrays, or CasADi column vectors with ``functions=SYMBOLIC``).
        phases: ωt of the samples, uniform over one period (endpoint excluded) [rad].
        positions: Deck coordinates s [m].
        inclination: The deck's mounting slope β [rad].
        height: The deck's height above the platform's CM [m].
        functions: ``NUMERIC`` or ``SYMBOLIC``.

    Returns:
        ([(C_t, S_t, C_n, S_n) per position], α): u = Re((C + iS) e^{iωt}) along (t) and normal to (n)
        the deck [m], and the deck's working slope α = γ̄ + β [rad].
    """
    f = functions
    phases = np.asarray(phases, dtype=float)
    cos_weights, sin_weights = 2.0 * np.cos(phases) / len(phases), -2.0 * np.sin(phases) / len(phases)
    slope = f.mean(tilt) + inclination
    along_x, along_z = f.cos(slope), f.sin(slope)
    c, s = f.cos(tilt), f.sin(tilt)
    result = []
    for position in positions:
        px, pz = position * math.cos(inclination), height + position * math.sin(inclination)  # in the platform frame
        world_x, world_z = x + c * px - s * pz, z + s * px + c * pz
        along, across = world_x * along_x + world_z * along_z, world_z * along_x - world_x * along_z
        result.append((f.dot(cos_weights, along), f.dot(sin_weights, along), f.dot(cos_weights, across), f.dot(sin_weights, across)))
    return result, slope


def deck_motion(machine: Machine, period: PlatformPeriod, positions: np.ndarray) -> list[DeckPoint]:
    """The steady motion of the deck points at ``positions`` [m] over ``period`` (in the chart's
    coordinates of a machine that moves in the x–z plane: :func:`~pneuvib.model.mobility.plane_period`)."""
    from pneuvib.model.mobility import plane_period

    period = plane_period(machine, period)
    omega, poses = period.angular_frequency, period.poses
    coefficients, slope = deck_coefficients(
        poses[:, 0],
        poses[:, 1],
        poses[:, 2],
        omega * period.times,
        np.asarray(positions, dtype=float),
        machine.deck.inclination,
        machine.deck_height,
    )
    result = []
    for position, (ct, st, cn, sn) in zip(np.asarray(positions, dtype=float), coefficients):
        at, pt, an, pn = math.hypot(ct, st), math.atan2(st, ct), math.hypot(cn, sn), math.atan2(sn, cn)
        harmonics = DeckHarmonics(at, pt, an, pn, omega, float(slope))
        result.append(DeckPoint(float(position), harmonics, Ellipse.from_harmonics(at, pt, an, pn)))
    return result


def deck_harmonics_expression(machine: Machine, poses, angular_frequency, positions: np.ndarray):
    """Deck points' harmonics as CasADi expressions of a periodic orbit's pose samples.

    Args:
        machine: The machine (its deck).
        poses: The M pose samples (x, z, γ) interleaved at the phases 2πj/M, shape (3 M, 1) (CasADi).
        angular_frequency: ω [rad/s] (a number or a CasADi expression).
        positions: Deck coordinates s [m].

    Returns:
        (h, Γ): h stacks each point's (A_t, φ_t, A_n, φ_n, ω, α), the fields of
        :class:`DeckHarmonics`, shape (6 N, 1); Γ their throw numbers, shape (N, 1).
    """
    samples = poses.numel() // 3
    phases = 2.0 * np.pi * np.arange(samples) / samples
    coefficients, slope = deck_coefficients(
        poses[0::3],
        poses[1::3],
        poses[2::3],
        phases,
        np.asarray(positions, dtype=float),
        machine.deck.inclination,
        machine.deck_height,
        SYMBOLIC,
    )
    harmonics, throws = [], []
    for ct, st, cn, sn in coefficients:
        normal_amplitude = casadi.sqrt(cn**2 + sn**2)
        harmonics += [casadi.sqrt(ct**2 + st**2), casadi.atan2(st, ct), normal_amplitude, casadi.atan2(sn, cn), angular_frequency, slope]
        throws.append(normal_amplitude * angular_frequency**2 / (GRAVITY * casadi.cos(slope)))
    return casadi.vertcat(*harmonics), casadi.vertcat(*throws)
