"""One period of the platform's steady motion, as every steady-state route can give it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PlatformPeriod:
    """Platform poses over one period of the steady state, at uniform times (endpoint excluded).

    Coordinates: a planar machine's (x [m], z [m], γ [rad]), the platform CM in the world x–z plane
    (z up) and its tilt, or a spatial machine's (x, y, z [m], the attitude's rotation vector [rad]);
    times on the same origin as every reported phase (the drive's t = 0).

    Attributes:
        times: Sample times [s], shape (n,).
        poses: Poses at those times, shape (n, 3) or (n, 6).
        angular_frequency: ω [rad/s].
    """

    times: np.ndarray
    poses: np.ndarray
    angular_frequency: float

    @classmethod
    def from_harmonics(cls, mean: np.ndarray, amplitudes: np.ndarray, angular_frequency: float, samples: int = 16) -> "PlatformPeriod":
        """y = ȳ + Re(Y e^{iωt}) sampled over one period (the linear model's steady state)."""
        times = 2.0 * np.pi * np.arange(samples) / (samples * angular_frequency)
        poses = np.asarray(mean, dtype=float) + np.real(np.outer(np.exp(1j * angular_frequency * times), amplitudes))
        return cls(times, poses, float(angular_frequency))

    def at(self, times) -> np.ndarray:
        """The poses at ``times`` [s] (any, the period repeating), from the samples' Fourier series, shape (k, 3 or 6)."""
        from pneuvib.ellipse.harmonics import fourier, series_at

        return series_at(*fourier(self.times, self.poses, self.angular_frequency), self.angular_frequency, times)

    @property
    def mean_pose(self) -> np.ndarray:
        """The poses' mean over the period, shape (3,)."""
        return self.poses.mean(axis=0)
