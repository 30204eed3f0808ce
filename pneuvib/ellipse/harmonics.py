"""Harmonics of one sampled period: the first harmonic, and a Fourier series to evaluate between samples."""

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


def fourier(times: np.ndarray, samples: np.ndarray, angular_frequency: float, order: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(the mean, shape (k,), the coefficients C_m of m = 1..order, shape (order, k)) of uniform
    ``samples`` (n, k) over one period, x(t) = mean + Σ Re(C_m e^{imωt}) (at most n/2 − 1 harmonics)."""
    order = min(order, len(times) // 2 - 1)
    m = np.arange(1, order + 1)
    weights = np.exp(-1j * angular_frequency * np.outer(m, np.asarray(times, dtype=float))) * 2.0 / len(times)
    return np.asarray(samples, dtype=float).mean(axis=0), weights @ np.asarray(samples, dtype=float)


def series_at(mean: np.ndarray, coefficients: np.ndarray, angular_frequency: float, times) -> np.ndarray:
    """mean + Σ Re(C_m e^{imωt}) at ``times`` (j,), shape (j, k)."""
    phases = np.exp(1j * angular_frequency * np.outer(np.atleast_1d(times), np.arange(1, len(coefficients) + 1)))
    return mean + np.real(phases @ coefficients)
