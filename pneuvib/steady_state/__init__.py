"""The steady state by any route: time simulation, periodic collocation, the linear model, and one dispatcher."""

from pneuvib.steady_state.methods import METHODS, MethodResult, SteadyStateEvaluator, steady_ellipse
from pneuvib.steady_state.periodic_orbit import PeriodicOrbit, PeriodicSteadyState
from pneuvib.steady_state.time_domain import SteadyState, simulate_machine, steady_state_by_simulation

__all__ = [
    "METHODS",
    "MethodResult",
    "PeriodicOrbit",
    "PeriodicSteadyState",
    "SteadyState",
    "SteadyStateEvaluator",
    "simulate_machine",
    "steady_ellipse",
    "steady_state_by_simulation",
]
