"""Evaluating one design point: the steady-state ellipse by a chosen method (runs on Dask workers)."""

from __future__ import annotations

import time as clock

METHODS = ("linear", "periodic", "time")  # the steady-state methods a sweep offers (no "auto")
OUTPUTS = ("xa", "za", "phase_x", "phase_z", "a", "b", "alpha_deg", "mean_x", "mean_z")


def evaluate_design(row_id: int, machine_data: dict, overrides: dict, method: str) -> dict:
    """One result row: the row id, the inputs, the ellipse (SI, alpha in degrees) and the wall time.

    A design that fails keeps its row, with ``error`` set and the outputs NaN,
    so a sweep always accounts for every point.
    """
    from pneuvib.exceptions import PneuvibError
    from pneuvib.machine.machine_file import apply_overrides, machine_from_dict
    from pneuvib.steady_state.methods import steady_ellipse

    start = clock.perf_counter()
    row = {"row_id": row_id, **overrides, "method": method, "error": ""}
    try:
        machine = machine_from_dict(apply_overrides(machine_data, overrides))
        result = steady_ellipse(machine, method)
        values, mean = result.ellipse.as_dict(), result.mean
        row.update({key: float(values[key]) for key in OUTPUTS[:7]})
        row.update(mean_x=float(mean[0]), mean_z=float(mean[1]))
    except PneuvibError as error:
        row.update({key: float("nan") for key in OUTPUTS}, error=str(error))
    row["wall_s"] = clock.perf_counter() - start
    return row
