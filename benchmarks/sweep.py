"""Sweep throughput on dask.distributed: the linear method's cost per design at the margin with one
worker (the reference machine, and the hexapod over the same grid), its speed-up with two at
100 000 designs, and the periodic method with 1 and 2 workers;
MuJoCo's steady state of the same machine at a 0.25 ms step in the same run, for the ratio.

The margin is (T(N2) − T(N1)) / (N2 − N1) of the designs' evaluation (cluster start excluded;
the best of three runs of each),
so a task's fixed costs (the model, compiling its functions) fall out. The grids sweep
supports.stiffness × drive.phase_offset on the reference machine.
Run: python benchmarks/sweep.py
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from pneuvib.machine import load_machine
from pneuvib.sweep import GridAxis, ResultStore, SweepDefinition, run_sweep

LINEAR_SIZES = (10_000, 100_000)
SPATIAL_LINEAR_SIZES = (4_000, 40_000)  # the fixed costs of a fresh worker (its model) spread over 36 000
PERIODIC_GRID = (16, 16)
REPEATS = 3


def sweep(machine, stiffness: int, phases: int, method: str, workers: int):
    axes = [
        GridAxis.parse(f"supports.stiffness=7e4:1.3e5:{stiffness}", machine),
        GridAxis.parse(f"drive.phase_offset=1.1:2.04:{phases}", machine),
    ]
    with tempfile.TemporaryDirectory() as folder:
        summary = run_sweep(SweepDefinition(machine.to_dict(), axes, method), ResultStore(Path(folder) / "r"), workers=workers)
    return summary


def main():
    machine = load_machine()
    walls = {}
    for size in LINEAR_SIZES:
        for workers in (1, 2) if size == LINEAR_SIZES[-1] else (1,):
            runs = [sweep(machine, size // 20, 20, "linear", workers) for _ in range(REPEATS)]
            summary = min(runs, key=lambda run: run.evaluation_s)  # this shared 2-core machine's timings are noisy
            walls[size, workers] = summary.evaluation_s
            print(
                f"linear    {workers} worker(s): {summary.total} designs in {summary.evaluation_s:.2f} s, best of {REPEATS} "
                f"(all: {', '.join(f'{run.evaluation_s:.2f}' for run in runs)}; {summary.evaluation_s / summary.total * 1e6:.0f} us per "
                f"design; {summary.wall_s:.2f} s with the cluster's start)"
            )
    small, large = LINEAR_SIZES
    margin = (walls[large, 1] - walls[small, 1]) / (large - small)
    print(f"linear    at the margin, 1 worker: {margin * 1e6:.1f} us per design (goal <= 40 us)")
    hexapod = load_machine("hexapod")
    spatial = {size: min(sweep(hexapod, size // 20, 20, "linear", 1).evaluation_s for _ in range(REPEATS)) for size in SPATIAL_LINEAR_SIZES}
    low, high = SPATIAL_LINEAR_SIZES
    print(
        f"linear    the hexapod at the margin, 1 worker: {(spatial[high] - spatial[low]) / (high - low) * 1e6:.1f} us per design "
        f"(goal <= 100 us; {high} designs in {spatial[high]:.2f} s)"
    )
    print(f"linear    speed-up with 2 workers at {large} designs: {walls[large, 1] / walls[large, 2]:.2f}x (goal >= 1.8x)")
    for workers in (1, 2):
        summary = sweep(machine, *PERIODIC_GRID, "periodic", workers)
        walls["periodic", workers] = summary.evaluation_s
        print(
            f"periodic  {workers} worker(s): {summary.total} designs in {summary.evaluation_s:.2f} s "
            f"({summary.evaluation_s / summary.total * 1e3:.1f} ms per design)"
        )
    print(f"periodic  speed-up with 2 workers: {walls['periodic', 1] / walls['periodic', 2]:.2f}x")
    try:
        from pneuvib.export.mujoco_simulation import MujocoMachine
    except ImportError:
        return
    engine = MujocoMachine(machine, timestep=2.5e-4)
    engine.steady_state_rollout(tolerance=1e-4)
    start = time.perf_counter()
    _, periods = engine.steady_state_rollout(tolerance=1e-4)
    mujoco = time.perf_counter() - start
    print(
        f"MuJoCo    steady state at a 0.25 ms step (rollout in C, {periods} periods to a 1e-4 change): {mujoco * 1e3:.1f} ms per design; "
        f"the linear sweep at the margin is {mujoco / margin:.0f}x faster"
    )


if __name__ == "__main__":
    main()
