"""The steady state by any route: time simulation, periodic collocation, the linear model, and one dispatcher."""

from pneuvib.steady_state.methods import METHODS, SteadyStateEvaluator, steady_state_of
from pneuvib.steady_state.periodic_orbit import PeriodicOrbit, PeriodicSteadyState
from pneuvib.steady_state.steady_motion import SteadyState
from pneuvib.steady_state.time_domain import simulate_machine, steady_state_by_simulation

__all__ = [
    "METHODS",
    "PeriodicOrbit",
    "PeriodicSteadyState",
    "SteadyState",
    "SteadyStateEvaluator",
    "simulate_machine",
    "steady_state_by_simulation",
    "steady_state_of",
]
