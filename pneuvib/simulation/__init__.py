"""Time simulation of the closed-chain dynamics."""

from pneuvib.simulation.commutator_free_rk4 import CommutatorFreeRK4
from pneuvib.simulation.time_simulation import SimulationSettings, TimeSimulation
from pneuvib.simulation.trajectory import Trajectory

__all__ = ["CommutatorFreeRK4", "SimulationSettings", "TimeSimulation", "Trajectory"]
