"""Fourth-order Runge–Kutta on a Pinocchio configuration manifold.

Configurations with rotations (the planar joint's cos γ, sin γ) are not a
vector space, so the scheme moves q only by Pinocchio's exponential update
q ⊕ δ (``pinocchio.integrate``, right-trivialised: q̇ = q·v). It is the
commutator-free method CF4 of Celledoni, Marthinsen and Owren (2003),
written for right-trivialised velocities:

    Q2 = q ⊕ ½h V1,  Q3 = q ⊕ ½h V2,  Q4 = Q2 ⊕ h (V3 − ½V1)
    q⁺ = (q ⊕ h(V1/4 + V2/6 + V3/6 − V4/12)) ⊕ h(−V1/12 + V2/6 + V3/6 + V4/4)

with the stage velocities V_i and the classical RK4 tableau for v. It is
fourth order on the manifold (``tests/test_integrator.py`` measures it) and
needs no dexp⁻¹, so no linear solves.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import pinocchio as pin

AccelerationFunction = Callable[[float, np.ndarray, np.ndarray], np.ndarray]


class CommutatorFreeRK4:
    """One CF4 step of q̇ = q·v (on the manifold), v̇ = a(t, q, v).

    Args:
        model: Pinocchio model that defines the configuration manifold.
        acceleration: a(t [s], q, v) → joint accelerations, shape (nv,).
    """

    def __init__(self, model: pin.Model, acceleration: AccelerationFunction):
        self.model = model
        self.acceleration = acceleration

    def step(self, t: float, q: np.ndarray, v: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance (q, v) from t to t + h [s]."""
        model, acceleration = self.model, self.acceleration
        a1 = acceleration(t, q, v)
        v2 = v + 0.5 * h * a1
        q2 = pin.integrate(model, q, 0.5 * h * v)
        a2 = acceleration(t + 0.5 * h, q2, v2)
        v3 = v + 0.5 * h * a2
        q3 = pin.integrate(model, q, 0.5 * h * v2)
        a3 = acceleration(t + 0.5 * h, q3, v3)
        v4 = v + h * a3
        q4 = pin.integrate(model, q2, h * (v3 - 0.5 * v))
        a4 = acceleration(t + h, q4, v4)
        first = pin.integrate(model, q, h * (v / 4.0 + v2 / 6.0 + v3 / 6.0 - v4 / 12.0))
        q_next = pin.integrate(model, first, h * (-v / 12.0 + v2 / 6.0 + v3 / 6.0 + v4 / 4.0))
        v_next = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        return q_next, v_next
