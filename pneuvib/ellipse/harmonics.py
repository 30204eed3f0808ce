"""First-harmonic extraction from one sampled period."""

from __future__ import annotations

import numpy as np


def first_harmonic(time: np.ndarray, signal: np.ndarray, angular_frequency: float) -> tuple[float, float, float]:
    """Mean, amplitude and phase of a periodic signal's first harmonic.

    Fits signal ≈ mean + amplitude cos(ω t + phase) by the discrete Fourier
    coefficient over exactly one period of uniform samples (the endpoint
    excluded), which is exact for the first harmonic of a sampled periodic
    signal whose harmonics stay below the Nyquist limit.

    Args:
        time: n uniform sample times covering one period [s], shape (n,).
        signal: Samples [any unit], shape (n,).
        angular_frequency: ω [rad/s].

    Returns:
        (mean, amplitude ≥ 0, phase [rad]).
    """
    time = np.asarray(time, dtype=float)
    signal = np.asarray(signal, dtype=float)
    coefficient = 2.0 * np.mean(signal * np.exp(-1j * angular_frequency * time))
    return float(np.mean(signal)), float(np.abs(coefficient)), float(np.angle(coefficient))
