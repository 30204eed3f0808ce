"""Accuracy map of the linear model: its ellipse against the nonlinear periodic orbit.

Over the ±30 % design box (its corners) and over growing force amplitude;
reports where the error passes 0.1 % and 1 %, as a function of the largest
stroke amplitude (what `simulate --method auto` checks).
Run: python benchmarks/linear_accuracy.py
"""

from __future__ import annotations

import itertools

import numpy as np

from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.steady_state import PeriodicOrbit
from pneuvib.linear import VALIDATED_STROKE_AMPLITUDE, LinearModel
from pneuvib.machine import load_machine


def main():
    machine = load_machine()
    orbit = PeriodicOrbit(machine)
    nominal = nominal_vector(machine)

    def compare(p):
        linear = LinearModel(machine, p, dynamics=orbit.dynamics).response()
        exact = orbit.solve(p).ellipse
        error = max(abs(getattr(linear.ellipse, k) / getattr(exact, k) - 1) for k in ("xa", "za", "a", "b"))
        return error, float(np.max(linear.stroke_amplitudes))

    print("corners of the ±30 % box (F0, dphi, k factors): error, largest stroke amplitude")
    for factors in itertools.product((0.7, 1.3), repeat=3):
        p = nominal.copy()
        p[:3] *= factors
        error, stroke = compare(p)
        print(f"  {factors}: {error:.1e}, {stroke * 1e3:.2f} mm")
    print("growing force amplitude (nominal phase and stiffness):")
    samples = []
    for force in (100, 325, 650, 845, 1300, 2000, 2600):
        p = nominal.copy()
        p[0] = force
        error, stroke = compare(p)
        samples.append((stroke, error))
        print(f"  F0 = {force:5.0f} N: error {error:.1e}, largest stroke amplitude {stroke * 1e3:.2f} mm")
    strokes, errors = np.array(samples).T
    coefficient = np.exp(np.mean(np.log(errors / strokes**2)))  # error ≈ c A²
    for level in (1e-3, 1e-2):
        print(
            f"error passes {level:.1%} at a stroke amplitude of about {np.sqrt(level / coefficient) * 1e3:.1f} mm "
            f"(the cylinders allow {machine.stroke_limits.longest * 1e3:.1f} mm)"
        )
    print(
        f"simulate --method auto trusts the linear model up to {VALIDATED_STROKE_AMPLITUDE * 1e3:.1f} mm "
        f"(error {coefficient * VALIDATED_STROKE_AMPLITUDE**2:.1e})"
    )


if __name__ == "__main__":
    main()
