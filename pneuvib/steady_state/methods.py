"""The steady-state ellipse by any of pneuvib's methods, behind one call.

``time`` simulates transients away, ``periodic`` solves the periodic orbit
by collocation, ``linear`` uses the linearised model, and ``auto`` takes the
linear model inside its validated range and the time simulation outside it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from pneuvib.exceptions import InvalidParameterError, SteadyStateNotReachedError
from pneuvib.machine.parameters import Machine
from pneuvib.simulation.time_simulation import SimulationSettings
from pneuvib.steady_state.ellipse import Ellipse

METHODS = ("time", "periodic", "linear", "auto")


@dataclass(frozen=True)
class MethodResult:
    """An ellipse and how it was obtained.

    Attributes:
        ellipse: First-harmonic CM ellipse (world x–z plane, z up).
        mean: Centre of oscillation (x̄, z̄) [m], shape (2,).
        method: The method used ("auto" resolves to "linear" or "time").
        note: Why "auto" chose what it did; empty otherwise.
        details: Method-specific figures (periods, closure violation,
            collocation residual, IPOPT iterations), JSON-ready.
    """

    ellipse: Ellipse
    mean: np.ndarray
    method: str
    note: str = ""
    details: dict = field(default_factory=dict)


def steady_ellipse(
    machine: Machine,
    method: str,
    *,
    settings: Optional[SimulationSettings] = None,
    tolerance: float = 1e-6,
    max_periods: int = 200,
) -> MethodResult:
    """The steady-state ellipse of ``machine`` by ``method``.

    Args:
        machine: The machine.
        method: One of ``METHODS``.
        settings, tolerance, max_periods: For the time simulation.

    Raises:
        SteadyStateNotReachedError: The time simulation or the periodic solve did not converge.
    """
    if method not in METHODS:
        raise InvalidParameterError("method", method, "one of " + ", ".join(METHODS))
    if method in ("linear", "auto"):
        from pneuvib.linear.linear_model import VALIDATED_STROKE_AMPLITUDE, LinearModel, within_validated_range

        response = LinearModel(machine).response()
        if method == "linear" or within_validated_range(response):
            note = "inside the linear model's validated range" if method == "auto" else ""
            return MethodResult(response.ellipse, response.mean, "linear", note, {"periods": None, "max_constraint_violation": None})
        note = (
            f"largest stroke amplitude {np.max(response.stroke_amplitudes) * 1e3:.2f} mm is beyond the linear "
            f"model's validated {VALIDATED_STROKE_AMPLITUDE * 1e3:.1f} mm"
        )
        return _by_time_simulation(machine, settings, tolerance, max_periods, note)
    if method == "periodic":
        from pneuvib.differentiable.periodic_orbit import PeriodicOrbit

        state = PeriodicOrbit(machine).solve()
        if not state.success:
            raise SteadyStateNotReachedError(state.iterations, state.residual, 1e-9)
        details = {"periods": None, "max_constraint_violation": None, "collocation_residual": state.residual,
                   "ipopt_iterations": state.iterations}
        return MethodResult(state.ellipse, state.mean, "periodic", "", details)
    return _by_time_simulation(machine, settings, tolerance, max_periods, "")


def _by_time_simulation(machine, settings, tolerance, max_periods, note) -> MethodResult:
    from pneuvib.steady_state.time_domain import simulate_machine

    result = simulate_machine(machine, settings, tolerance=tolerance, max_periods=max_periods)
    details = {"periods": result.periods, "max_constraint_violation": result.max_constraint_violation}
    return MethodResult(result.ellipse, result.mean, "time", note, details)
