"""The machine's reduced dynamics as a named CasADi Function of SX expressions, compiled and exact.

``machine_dynamics(x, t, p) → ẋ`` with x = (x, z, γ, ẋ, ż, γ̇) of the platform
(world x–z plane, z up) and p = (F0 [N], Δφ [rad], k [N/m], c [N s/m],
ω [rad/s]). It is built from the same pieces as
:class:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics`,
written symbolically: the closed-form chart q(y), v = Q ẏ, b = Q̇ ẏ
(:mod:`pneuvib.model.pose_chart`), Pinocchio's inverse dynamics as SX
(:mod:`pneuvib.model.symbolic_inverse_dynamics`) and the one leg-force law
(:meth:`~pneuvib.forces.leg_force_law.LegForceLaw.symbolic_forces`):

    r(ÿ) = Qᵀ (RNEA(q, v, Q ÿ + b) − τ),   M_r = ∂r/∂ÿ,   ÿ = −M_r⁻¹ r(0).

So its Jacobians come from CasADi's algorithmic differentiation, it embeds
in users' CasADi problems as SX (no callback), and CasADi's integrators run
it in C without Python between their steps (:mod:`pneuvib.simulation.reduced_time_simulation`).
It covers the linear springs and the ideal drive; gas springs and the
valve-fed chamber drive are refused (their laws are numerical: the full
chain's time simulation and :class:`ReducedMachineDynamics` take them).
"""

from __future__ import annotations

from typing import Optional

import casadi

from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.machine.parameters import Machine
from pneuvib.model.symbolic_inverse_dynamics import SymbolicInverseDynamics


def machine_dynamics_function(machine: Machine, *, dynamics: Optional[ReducedMachineDynamics] = None) -> casadi.Function:
    """CasADi Function 'machine_dynamics': (x [6], t [1], p [5]) → ẋ [6], SX.

    Args:
        machine: The machine.
        dynamics: Its reduced dynamics, if already built (their model and chart are reused).

    Raises:
        InvalidParameterError: Gas springs (``supports.model = "gas"``) or the valve-fed drive
            (``drive.model = "chamber"``), whose laws are numerical only.
    """
    dynamics = dynamics or ReducedMachineDynamics(machine)
    state, time, parameters = casadi.SX.sym("x", 6), casadi.SX.sym("t"), casadi.SX.sym("p", 5)
    pose, rate, trial = state[:3], state[3:], casadi.SX.sym("acceleration", 3)
    q, tangent, velocity, bias = dynamics.chart.expressions(pose, rate)
    strokes = casadi.vertcat(*(q[i] for i in dynamics.slide_q))
    stroke_rates = casadi.vertcat(*(velocity[i] for i in dynamics.slide_v))
    forces = dynamics.law.symbolic_forces(strokes, stroke_rates, time, parameters)
    tau = casadi.SX.zeros(dynamics.nv)
    for leg, slide in enumerate(dynamics.slide_v):
        tau[int(slide)] = forces[leg]
    inverse_dynamics = SymbolicInverseDynamics(dynamics.model)
    residual = tangent.T @ (inverse_dynamics(q, velocity, tangent @ trial + bias) - tau)  # affine in the trial ÿ
    reduced_mass = casadi.jacobian(residual, trial)
    acceleration = -casadi.solve(reduced_mass, casadi.substitute(residual, trial, casadi.SX.zeros(3)))
    return casadi.Function("machine_dynamics", [state, time, parameters], [casadi.vertcat(rate, acceleration)],
                           ["x", "t", "p"], ["xdot"])
