"""Evaluating one design point: the steady-state ellipse by a chosen method (runs on Dask workers)."""

from __future__ import annotations

import time as clock

METHODS = ("linear", "periodic", "time")
OUTPUTS = ("xa", "za", "phase_x", "phase_z", "a", "b", "alpha_deg", "mean_x", "mean_z")


def evaluate_design(row_id: int, machine_data: dict, overrides: dict, method: str) -> dict:
    """One result row: the row id, the inputs, the ellipse (SI, alpha in degrees) and the wall time.

    A design that fails keeps its row, with ``error`` set and the outputs NaN,
    so a sweep always accounts for every point.
    """
    from pneuvib.exceptions import PneuvibError
    from pneuvib.machine.machine_file import apply_overrides, machine_from_dict

    start = clock.perf_counter()
    row = {"row_id": row_id, **overrides, "method": method, "error": ""}
    try:
        machine = machine_from_dict(apply_overrides(machine_data, overrides))
        ellipse, mean = _steady_state(machine, method)
        values = ellipse.as_dict()
        row.update({key: float(values[key]) for key in OUTPUTS[:7]})
        row.update(mean_x=float(mean[0]), mean_z=float(mean[1]))
    except PneuvibError as error:
        row.update({key: float("nan") for key in OUTPUTS}, error=str(error))
    row["wall_s"] = clock.perf_counter() - start
    return row


def _steady_state(machine, method: str):
    if method == "linear":
        from pneuvib.linear.linear_model import LinearModel

        response = LinearModel(machine).response()
        return response.ellipse, response.mean
    if method == "periodic":
        from pneuvib.differentiable.periodic_orbit import PeriodicOrbit

        state = PeriodicOrbit(machine).solve()
        if not state.success:
            from pneuvib.exceptions import SteadyStateNotReachedError

            raise SteadyStateNotReachedError(state.iterations, state.residual, 1e-9)
        return state.ellipse, state.mean
    from pneuvib.steady_state.time_domain import simulate_machine

    result = simulate_machine(machine)
    return result.ellipse, result.mean
