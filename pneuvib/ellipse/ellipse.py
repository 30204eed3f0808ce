"""The steady-state ellipse of the CM from its first harmonics.

With x − x̄ = x_a cos(ωt + φ_x) and z − z̄ = z_a cos(ωt + φ_z) (world x–z
plane, z up; the paper's Oy is our z), the CM traces an ellipse. This module
computes its semi-axes a ≥ b and inclination α1 two ways: with the paper's
Eqs. (3)–(5) (the paper's section 3) and from the
principal axes of the harmonic motion (a singular value decomposition). The
two agree; ``tests/test_ellipse.py`` checks it. ``ELLIPSE_OUTPUTS`` names
the ellipse's values wherever they travel as a vector (the periodic orbit's
ellipse Function, its sensitivities, the optimiser), and ``REPORTED_OUTPUTS``
as they are written (JSON, sweep columns), with α1 in degrees.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class Ellipse:
    """A CM ellipse about the centre of oscillation.

    Attributes:
        xa: Amplitude of x [m].
        za: Amplitude of z [m].
        phase_x: φ_x in x = x_a cos(ωt + φ_x) [rad].
        phase_z: φ_z in z = z_a cos(ωt + φ_z) [rad].
        a: Major semi-axis [m].
        b: Minor semi-axis [m].
        alpha: Inclination α1 of the major axis from +x, in (−π/2, π/2] [rad].
    """

    xa: float
    za: float
    phase_x: float
    phase_z: float
    a: float
    b: float
    alpha: float

    @property
    def alpha_deg(self) -> float:
        """α1 [deg]."""
        return math.degrees(self.alpha)

    @classmethod
    def from_harmonics(cls, xa: float, phase_x: float, za: float, phase_z: float) -> "Ellipse":
        """The ellipse with its axes from the principal-axes decomposition."""
        a, b, alpha = principal_axes(xa, phase_x, za, phase_z)
        return cls(xa=xa, za=za, phase_x=phase_x, phase_z=phase_z, a=a, b=b, alpha=alpha)

    @classmethod
    def from_vector(cls, values: Sequence[float]) -> "Ellipse":
        """From its values in ``ELLIPSE_OUTPUTS`` order."""
        return cls(*map(float, values))

    def to_vector(self) -> np.ndarray:
        """Its values in ``ELLIPSE_OUTPUTS`` order, shape (7,)."""
        return np.array([getattr(self, name) for name in ELLIPSE_OUTPUTS])

    def as_dict(self) -> dict:
        """Plain values for JSON, keyed by ``REPORTED_OUTPUTS``: SI units and radians, α1 as ``alpha_deg``."""
        values = asdict(self)
        del values["alpha"]
        values["alpha_deg"] = self.alpha_deg
        return values

    def points(self, n: int = 200) -> np.ndarray:
        """n points of the ellipse about the centre (x, z) [m], shape (n, 2)."""
        theta = np.linspace(0.0, 2.0 * np.pi, n)
        return np.column_stack([self.xa * np.cos(theta + self.phase_x), self.za * np.cos(theta + self.phase_z)])


ELLIPSE_OUTPUTS = tuple(f.name for f in fields(Ellipse))  # ("xa", "za", "phase_x", "phase_z", "a", "b", "alpha")
REPORTED_OUTPUTS = tuple("alpha_deg" if name == "alpha" else name for name in ELLIPSE_OUTPUTS)
LENGTH_OUTPUTS = ("xa", "za", "a", "b")  # the outputs that are lengths [m]


def principal_axes(xa, phase_x, za, phase_z):
    """(a, b, α1) from the singular values of the harmonic motion; floats for floats, arrays
    (broadcast together) for arrays, one ellipse per element.

    r(θ) = C (cos θ, −sin θ) with C = [[x_a cos φ_x, x_a sin φ_x], [z_a cos φ_z,
    z_a sin φ_z]]: the ellipse is the image of the unit circle under C, so its
    semi-axes are C's singular values and the major axis is the first left
    singular vector.
    """
    xa, phase_x, za, phase_z = np.broadcast_arrays(*(np.asarray(value, dtype=float) for value in (xa, phase_x, za, phase_z)))
    matrix = np.stack(
        [np.stack([xa * np.cos(phase_x), xa * np.sin(phase_x)], axis=-1), np.stack([za * np.cos(phase_z), za * np.sin(phase_z)], axis=-1)],
        axis=-2,
    )
    left, singular, _ = np.linalg.svd(matrix)
    a, b, alpha = singular[..., 0], singular[..., 1], _fold_angle(np.arctan2(left[..., 1, 0], left[..., 0, 0]))
    if a.ndim == 0:
        return float(a), float(b), float(alpha)
    return a, b, alpha


def paper_axes(xa: float, phase_x: float, za: float, phase_z: float) -> tuple[float, float, float]:
    """(a, b, α1) from the paper's Eqs. (3)–(5).

    tan 2α1 = 2 x_a z_a cos(φ_x − φ_z) / (x_a² − z_a²), taken on the branch of
    atan2 so that α1 points along the major axis; then Eq. (4) gives a and
    Eq. (5) gives b (absolute values). For a degenerate ellipse (a line,
    sin(φ_x − φ_z) = 0) Eq. (4) is 0/0, and a = sqrt(x_a² + z_a²) is used.
    """
    delta = phase_x - phase_z
    alpha = 0.5 * math.atan2(2.0 * xa * za * math.cos(delta), xa**2 - za**2)
    mean = 0.5 * (xa**2 + za**2)
    swing = 0.5 * (xa**2 - za**2) * math.cos(2.0 * alpha) + xa * za * math.cos(delta) * math.sin(2.0 * alpha)
    numerator = abs(xa * za * math.sin(delta))
    b = numerator / math.sqrt(mean + swing) if mean + swing > 0.0 else 0.0
    minor_denominator = mean - swing
    if numerator == 0.0 or minor_denominator <= 0.0:
        a = math.sqrt(xa**2 + za**2 - b**2)
    else:
        a = numerator / math.sqrt(minor_denominator)
    return a, b, _fold_angle(alpha)


def _fold_angle(angle):
    """Axis directions in (−π, π] folded into (−π/2, π/2] (floats or arrays)."""
    folded = np.where(angle > math.pi / 2.0, angle - math.pi, np.where(angle <= -math.pi / 2.0, angle + math.pi, angle))
    return float(folded) if np.ndim(folded) == 0 else folded
