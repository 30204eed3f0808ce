"""Dynamics routes: the full chain (Pinocchio's constraint dynamics) and the reduced, differentiable one."""

from pneuvib.dynamics.closed_chain_dynamics import ClosedChainDynamics
from pneuvib.dynamics.machine_dynamics import MachineDynamics

__all__ = ["ClosedChainDynamics", "MachineDynamics"]
