"""Evaluating a chunk of design points: the steady-state ellipse by a chosen method (runs on Dask workers)."""

from __future__ import annotations

import json
import time as clock
from typing import Optional

import numpy as np

from pneuvib.ellipse.ellipse import REPORTED_OUTPUTS
from pneuvib.sweep.result_store import rows_table

OUTPUTS = REPORTED_OUTPUTS + ("mean_x", "mean_z")  # a row's outputs: SI, α1 in degrees


def evaluate_designs(points: list[tuple[str, dict]], machine_data: dict, method: str, options: dict):
    """One result row per (design key, overrides), as a ``pyarrow.Table`` (``.to_pylist()`` gives
    the rows as dicts): the key, the inputs, the ellipse (SI, alpha in degrees), the feasibility
    columns (``feasible``, per item ``<item>_ok`` and ``<item>_margin``, and the foundation loads'
    ``foundation_<force_x|force_z|moment_y>_<mean|amplitude|peak>``) and the chunk's wall time per
    design.

    ``options`` are the method's (see ``METHOD_OPTIONS``).

    Designs of one geometry share their models (see ``SteadyStateEvaluator``), kept by the worker
    from chunk to chunk; with the linear method, a chunk is one
    :class:`~pneuvib.linear.linear_batch.LinearBatch` (its foundation loads are the linear steady
    state's, first order like it) when its designs set design parameters only, or when they set
    geometry, masses or the legs' own values on machines of one structure (one compiled Function
    fed each machine's values). A design that fails keeps its row, with ``error`` set and the
    outputs NaN, so a sweep always accounts for every point.
    """
    from pneuvib.exceptions import PneuvibError
    from pneuvib.feasibility.feasibility_report import feasibility_report

    start = clock.perf_counter()
    designs = [overrides for _, overrides in points]
    evaluator = _evaluator(method, options)
    base = _validated_base(designs, machine_data)
    machines = None
    if method == "linear":
        if base is None:
            machines = _design_machines(designs, machine_data, base)
        columns = _linear_batch_columns(points, evaluator, base=base, machines=machines)
        if columns is not None:
            columns["wall_s"] = np.full(len(points), (clock.perf_counter() - start) / len(points))
            import pyarrow

            return pyarrow.table(columns)
    rows = [{"design_key": key, **overrides, "method": method, "error": ""} for key, overrides in points]
    machines = _design_machines(designs, machine_data, base) if machines is None else machines
    valid = [m for m in machines if not isinstance(m, PneuvibError)]
    results = iter(evaluator.steady_states(valid))
    for row, machine in zip(rows, machines):
        result = machine if isinstance(machine, PneuvibError) else next(results)
        if isinstance(result, PneuvibError):
            row.update({key: float("nan") for key in OUTPUTS}, error=str(result))
            continue
        row.update({key: float(value) for key, value in result.ellipse.as_dict().items()})
        row.update(mean_x=float(result.cm_mean[0]), mean_z=float(result.cm_mean[2]))
        if result.spatial:
            row["mean_y"] = float(result.cm_mean[1])
        try:
            modes = evaluator.modes(machine)
        except PneuvibError:
            modes = None  # no equilibrium to linearise about: the resonance item says so
        report = (
            feasibility_report(machine, result.period, modes=modes) if modes is not None else feasibility_report(machine, result.period)
        )
        row.update(report.columns())
    wall = (clock.perf_counter() - start) / max(len(rows), 1)
    for row in rows:
        row["wall_s"] = wall
    return rows_table(rows)


def _evaluator(method: str, options: dict):
    """The worker process's steady-state evaluator for ``method`` and its options, kept from chunk
    to chunk, so that the chunks of one geometry share its models (and their compiled functions)."""
    from pneuvib.simulation.time_simulation import SimulationSettings
    from pneuvib.steady_state.methods import SteadyStateEvaluator

    key = (method, json.dumps(options, sort_keys=True))
    if key not in _EVALUATORS:
        options = dict(options)
        if "steps_per_period" in options:
            options["settings"] = SimulationSettings(steps_per_period=options.pop("steps_per_period"))
        _EVALUATORS[key] = SteadyStateEvaluator(method, **options)
    return _EVALUATORS[key]


_EVALUATORS: dict = {}


