"""Geometry sweeps by the linear method: each design's model updated from the one before
(MachineModel.with_geometry: placements, inertias, frames and closures on a copy of the Pinocchio model)
against each built from its URDF text, in one run.

Run: python benchmarks/geometry_sweep.py
"""

from __future__ import annotations

import time

import numpy as np

from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.linear import LinearModel
from pneuvib.machine import load_machine
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.steady_state.methods import SteadyStateEvaluator

DESIGNS = 100


def main():
    machine = load_machine()
    designs = [machine.with_overrides({"legs.leg2.base_x": x, "legs.leg5.base_x": -x}) for x in np.linspace(-0.14, -0.09, DESIGNS)]
    SteadyStateEvaluator("linear").ellipses(designs[:2])  # warm up
    best_update, best_build = np.inf, np.inf
    for _ in range(3):
        start = time.perf_counter()
        evaluator = SteadyStateEvaluator("linear")
        updated = evaluator.ellipses(designs)
        best_update = min(best_update, (time.perf_counter() - start) / DESIGNS)
        start = time.perf_counter()
        built = [LinearModel(m, nominal_vector(m), dynamics=ReducedMachineDynamics(m)).response() for m in designs]
        best_build = min(best_build, (time.perf_counter() - start) / DESIGNS)
    difference = max(abs(u.ellipse.a / b.ellipse.a - 1) for u, b in zip(updated, built))
    print(f"{DESIGNS} geometries (the actuators' base pivots, mirrored), linear ellipse per design:")
    print(f"  model updated in place (SteadyStateEvaluator): {best_update * 1e3:.2f} ms per design")
    print(f"  model built from URDF text:                    {best_build * 1e3:.2f} ms per design")
    print(f"  ratio {best_build / best_update:.2f}x; largest relative difference in a: {difference:.1e}")


if __name__ == "__main__":
    main()
