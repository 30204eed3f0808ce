"""The steady state of any machine by any of pneuvib's methods, behind one call.

``time`` simulates transients away, ``periodic`` solves the periodic orbit
by collocation, ``linear`` uses the linearised model, and ``auto`` takes the
linear model inside its validated range and the time simulation outside it.
"""

from __future__ import annotations

import dataclasses
import time as clock
from typing import Optional, Sequence, Union

import numpy as np

from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.exceptions import ComputationError, InputError, PneuvibError
from pneuvib.linear.linear_model import VALIDATED_STROKE_AMPLITUDE, LinearModel, check_stable, linear_range, within_validated_range
from pneuvib.machine.design_parameters import OMEGA, geometry_of, nominal_vector
from pneuvib.machine.parameters import Machine
from pneuvib.simulation.time_simulation import SimulationSettings
from pneuvib.steady_state.periodic_orbit import PeriodicOrbit
from pneuvib.steady_state.steady_motion import SteadyState
from pneuvib.steady_state.time_domain import simulate_machine

METHODS = ("time", "periodic", "linear", "auto")
KEPT_MODELS = 16  # geometries whose models an evaluator keeps


class SteadyStateEvaluator:
    """Steady states of many designs by one method, each geometry's models built once, for machines
    of either mobility.

    Designs that differ only in the design parameters p = (F0, Δφ, k, c, ω)
    share one reduced model (``linear``, whose static equilibria are solved
    together, and ``auto``) or one collocation (``periodic``); ``time``
    simulates each design on its own.

    Args:
        method: One of ``METHODS``.
        settings: The time simulation's settings.
        tolerance: The time simulation's relative period-to-period change that counts as steady.
        max_periods: The time simulation's most periods.
        harmonics: Harmonics of the periodic collocation; None takes its default.
    """

    def __init__(
        self,
        method: str,
        *,
        settings: Optional[SimulationSettings] = None,
        tolerance: float = 1e-6,
        max_periods: int = 200,
        harmonics: Optional[int] = None,
    ):
        if method not in METHODS:
            raise InputError("method", method, "one of " + ", ".join(METHODS))
        self.method = method
        self.settings, self.tolerance, self.max_periods, self.harmonics = settings, tolerance, max_periods, harmonics
        self._models = {}  # (geometry, kind) → reduced dynamics or periodic orbit
        self._linear = {}  # machine → its linear model, from the last steady_states() (for modes())

    def steady_states(self, machines: Sequence[Machine]) -> list[Union[SteadyState, PneuvibError]]:
        """One result per machine, in order; a design that fails gives its error instead."""
        results: list = [None] * len(machines)
        self._linear = {}
        groups: dict = {}
        for index, machine in enumerate(machines):
            groups.setdefault(geometry_of(machine), []).append(index)
        for key, indices in groups.items():
            start = clock.perf_counter()
            group = self._group([machines[i] for i in indices], key)
            wall = (clock.perf_counter() - start) / len(indices)  # the geometry's models and its designs' solves, per design
            for index, result in zip(indices, group):
                results[index] = result if isinstance(result, PneuvibError) else dataclasses.replace(result, wall_s=wall)
        return results

    def _group(self, machines: list[Machine], key: Machine) -> list:
        if self.method == "time":
            return [self._guarded(self._by_time_simulation, m, "") for m in machines]
        if self.method == "periodic":
            try:
                orbit = self._model(key, PeriodicOrbit, harmonics=self.harmonics)
                states = orbit.solve_batch(np.array([nominal_vector(m) for m in machines]))
            except PneuvibError as error:
                if len(machines) == 1:
                    return [error]
                return [result for m in machines for result in self._group([m], key)]  # find which design fails
            return [self._guarded(self._periodic, state, machine, key) for state, machine in zip(states, machines)]
        try:
            dynamics = self._model(key, ReducedMachineDynamics)
            models = LinearModel.for_designs(key, np.array([nominal_vector(m) for m in machines]), dynamics=dynamics)
        except PneuvibError as error:
            if len(machines) == 1:
                return [error]
            return [result for m in machines for result in self._group([m], key)]  # find which design fails
        self._linear.update(zip(machines, models))
        return [self._guarded(self._from_linear, m, model) for m, model in zip(machines, models)]

    def modes(self, machine: Machine):
        """The linear model's modes of ``machine`` (for the feasibility report's resonance item), on
        the reduced dynamics this evaluator keeps for its geometry (the linear model the last
        :meth:`steady_states` solved for it, if any)."""
        if machine in self._linear:  # solved with the design's ellipse
            return self._linear[machine].modes()
        dynamics = self._model(geometry_of(machine), ReducedMachineDynamics)
        return LinearModel(machine, nominal_vector(machine), dynamics=dynamics).modes()

    def reduced_dynamics(self, geometry: Machine) -> ReducedMachineDynamics:
        """The reduced dynamics of ``geometry`` (:func:`geometry_of` a machine), built once."""
        return self._model(geometry, ReducedMachineDynamics)

    def _model(self, key: Machine, kind, **options):
        """The geometry's model of ``kind`` (reduced dynamics or periodic orbit), built once; the
        last ``KEPT_MODELS`` geometries are kept (a geometry sweep passes through many)."""
        if (key, kind) not in self._models:
            built = [model for (other_key, other), model in self._models.items() if other is kind and type(other_key) is type(key)]
            if len(self._models) >= KEPT_MODELS:
                del self._models[next(iter(self._models))]  # the oldest; the newest stays the template of the next
            if kind is ReducedMachineDynamics:  # another geometry of the mobility: its Pinocchio model updated, not rebuilt
                self._models[key, kind] = built[-1].with_geometry(key) if built else ReducedMachineDynamics.of(key)
            else:
                self._models[key, kind] = kind(key, dynamics=self._model(key, ReducedMachineDynamics), **options)
        return self._models[key, kind]

    @staticmethod
    def _guarded(function, *args):
        try:
            return _finite(function(*args))
        except PneuvibError as error:
            return error
        except (ArithmeticError, np.linalg.LinAlgError) as error:
            return ComputationError.numerical(
                "the steady state",
                f"{type(error).__name__}: {error}",
                "the machine values may be out of any physical range: check them, or try another method",
            )

    def _from_linear(self, machine: Machine, model) -> SteadyState:
        check_stable(model.damped_modes(), "linear steady state")
        response = model.response()
        if self.method == "linear" or within_validated_range(response):
            chart = model.dynamics.chart
            return SteadyState(
                method="linear",
                period=PlatformPeriod.from_harmonics(response.equilibrium, response.amplitudes, model.parameters[OMEGA]),
                cm_axes=chart.cm_axes,
                tilt_axis=chart.tilt_axis,
                turn_axes=chart.turn_axes,
                note="inside the linear model's validated range" if self.method == "auto" else "",
                details={"linear_range": linear_range(response, machine)},
            )
        note = (
            f"largest stroke amplitude {np.max(response.stroke_amplitudes) * 1e3:.2f} mm is beyond the linear "
            f"model's validated {VALIDATED_STROKE_AMPLITUDE * 1e3:.1f} mm"
        )
        return self._by_time_simulation(machine, note)

    def _periodic(self, state, machine: Machine, key: Machine) -> SteadyState:
        if state.stable is False:  # about an unstable equilibrium a periodic orbit is no steady state: say why, with the rates
            dynamics = self._model(key, ReducedMachineDynamics)
            check_stable(LinearModel(machine, nominal_vector(machine), dynamics=dynamics).damped_modes(), "periodic steady state")
        if not state.success:
            raise ComputationError.no_convergence("periodic orbit", state.iterations, state.residual, state.status)
        return self._model(key, PeriodicOrbit, harmonics=self.harmonics).steady_state(state)

    def _by_time_simulation(self, machine: Machine, note: str) -> SteadyState:
        result = simulate_machine(machine, self.settings, tolerance=self.tolerance, max_periods=self.max_periods)
        return dataclasses.replace(result, note=note)


def steady_state_of(
    machine: Machine,
    method: str,
    *,
    settings: Optional[SimulationSettings] = None,
    tolerance: float = 1e-6,
    max_periods: int = 200,
) -> SteadyState:
    """The steady state of any machine, planar or spatial, by ``method``.

    Args:
        machine: The machine.
        method: One of ``METHODS``.
        settings: The time simulation's settings.
        tolerance: The time simulation's relative period-to-period change that counts as steady.
        max_periods: The time simulation's most periods.

    Raises:
        ComputationError: The time simulation or the periodic solve did not converge.
    """
    (result,) = SteadyStateEvaluator(method, settings=settings, tolerance=tolerance, max_periods=max_periods).steady_states([machine])
    if isinstance(result, PneuvibError):
        raise result
    return result


def _finite(result: SteadyState) -> SteadyState:
    """The result, if its poses are finite.

    Raises:
        ComputationError: They are not.
    """
    if not np.all(np.isfinite(result.period.poses)):
        raise ComputationError.numerical(
            f"the {result.method} steady state",
            "non-finite poses",
            "the machine values may be out of any physical range: check them, or try another method",
        )
    return result