def _linear_batch_columns(points: list[tuple[str, dict]], evaluator, *, base=None, machines: Optional[list] = None) -> Optional[dict]:
    """The columns of a chunk from one :class:`~pneuvib.linear.linear_batch.LinearBatch` (linear
    springs, ideal drive): its ellipses, equilibria and modes, and the feasibility columns with its
    linearised foundation loads. Either the designs set design parameters only, on the validated
    machine ``base``, or each design is its own validated machine in ``machines`` (a geometry
    sweep), all of one structure, which then share one compiled Function fed each machine's values
    (:meth:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics.machine_values`).
    None when the chunk does not qualify or a design fails (the design-by-design route then says which)."""
    from pneuvib.exceptions import PneuvibError
    from pneuvib.feasibility.feasibility_report import feasibility_columns, harmonic_foundation_loads
    from pneuvib.linear.linear_batch import LinearBatch
    from pneuvib.machine.design_parameters import OMEGA, design_vectors, geometry_of, nominal_vector

    first = base if base is not None else machines[0] if machines else None
    if isinstance(first, PneuvibError) or first is None or first.supports.model != "linear":
        return None  # the batch's feasibility columns have no gas-pressure item: gas springs go design by design
    try:
        dynamics = evaluator.reduced_dynamics(geometry_of(first))
        if base is not None:
            parameters, values = design_vectors(base, [overrides for _, overrides in points]), None
        else:
            if any(isinstance(machine, PneuvibError) for machine in machines) or any(set(o) != set(points[0][1]) for _, o in points):
                return None
            values = [dynamics.machine_values(machine) for machine in machines]
            if any(value is None for value in values):
                return None
            parameters, values = np.array([nominal_vector(machine) for machine in machines]), np.array(values)
        batch = LinearBatch(dynamics, parameters, machines=values)
    except PneuvibError:
        return None
    if not np.all(batch.stable):
        return None  # an unstable design has no steady state: the design-by-design route refuses it, by name
    ellipses = batch.ellipses()
    outputs = {name: ellipses[name] for name in ("xa", "za", "phase_x", "phase_z", "a", "b")}
    outputs["alpha_deg"] = np.degrees(ellipses["alpha"])
    x_axis, y_axis, z_axis = dynamics.chart.cm_axes
    outputs["mean_x"], outputs["mean_z"] = batch.equilibrium[:, x_axis], batch.equilibrium[:, z_axis]
    if y_axis is not None:  # a CM that moves in 3-D: its y beside them
        outputs["mean_y"] = batch.equilibrium[:, y_axis]
    if not all(np.all(np.isfinite(values)) for values in outputs.values()):
        return None
    foundation = harmonic_foundation_loads(batch.wrench_mean, batch.wrench_amplitudes)
    poses, drive_frequency = batch.poses(), parameters[:, OMEGA] / (2.0 * np.pi)

    def feasibility(machine, rows):
        return feasibility_columns(
            machine,
            poses[rows],
            force_amplitude=parameters[rows, 0],
            frequencies=batch.frequencies[rows],
            drive_frequency=drive_frequency[rows],
            foundation={component: {figure: value[rows] for figure, value in figures.items()} for component, figures in foundation.items()},
        )

    if base is not None:
        checks = feasibility(base, slice(None))
    else:  # each machine its own items
        each = [feasibility(machine, slice(i, i + 1)) for i, machine in enumerate(machines)]
        checks = {name: np.concatenate([columns[name] for columns in each]) for name in each[0]}
    inputs = {"design_key": [key for key, _ in points], **{name: [overrides[name] for _, overrides in points] for name in points[0][1]}}
    return {**inputs, "method": ["linear"] * len(points), "error": [""] * len(points), **outputs, **checks}


def _validated_base(designs: list[dict], machine_data: dict):
    """When every design sets the same design parameters only (``MACHINE_KEYS``: the drive and the
    supports' common values), the machine validated once with each key at its smallest and once
    at its largest value in the chunk (every check on those keys is a range, so the values between
    pass): the first of the two; None otherwise, or if either extreme fails."""
    from pneuvib.exceptions import PneuvibError
    from pneuvib.machine.design_parameters import MACHINE_KEYS
    from pneuvib.machine.machine_file import apply_overrides, machine_from_dict

    keys = set().union(*designs) if designs else set()
    numeric = all(isinstance(value, (int, float)) and not isinstance(value, bool) for design in designs for value in design.values())
    if not (designs and keys <= set(MACHINE_KEYS) and numeric and all(set(design) == keys for design in designs)):
        return None
    try:
        extremes = [
            machine_from_dict(apply_overrides(machine_data, {key: pick(design[key] for design in designs) for key in keys}))
            for pick in (min, max)
        ]
    except PneuvibError:
        return None
    return extremes[0]


def _design_machines(designs: list[dict], machine_data: dict, base) -> list:
    """Each design's machine, or the error that stops it: from the validated ``base``
    (:func:`_validated_base`) without validating each again, or else built and validated one by one."""
    from pneuvib.exceptions import PneuvibError
    from pneuvib.machine.design_parameters import with_design_values
    from pneuvib.machine.machine_file import apply_overrides, machine_from_dict

    if base is not None:
        return [with_design_values(base, overrides) for overrides in designs]

    def built(overrides):
        try:
            return machine_from_dict(apply_overrides(machine_data, overrides))
        except PneuvibError as error:
            return error

    return [built(overrides) for overrides in designs]
