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
    """One CF4 step of q̇ = q·v (on the manifold), v̇ = a(t, q, v) and, optionally, ẇ = g(t, q, v, w).

    Auxiliary states w (e.g. chamber pressures) live in a vector space and
    take the classical RK4 weights, like v.

    Args:
        model: Pinocchio model that defines the configuration manifold.
        acceleration: a(t [s], q, v) → joint accelerations, shape (nv,);
            a(t, q, v, w) when ``auxiliary_rate`` is given.
        auxiliary_rate: g(t, q, v, w) → ẇ, or None without auxiliary states.
    """

    def __init__(self, model: pin.Model, acceleration: AccelerationFunction, auxiliary_rate=None):
        self.model = model
        if auxiliary_rate is None:
            self._rates = lambda t, q, v, w: (acceleration(t, q, v), w)
        else:
            self._rates = lambda t, q, v, w: (acceleration(t, q, v, w), auxiliary_rate(t, q, v, w))

    def step(self, t: float, q: np.ndarray, v: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Advance (q, v) from t to t + h [s] (no auxiliary states)."""
        q_next, v_next, _ = self.step_with_auxiliary(t, q, v, np.zeros(0), h)
        return q_next, v_next

    def step_with_auxiliary(
        self, t: float, q: np.ndarray, v: np.ndarray, w: np.ndarray, h: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Advance (q, v, w) from t to t + h [s]."""
        model, rates = self.model, self._rates
        a1, g1 = rates(t, q, v, w)
        v2, w2 = v + 0.5 * h * a1, w + 0.5 * h * g1
        q2 = pin.integrate(model, q, 0.5 * h * v)
        a2, g2 = rates(t + 0.5 * h, q2, v2, w2)
        v3, w3 = v + 0.5 * h * a2, w + 0.5 * h * g2
        q3 = pin.integrate(model, q, 0.5 * h * v2)
        a3, g3 = rates(t + 0.5 * h, q3, v3, w3)
        v4, w4 = v + h * a3, w + h * g3
        q4 = pin.integrate(model, q2, h * (v3 - 0.5 * v))
        a4, g4 = rates(t + h, q4, v4, w4)
        first = pin.integrate(model, q, h * (v / 4.0 + v2 / 6.0 + v3 / 6.0 - v4 / 12.0))
        q_next = pin.integrate(model, first, h * (-v / 12.0 + v2 / 6.0 + v3 / 6.0 + v4 / 4.0))
        v_next = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        w_next = w + h / 6.0 * (g1 + 2.0 * g2 + 2.0 * g3 + g4)
        return q_next, v_next, w_next
