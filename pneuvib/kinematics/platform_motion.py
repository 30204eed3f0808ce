"""Prescribed platform motions, sampled with their first and second derivatives.

Coordinates: the pose is (x [m], z [m], γ [rad]), the platform CM's world
position in the x–z plane (z up) and its tilt, counter-clockwise with x to
the right and z up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from pneuvib.exceptions import InvalidParameterError, MissingKeyError
from pneuvib.machine.parameters import Machine


@dataclass(frozen=True)
class PlatformMotion:
    """A sampled platform trajectory.

    Attributes:
        time: Sample times [s], shape (n,).
        pose: (x [m], z [m], γ [rad]), shape (n, 3).
        rate: Time derivative of ``pose`` [m/s, m/s, rad/s], shape (n, 3).
        acceleration: Second time derivative [m/s², m/s², rad/s²], shape (n, 3).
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
            InvalidParameterError: A semi-axis is negative, the frequency is not positive.
        """
        for key, value in (("ellipse.a", a), ("ellipse.b", b), ("tilt_amplitude", tilt_amplitude)):
            if not (value >= 0 and math.isfinite(value)):
                raise InvalidParameterError(key, value, "a finite number >= 0")
        if not frequency > 0:
            raise InvalidParameterError("frequency", frequency, "a number > 0 [Hz]")
        if time is None:
            if not (isinstance(samples, int) and samples >= 4):
                raise InvalidParameterError("samples", samples, "an integer >= 4")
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
            MissingKeyError: The machine has no ``[kinematics]`` path.
        """
        kinematics = machine.kinematics
        if kinematics is None:
            raise MissingKeyError("kinematics.semi_axis_x")
        kwargs.setdefault("frequency", machine.drive.frequency)
        kwargs.setdefault("centre", (0.0, machine.geometry.pivot_height))
        return cls.ellipse(a=kinematics.semi_axis_x, b=kinematics.semi_axis_z, alpha=0.0, **kwargs)

    @classmethod
    def from_samples(cls, time: np.ndarray, pose: np.ndarray, *, periodic: bool = False) -> "PlatformMotion":
        """Any sampled pose trajectory; derivatives from a cubic spline through the samples.

        Args:
            time: Increasing sample times [s], shape (n,), n >= 4.
            pose: Poses (x, z, γ), shape (n, 3).
            periodic: The samples cover one period, the last equal to the first.

        Raises:
            InvalidParameterError: Shapes or times do not fit.
        """
        from scipy.interpolate import CubicSpline

        time = np.asarray(time, dtype=float)
        pose = np.asarray(pose, dtype=float)
        if time.ndim != 1 or len(time) < 4 or np.any(np.diff(time) <= 0):
            raise InvalidParameterError("time", f"{len(time)} samples", "at least 4 strictly increasing times")
        if pose.shape != (len(time), 3):
            raise InvalidParameterError("pose", f"shape {pose.shape}", f"shape ({len(time)}, 3): x, z, tilt")
        if periodic and not np.allclose(pose[0], pose[-1], rtol=0.0, atol=1e-12):
            raise InvalidParameterError("pose", "first and last samples differ", "equal first and last poses when periodic")
        spline = CubicSpline(time, pose, axis=0, bc_type="periodic" if periodic else "not-a-knot")
        return cls(time=time, pose=pose, rate=spline(time, 1), acceleration=spline(time, 2))

    def __len__(self) -> int:
        return len(self.time)
