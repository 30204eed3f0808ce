"""Geometry sweeps by the linear method, in one run:

* ``pneuvib sweep --method linear --workers 1``'s route (run_sweep) over the actuators' base pivots ×
  the pivot height, whose designs are machines of one structure and share one compiled Function fed
  each machine's values (LinearBatch with ``machines``): its cost per design at the margin,
  (T(N2) − T(N1)) / (N2 − N1) of the designs' evaluation (cluster start excluded, best of three), which
  includes validating each design's machine, its values and its feasibility columns;
* each design's model updated from the one before (SteadyStateEvaluator: MachineModel.with_geometry
  and a LinearModel per design);
* each design's model built from its URDF text;

and the largest relative difference in the ellipse's a between the sweep's rows and the models
built from URDF text.

Run: python benchmarks/geometry_sweep.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np

from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.linear import LinearModel
from pneuvib.machine import load_machine
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.steady_state.methods import SteadyStateEvaluator
from pneuvib.sweep import GridAxis, ResultStore, SweepDefinition, run_sweep

SWEEP_SIZES = (400, 4000)  # designs: 20 pivot heights × 20 or 200 base pivots
DESIGNS = 100  # the design-by-design routes
REPEATS = 3


def sweep(machine, pivots: int):
    axes = [
        GridAxis.parse(f"legs.leg2.base_x=-0.14:-0.09:{pivots}", machine),
        GridAxis.parse("geometry.pivot_height=0.23:0.27:20", machine),
    ]
    with tempfile.TemporaryDirectory() as folder:
        store = ResultStore(Path(folder) / "r")
        summary = run_sweep(SweepDefinition(machine.to_dict(), axes, "linear"), store, workers=1)
        table = store.read()
    return summary, table


def main():
    machine = load_machine()
    walls, tables = {}, {}
    for size in SWEEP_SIZES:
        runs = [sweep(machine, size // 20) for _ in range(REPEATS)]
        summary, tables[size] = min(runs, key=lambda run: run[0].evaluation_s)  # this shared 2-core machine's timings are noisy
        walls[size] = summary.evaluation_s
        print(
            f"sweep, 1 worker: {summary.total} geometries in {summary.evaluation_s:.2f} s, best of {REPEATS} "
            f"(all: {', '.join(f'{run[0].evaluation_s:.2f}' for run in runs)}; {summary.evaluation_s / summary.total * 1e3:.2f} ms per design)"
        )
    small, large = SWEEP_SIZES
    margin = (walls[large] - walls[small]) / (large - small)
    print(f"sweep at the margin, 1 worker: {margin * 1e3:.2f} ms per design (goal <= 2 ms)")

    rows = tables[small].sample(DESIGNS, random_state=0)
    designs = [
        machine.with_overrides({"legs.leg2.base_x": row["legs.leg2.base_x"], "geometry.pivot_height": row["geometry.pivot_height"]})
        for _, row in rows.iterrows()
    ]
    SteadyStateEvaluator("linear").steady_states(designs[:2])  # warm up
    best_update, best_build = np.inf, np.inf
    for _ in range(REPEATS):
        start = time.perf_counter()
        SteadyStateEvaluator("linear").steady_states(designs)
        best_update = min(best_update, (time.perf_counter() - start) / DESIGNS)
        start = time.perf_counter()
        built = [LinearModel(m, nominal_vector(m), dynamics=ReducedMachineDynamics(m)).response() for m in designs]
        best_build = min(best_build, (time.perf_counter() - start) / DESIGNS)
    difference = max(abs(a / b.ellipse.a - 1) for a, b in zip(rows["a"], built))
    print(f"{DESIGNS} of those geometries, linear ellipse per design:")
    print(f"  model updated from the last (SteadyStateEvaluator): {best_update * 1e3:.2f} ms per design")
    print(f"  model built from URDF text:                         {best_build * 1e3:.2f} ms per design")
    print(
        f"  the sweep at the margin is {best_update / margin:.1f}x faster than updating and {best_build / margin:.1f}x faster than "
        f"building; largest relative difference in a against the built models: {difference:.1e}"
    )


if __name__ == "__main__":
    main()
