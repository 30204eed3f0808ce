"""Time simulation: the closed chain's constraint dynamics (the reference) and the platform's reduced coordinates."""

from pneuvib.simulation.commutator_free_rk4 import CommutatorFreeRK4
from pneuvib.simulation.reduced_time_simulation import ReducedTimeSimulation
from pneuvib.simulation.time_simulation import INTEGRATORS, SimulationSettings, TimeSimulation
from pneuvib.simulation.trajectory import Trajectory

__all__ = ["CommutatorFreeRK4", "INTEGRATORS", "ReducedTimeSimulation", "SimulationSettings", "TimeSimulation", "Trajectory"]
