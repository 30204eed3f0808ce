"""A prescribed motion of a spatial machine's platform: its six coordinates and their derivatives.

y = (x, y, z [m], r_x, r_y, r_z [rad]): the CM's world position (z up) and the rotation vector of
the platform's attitude (world axes; the platform's axes are the world's at the reference pose).
:meth:`SpatialPlatformMotion.ellipse` is a CM ellipse in any plane with an oscillating attitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from pneuvib.exceptions import InvalidParameterError


@dataclass(frozen=True)
class SpatialPlatformMotion:
    """Sampled platform coordinates with their rates and accelerations.

    Attributes:
        time: Sample times [s], shape (n,).
        pose: y, shape (n, 6).
        rate: ẏ, shape (n, 6).
        acceleration: ÿ, shape (n, 6).
    """

    time: np.ndarray
    pose: np.ndarray
    rate: np.ndarray
    acceleration: np.ndarray

    def __len__(self) -> int:
        return len(self.time)

    @classmethod
    def ellipse(
        cls,
        a: float,
        b: float,
        *,
        frequency: float,
        centre: Sequence[float],
        alpha: float = 0.0,
        normal: Sequence[float] = (0.0, 1.0, 0.0),
        rotation: Sequence[float] = (0.0, 0.0, 0.0),
        rotation_amplitude: Sequence[float] = (0.0, 0.0, 0.0),
        rotation_phase: Sequence[float] = (0.0, 0.0, 0.0),
        samples: int = 256,
    ) -> "SpatialPlatformMotion":
        """One period of r(t) = centre + a cos(ωt) u + b sin(ωt) v and a rotation vector
        ρ(t) = rotation + rotation_amplitude cos(ωt + rotation_phase) per axis.

        The ellipse lies in the plane through ``centre`` normal to ``normal``; its major axis is
        u = cos α e₁ + sin α e₂ and v = −sin α e₁ + cos α e₂, with e₁ the world x axis projected on
        the plane (y where the plane is normal to x) and e₂ = e₁ × n. The default plane is the x–z
        plane, where this is the planar machine's ellipse (α from +x toward +z).

        Args:
            a, b: Semi-axes [m], a >= 0, b >= 0.
            frequency: [Hz], > 0.
            centre: The CM's mean position, world frame [m].
            alpha: The major axis' angle from e₁ toward e₂ [rad].
            normal: The plane's normal (any length > 0).
            rotation, rotation_amplitude, rotation_phase: The rotation vector's mean and first
                harmonic per world axis [rad].
            samples: Samples over the period, >= 4.

        Raises:
            InvalidParameterError: A value out of range, naming it.
        """
        if not (a >= 0.0 and b >= 0.0):
            raise InvalidParameterError("a, b", (a, b), "semi-axes >= 0 [m]")
        if not frequency > 0.0:
            raise InvalidParameterError("frequency", frequency, "a frequency > 0 [Hz]")
        if not (isinstance(samples, int) and samples >= 4):
            raise InvalidParameterError("samples", samples, "an integer >= 4")
        n = np.asarray(normal, dtype=float)
        if n.shape != (3,) or not np.linalg.norm(n) > 0.0:
            raise InvalidParameterError("normal", list(np.ravel(normal)), "a 3-vector of length > 0")
        n = n / np.linalg.norm(n)
        axis = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 1.0 - 1e-9 else np.array([0.0, 1.0, 0.0])
        first = axis - n * (n @ axis)
        first /= np.linalg.norm(first)
        second = np.cross(first, n)
        major, minor = math.cos(alpha) * first + math.sin(alpha) * second, -math.sin(alpha) * first + math.cos(alpha) * second
        omega = 2.0 * math.pi * frequency
        time = np.arange(samples) / (samples * frequency)
        phase = omega * time[:, None]
        cos, sin = np.cos(phase), np.sin(phase)
        position = np.asarray(centre, dtype=float) + a * cos * major + b * sin * minor
        velocity = omega * (-a * sin * major + b * cos * minor)
        acceleration = -(omega**2) * (position - np.asarray(centre, dtype=float))
        amplitude, shift = np.asarray(rotation_amplitude, dtype=float), np.asarray(rotation_phase, dtype=float)
        turning = np.asarray(rotation, dtype=float) + amplitude * np.cos(phase + shift)
        turning_rate = -omega * amplitude * np.sin(phase + shift)
        turning_acceleration = -(omega**2) * amplitude * np.cos(phase + shift)
        return cls(
            time=time,
            pose=np.hstack([position, turning]),
            rate=np.hstack([velocity, turning_rate]),
            acceleration=np.hstack([acceleration, turning_acceleration]),
        )
