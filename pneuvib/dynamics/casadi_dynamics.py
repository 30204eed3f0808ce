"""The machine's reduced dynamics as a named CasADi Function of SX expressions, compiled and exact.

``machine_dynamics(x, t, p) → ẋ`` with x = (x, z, γ, ẋ, ż, γ̇) of a planar platform
(world x–z plane, z up) and p = (F0 [N], Δφ [rad], k [N/m], c [N s/m],
ω [rad/s]). It is built from the same pieces as
:class:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics`,
written symbolically: the closed-form chart q(y), v = Q ẏ, b = Q̇ ẏ
(:mod:`pneuvib.model.pose_chart`), Pinocchio's inverse dynamics as SX
(:mod:`pneuvib.model.symbolic_inverse_dynamics`) and the one leg-force law
(:meth:`~pneuvib.forces.leg_force_law.LegForceLaw.symbolic_forces`), as
:mod:`pneuvib.dynamics.reduced_expressions` writes them:

    r(ÿ) = Qᵀ (RNEA(q, v, Q ÿ + b) − τ),   M_r = ∂r/∂ÿ,   ÿ = −M_r⁻¹ r(0).

So its Jacobians come from CasADi's algorithmic differentiation, it embeds
in users' CasADi problems as SX (no callback), and CasADi's integrators run
it in C without Python between their steps (:mod:`pneuvib.simulation.reduced_time_simulation`).
It covers every spring and drive model; with the valve-fed chamber drive the
state carries the chambers' pressures after (y, ẏ).
"""

from __future__ import annotations

from typing import Optional

import casadi

from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.machine.parameters import Machine


def machine_dynamics_function(machine: Machine, *, dynamics: Optional[ReducedMachineDynamics] = None) -> casadi.Function:
    """CasADi Function 'machine_dynamics': (x [2n + a], t [1], p [5]) → ẋ [2n + a], SX.

    Args:
        machine: The machine.
        dynamics: Its reduced dynamics, if already built (their model and chart are reused).
    """
    return (dynamics or ReducedMachineDynamics.of(machine)).function
