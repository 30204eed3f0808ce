"""Dynamics: leg forces and the closed-chain equations of motion."""

from pneuvib.dynamics.closed_chain_dynamics import ClosedChainDynamics
from pneuvib.dynamics.leg_forces import ForceParameters, LegForces
from pneuvib.dynamics.machine_dynamics import MachineDynamics

__all__ = ["ClosedChainDynamics", "ForceParameters", "LegForces", "MachineDynamics"]
