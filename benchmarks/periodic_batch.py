"""Periodic orbits for a batch of designs of one geometry: Newton's method on 64 designs at once (one
mapped call of the compiled reduced dynamics per iteration), against each solved on its own (a batch
of one), both from the linear model's orbit. The first batch compiles the collocation's Jacobians to
C once they have been evaluated at 4096 samples (or loads them from the disk cache); its wall time is
printed apart from the steady one.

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
    start = time.perf_counter()
    orbit.solve_batch(grid)  # the first: the Functions compiled (or loaded) on the way
    first_wall = (time.perf_counter() - start) / DESIGNS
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
        f"{sum(not s.success for s in batch)} failures (the first batch: {first_wall * 1e3:.3f} ms per design)"
    )
    print(
        f"  PeriodicOrbit.solve, one by one:     {alone_wall * 1e3:.3f} ms per design, "
        f"{np.mean([s.iterations for s in alone]):.2f} iterations"
    )
    print(f"  ratio {alone_wall / batch_wall:.2f}x; largest relative difference in a between the two: {difference:.1e}")


if __name__ == "__main__":
    main()
