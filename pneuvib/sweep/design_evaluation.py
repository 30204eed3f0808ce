"""Evaluating a chunk of design points: the steady-state ellipse by a chosen method (runs on Dask workers)."""

from __future__ import annotations

import time as clock

from pneuvib.ellipse.ellipse import REPORTED_OUTPUTS

OUTPUTS = REPORTED_OUTPUTS + ("mean_x", "mean_z")  # a row's outputs: SI, α1 in degrees


def evaluate_designs(points: list[tuple[str, dict]], machine_data: dict, method: str, options: dict) -> list[dict]:
    """One result row per (design key, overrides): the key, the inputs, the ellipse (SI, alpha in
    degrees), the feasibility columns (``feasible``, per item ``<item>_ok`` and ``<item>_margin``, and
    the foundation loads' ``foundation_<force_x|force_z|moment_y>_<mean|amplitude|peak>``) and the
    chunk's wall time per design.

    ``options`` are the method's (see ``METHOD_OPTIONS``).

    Designs of one geometry share their models (see ``SteadyStateEvaluator``).
    A design that fails keeps its row, with ``error`` set and the outputs NaN,
    so a sweep always accounts for every point.
    """
    from pneuvib.exceptions import PneuvibError
    from pneuvib.feasibility.feasibility_report import feasibility_report
    from pneuvib.simulation.time_simulation import SimulationSettings
    from pneuvib.steady_state.methods import SteadyStateEvaluator

    start = clock.perf_counter()
    rows = [{"design_key": key, **overrides, "method": method, "error": ""} for key, overrides in points]
    machines = _design_machines([overrides for _, overrides in points], machine_data)
    valid = [m for m in machines if not isinstance(m, PneuvibError)]
    options = dict(options)
    if "steps_per_period" in options:
        options["settings"] = SimulationSettings(steps_per_period=options.pop("steps_per_period"))
    evaluator = SteadyStateEvaluator(method, **options)
    results = iter(evaluator.ellipses(valid))
    for row, machine in zip(rows, machines):
        result = machine if isinstance(machine, PneuvibError) else next(results)
        if isinstance(result, PneuvibError):
            row.update({key: float("nan") for key in OUTPUTS}, error=str(result))
            continue
        row.update({key: float(value) for key, value in result.ellipse.as_dict().items()})
        row.update(mean_x=float(result.mean[0]), mean_z=float(result.mean[1]))
        try:
            modes = evaluator.modes(machine)
        except PneuvibError:
            modes = None  # no equilibrium to linearise about: the resonance item says so
        report = feasibility_report(machine, result.period, modes=modes) if modes is not None else feasibility_report(machine, result.period)
        row.update(report.columns())
    wall = (clock.perf_counter() - start) / max(len(rows), 1)
    for row in rows:
        row["wall_s"] = wall
    return rows


def _design_machines(designs: list[dict], machine_data: dict) -> list:
    """Each design's machine, or the error that stops it.

    When every design sets design parameters only (``MACHINE_KEYS``: the drive and the supports'
    common values), the machine is validated once with each key at its smallest and at its largest
    value in the chunk, and the designs are made from it without validating each again (every
    check on those keys is a range, so the values between pass); otherwise, or if either extreme
    fails, each design's machine is built and validated on its own.
    """
    from pneuvib.exceptions import PneuvibError
    from pneuvib.machine.design_parameters import MACHINE_KEYS, with_design_values
    from pneuvib.machine.machine_file import apply_overrides, machine_from_dict

    def built(overrides):
        try:
            return machine_from_dict(apply_overrides(machine_data, overrides))
        except PneuvibError as error:
            return error

    keys = set().union(*designs) if designs else set()
    numeric = all(isinstance(value, (int, float)) and not isinstance(value, bool) for design in designs for value in design.values())
    if not (designs and keys <= set(MACHINE_KEYS) and numeric and all(set(design) == keys for design in designs)):
        return [built(overrides) for overrides in designs]
    extremes = [built({key: pick(design[key] for design in designs) for key in keys}) for pick in (min, max)]
    if any(isinstance(machine, PneuvibError) for machine in extremes):
        return [built(overrides) for overrides in designs]
    base = extremes[0]
    return [with_design_values(base, overrides) for overrides in designs]
