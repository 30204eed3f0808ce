"""Steady-state analysis: first harmonics and the CM ellipse."""

from pneuvib.steady_state.ellipse import Ellipse, paper_axes, principal_axes
from pneuvib.steady_state.harmonics import first_harmonic
from pneuvib.steady_state.time_domain import SteadyState, simulate_machine, steady_state_by_simulation

__all__ = ["Ellipse", "SteadyState", "first_harmonic", "paper_axes", "principal_axes", "simulate_machine", "steady_state_by_simulation"]
