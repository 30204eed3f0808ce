"""Closed-chain models: a Pinocchio tree plus its loop-closure constraints."""

from pneuvib.model.assembly import assemble, closure_bias, closure_jacobian, closure_violation, project_velocity
from pneuvib.model.closed_chain_model import ClosedChainModel
from pneuvib.model.machine_model import LegJoints, MachineModel

__all__ = [
    "ClosedChainModel",
    "LegJoints",
    "MachineModel",
    "assemble",
    "closure_bias",
    "closure_jacobian",
    "closure_violation",
    "project_velocity",
]
