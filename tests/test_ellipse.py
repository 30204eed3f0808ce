"""The paper's Eqs. (3)-(5) against principal axes, and first-harmonic extraction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneuvib.ellipse import Ellipse, first_harmonic, paper_axes, principal_axes


@pytest.mark.parametrize("seed", range(20))
def test_paper_equations_agree_with_principal_axes(seed):
    rng = np.random.default_rng(seed)
    xa, za = rng.uniform(1e-4, 3e-3, size=2)
    phase_x, phase_z = rng.uniform(-math.pi, math.pi, size=2)
    a, b, alpha = paper_axes(xa, phase_x, za, phase_z)
    a_svd, b_svd, alpha_svd = principal_axes(xa, phase_x, za, phase_z)
    assert a >= b
    assert (a, b) == pytest.approx((a_svd, b_svd), rel=1e-10)
    if a - b > 1e-9 * a:  # a circle has no axis direction
        assert math.sin(alpha - alpha_svd) == pytest.approx(0.0, abs=1e-9)


def test_axes_against_a_sampled_ellipse():
    """Brute force: the farthest and nearest points of the sampled curve."""
    xa, phase_x, za, phase_z = 2.5e-3, 0.3, 0.5e-3, 1.4
    theta = np.linspace(0, 2 * np.pi, 200001)
    points = np.column_stack([xa * np.cos(theta + phase_x), za * np.cos(theta + phase_z)])
    radius = np.linalg.norm(points, axis=1)
    a, b, alpha = paper_axes(xa, phase_x, za, phase_z)
    assert a == pytest.approx(radius.max(), rel=1e-9)
    assert b == pytest.approx(radius.min(), rel=1e-9)
    far = points[np.argmax(radius)]
    assert math.sin(alpha - math.atan2(far[1], far[0])) == pytest.approx(0.0, abs=1e-5)


def test_closed_form_cases():
    # in quadrature: the axes are the amplitudes, along x
    assert paper_axes(2e-3, 0.0, 1e-3, math.pi / 2) == pytest.approx((2e-3, 1e-3, 0.0))
    # in phase: a line at atan(za/xa), b = 0
    a, b, alpha = paper_axes(3e-3, 0.2, 4e-3, 0.2)
    assert (a, b, alpha) == pytest.approx((5e-3, 0.0, math.atan2(4, 3)), abs=1e-12)
    assert principal_axes(3e-3, 0.2, 4e-3, 0.2) == pytest.approx((5e-3, 0.0, math.atan2(4, 3)), abs=1e-12)


def test_first_harmonic_of_a_distorted_signal():
    omega = 2 * math.pi * 16
    t = np.arange(64) / 64 / 16 + 0.37
    signal = 0.25 + 1.3e-3 * np.cos(omega * t + 0.7) + 2e-4 * np.cos(2 * omega * t - 1) + 1e-5 * np.sin(5 * omega * t)
    mean, amplitude, phase = first_harmonic(t, signal, omega)
    assert (mean, amplitude, phase) == pytest.approx((0.25, 1.3e-3, 0.7), rel=1e-12)


def test_ellipse_dict_is_json_ready():
    e = Ellipse.from_harmonics(1e-3, 0.1, 2e-3, 1.0)
    values = e.as_dict()
    assert set(values) == {"xa", "za", "phase_x", "phase_z", "a", "b", "alpha_deg"}
    assert values["alpha_deg"] == pytest.approx(math.degrees(e.alpha))
