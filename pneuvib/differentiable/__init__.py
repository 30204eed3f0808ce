"""Differentiable dynamics for CasADi: exact derivatives, named Functions, the periodic orbit."""

from pneuvib.differentiable.casadi_callbacks import JacobianCallback
from pneuvib.differentiable.casadi_dynamics import closed_chain_dynamics_function, machine_dynamics_function
from pneuvib.differentiable.constrained_dynamics_derivatives import ConstrainedDynamicsDerivatives
from pneuvib.differentiable.periodic_orbit import PeriodicOrbit, PeriodicSteadyState
from pneuvib.differentiable.reduced_machine_dynamics import PARAMETER_NAMES, ReducedMachineDynamics, nominal_parameters

__all__ = [
    "ConstrainedDynamicsDerivatives",
    "JacobianCallback",
    "PARAMETER_NAMES",
    "PeriodicOrbit",
    "PeriodicSteadyState",
    "ReducedMachineDynamics",
    "closed_chain_dynamics_function",
    "machine_dynamics_function",
    "nominal_parameters",
]
