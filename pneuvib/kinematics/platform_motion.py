"""Prescribed platform motions, sampled with their first and second derivatives.

Coordinates: the pose is the chart's (:mod:`pneuvib.model.mobility`): a planar machine's
(x [m], z [m], γ [rad]), the platform CM's world position in the x–z plane (z up) and its tilt,
counter-clockwise with x to the right and z up; a spatial machine's (x, y, z [m], r_x, r_y,
r_z [rad]), the CM's world position and the rotation vector of its attitude (world axes; the
platform's axes are the world's at the reference pose). :meth:`PlatformMotion.ellipse` and
:meth:`PlatformMotion.paper_lissajous` give a planar machine's, :meth:`PlatformMotion.spatial_ellipse`
a spatial one's: a CM ellipse in any plane with an oscillating attitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from pneuvib.exceptions import InputError
from pneuvib.machine.parameters import Machine


@dataclass(frozen=True)
class PlatformMotion:
    """A sampled platform trajectory.

    Attributes:
        time: Sample times [s], shape (n,).
        pose: The chart's coordinates (see the module's notes) [m, rad], shape (n, 3) or (n, 6).
        rate: Time derivative of ``pose`` [m/s, rad/s], likewise.
        acceleration: Second time derivative [m/s², rad/s²], likewise.
    """

    time: np.ndarray
    pose: np.ndarray
    rate: np.ndarray
    acceleration: np.ndarray

    @classmethod
    def ellipse(
        cls,
        *,
        a: float,
        b: float,
        alpha: float = 0.0,
        frequency: float,
        centre: Sequence[float],
        tilt: float = 0.0,
        tilt_amplitude: float = 0.0,
        tilt_phase: float = 0.0,
        samples: int = 256,
        time: Optional[np.ndarray] = None,
    ) -> "PlatformMotion":
        """The CM on an ellipse: r = centre + R(α) (a cos ωt, b sin ωt).

        Args:
            a: Semi-axis along the direction α [m].
            b: Semi-axis across it [m].
            alpha: Inclination α1 of the a axis from +x [rad].
            frequency: f, ω = 2π f [Hz].
            centre: Centre of oscillation (x, z) [m].
            tilt: Mean platform tilt γ0 [rad].
            tilt_amplitude: γ = γ0 + γa sin(ωt + φγ): γa [rad].
            tilt_phase: φγ [rad].
            samples: Uniform samples over one period (used when ``time`` is None).
            time: Sample times [s]; None samples one period uniformly.

        Raises:
            InputError: A semi-axis is negative, the frequency is not positive.
        """
        for key, value in (("ellipse.a", a), ("ellipse.b", b), ("tilt_amplitude", tilt_amplitude)):
            if not (value >= 0 and math.isfinite(value)):
                raise InputError(key, value, "a finite number >= 0")
        if not frequency > 0:
            raise InputError("frequency", frequency, "a number > 0 [Hz]")
        if time is None:
            if not (isinstance(samples, int) and samples >= 4):
                raise InputError("samples", samples, "an integer >= 4")
            time = np.arange(samples) / (samples * frequency)
        time = np.asarray(time, dtype=float)
        omega = 2.0 * math.pi * frequency
        phase = omega * time
        c, s = math.cos(alpha), math.sin(alpha)
        rotation = np.array([[c, -s], [s, c]])
        local = np.column_stack([a * np.cos(phase), b * np.sin(phase)])
        local_rate = omega * np.column_stack([-a * np.sin(phase), b * np.cos(phase)])
        tilt_angle = tilt_amplitude * np.sin(phase + tilt_phase)
        tilt_rate = omega * tilt_amplitude * np.cos(phase + tilt_phase)
        pose = np.column_stack([np.asarray(centre, dtype=float) + local @ rotation.T, tilt + tilt_angle])
        rate = np.column_stack([local_rate @ rotation.T, tilt_rate])
        acceleration = np.column_stack([-(omega**2) * local @ rotation.T, -(omega**2) * tilt_angle])
        return cls(time=time, pose=pose, rate=rate, acceleration=acceleration)

    @classmethod
    def paper_lissajous(cls, machine: Machine, **kwargs) -> "PlatformMotion":
        """The paper's section-5 path: x_a, z_a of ``[kinematics]`` about the reference pose.

        x = x_a cos ωt, z = H0 + z_a sin ωt at the drive frequency; keyword
        arguments go to :meth:`ellipse` (e.g. ``samples``, ``tilt``).

        Raises:
            InputError: The machine has no ``[kinematics]`` path.
        """
        kinematics = machine.kinematics
        if kinematics is None:
            raise InputError.missing("kinematics.semi_axis_x")
        kwargs.setdefault("frequency", machine.drive.frequency)
        kwargs.setdefault("centre", (0.0, machine.geometry.pivot_height))
        return cls.ellipse(a=kinematics.semi_axis_x, b=kinematics.semi_axis_z, alpha=0.0, **kwargs)

    @classmethod
    def spatial_ellipse(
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
    ) -> "PlatformMotion":
        """A spatial machine's motion, its six coordinates (x, y, z, r): one period of
        r(t) = centre + a cos(ωt) u + b sin(ωt) v and a rotation vector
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
            InputError: A value out of range, naming it.
        """
        if not (a >= 0.0 and b >= 0.0):
            raise InputError("a, b", (a, b), "semi-axes >= 0 [m]")
        if not frequency > 0.0:
            raise InputError("frequency", frequency, "a frequency > 0 [Hz]")
        if not (isinstance(samples, int) and samples >= 4):
            raise InputError("samples", samples, "an integer >= 4")
        n = np.asarray(normal, dtype=float)
        if n.shape != (3,) or not np.linalg.norm(n) > 0.0:
            raise InputError("normal", list(np.ravel(normal)), "a 3-vector of length > 0")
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

    @classmethod
    def from_samples(cls, time: np.ndarray, pose: np.ndarray, *, periodic: bool = False) -> "PlatformMotion":
        """Any sampled pose trajectory; derivatives from a cubic spline through the samples.

        Args:
            time: Increasing sample times [s], shape (n,), n >= 4.
            pose: Poses in the chart's coordinates, shape (n, 3) or (n, 6).
            periodic: The samples cover one period, the last equal to the first.

        Raises:
            InputError: Shapes or times do not fit.
        """
        from scipy.interpolate import CubicSpline

        time = np.asarray(time, dtype=float)
        pose = np.asarray(pose, dtype=float)
        if time.ndim != 1 or len(time) < 4 or np.any(np.diff(time) <= 0):
            raise InputError("time", f"{len(time)} samples", "at least 4 strictly increasing times")
        if pose.ndim != 2 or pose.shape[0] != len(time) or pose.shape[1] not in (3, 6):
            raise InputError(
                "pose", f"shape {pose.shape}", f"shape ({len(time)}, 3): x, z, tilt; or ({len(time)}, 6): x, y, z, rotation vector"
            )
        if periodic and not np.allclose(pose[0], pose[-1], rtol=0.0, atol=1e-12):
            raise InputError("pose", "first and last samples differ", "equal first and last poses when periodic")
        spline = CubicSpline(time, pose, axis=0, bc_type="periodic" if periodic else "not-a-knot")
        return cls(time=time, pose=pose, rate=spline(time, 1), acceleration=spline(time, 2))

    def in_world(self) -> "PlatformMotion":
        """A planar motion (x, z, γ) (n, 3) as the six (x, y, z, rotation vector): (x, 0, z, 0, −γ, 0)
        (:data:`~pneuvib.machine.layout.PLANE`), its rates and accelerations alike (the map is linear)."""
        from pneuvib.machine.layout import PLANE

        return PlatformMotion(self.time, self.pose @ PLANE, self.rate @ PLANE, self.acceleration @ PLANE)

    def in_coordinates(self, free: Sequence[int], names: Sequence[str], reference: np.ndarray) -> "PlatformMotion":
        """A spatial motion (n, 6) in a machine's free coordinates only (their places ``free`` among
        the six, ``names`` them all), the others held at ``reference`` (6,); a motion already in them as it is.

        Raises:
            InputError: The motion moves a held coordinate (key ``pose``).
        """
        free = list(free)
        if self.pose.shape[1] == len(free):
            return self
        held = [i for i in range(self.pose.shape[1]) if i not in free]
        moved = [names[i] for i in held if np.ptp(self.pose[:, i]) > HELD_TOLERANCE or abs(self.pose[0, i] - reference[i]) > HELD_TOLERANCE]
        if moved:
            raise InputError(
                "pose",
                "moves " + ", ".join(moved),
                "a motion that keeps the held coordinates (" + ", ".join(names[i] for i in held) + ") at the reference pose",
            )
        return PlatformMotion(self.time, self.pose[:, free], self.rate[:, free], self.acceleration[:, free])

    def __len__(self) -> int:
        return len(self.time)


HELD_TOLERANCE = 1e-12  # [m, rad] a held coordinate's motion taken as none
