"""Periodic orbits for a batch of designs of one geometry: Newton's method on 64 designs at once (one
batched reduced-dynamics call per iteration), against each solved on its own by CasADi's rootfinder,
both from the linear model's orbit.

Run: python benchmarks/periodic_batch.py
"""

from __future__ import annotations

import time

import numpy as np

from pneuvib.machine import load_machine
from pneuvib.steady_state import PeriodicOrbit

DESIGNS = 400


def main():
    machine = load_machine()
    orbit = PeriodicOrbit(machine)
    nominal = orbit.solve().parameters
    grid = np.tile(nominal, (DESIGNS, 1))  # a 20 x 20 sweep over F0 and k, row by row as a sweep's grid
    force, stiffness = np.meshgrid(np.linspace(0.7, 1.3, 20) * nominal[0], np.linspace(0.7, 1.3, 20) * nominal[2], indexing="ij")
    grid[:, 0], grid[:, 2] = force.ravel(), stiffness.ravel()
    orbit.solve_batch(grid[:5])  # warm up
    start = time.perf_counter()
    batch = orbit.solve_batch(grid)
    batch_wall = (time.perf_counter() - start) / DESIGNS
    start = time.perf_counter()
    alone = [orbit.solve(p, sensitivities=False) for p in grid[:100]]
    alone_wall = (time.perf_counter() - start) / 100
    difference = max(abs(b.ellipse.a - a.ellipse.a) / a.ellipse.a for a, b in zip(alone, batch))
    iterations = np.mean([s.iterations for s in batch])
    print(f"{DESIGNS} designs (F0 and k over ±30 %), one geometry, H = {(orbit.samples - 1) // 2}:")
    print(
        f"  PeriodicOrbit.solve_batch:           {batch_wall * 1e3:.3f} ms per design, {iterations:.2f} Newton iterations on average, "
        f"{sum(not s.success for s in batch)} failures"
    )
    print(
        f"  PeriodicOrbit.solve, one by one:     {alone_wall * 1e3:.3f} ms per design, "
        f"{np.mean([s.iterations for s in alone]):.2f} iterations"
    )
    print(f"  ratio {alone_wall / batch_wall:.2f}x; largest relative difference in a between the two: {difference:.1e}")


if __name__ == "__main__":
    main()
