"""Evaluating a chunk of design points: the steady-state ellipse by a chosen method (runs on Dask workers)."""

from __future__ import annotations

import time as clock

METHODS = ("linear", "periodic", "time")  # the steady-state methods a sweep offers (no "auto")
OUTPUTS = ("xa", "za", "phase_x", "phase_z", "a", "b", "alpha_deg", "mean_x", "mean_z")


def evaluate_designs(points: list[tuple[int, dict]], machine_data: dict, method: str) -> list[dict]:
    """One result row per (row id, overrides): the row id, the inputs, the ellipse (SI, alpha in
    degrees) and the chunk's wall time per design.

    Designs of one geometry share their models (see ``SteadyStateEvaluator``).
    A design that fails keeps its row, with ``error`` set and the outputs NaN,
    so a sweep always accounts for every point.
    """
    from pneuvib.exceptions import PneuvibError
    from pneuvib.machine.machine_file import apply_overrides, machine_from_dict
    from pneuvib.steady_state.methods import SteadyStateEvaluator

    start = clock.perf_counter()
    rows, machines = [], []
    for row_id, overrides in points:
        rows.append({"row_id": row_id, **overrides, "method": method, "error": ""})
        try:
            machines.append(machine_from_dict(apply_overrides(machine_data, overrides)))
        except PneuvibError as error:
            machines.append(error)
    valid = [m for m in machines if not isinstance(m, PneuvibError)]
    results = iter(SteadyStateEvaluator(method).ellipses(valid))
    for row, machine in zip(rows, machines):
        result = machine if isinstance(machine, PneuvibError) else next(results)
        if isinstance(result, PneuvibError):
            row.update({key: float("nan") for key in OUTPUTS}, error=str(result))
            continue
        values, mean = result.ellipse.as_dict(), result.mean
        row.update({key: float(values[key]) for key in OUTPUTS[:7]})
        row.update(mean_x=float(mean[0]), mean_z=float(mean[1]))
    wall = (clock.perf_counter() - start) / max(len(rows), 1)
    for row in rows:
        row["wall_s"] = wall
    return rows
