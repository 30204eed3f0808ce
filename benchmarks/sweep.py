"""Sweep throughput on dask.distributed with 1 and with 2 workers, side by side.

Run: python benchmarks/sweep.py
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from pneuvib.machine import load_machine
from pneuvib.sweep import GridAxis, ResultStore, SweepDefinition, design_points, run_sweep


def main():
    machine = load_machine()
    axes = [GridAxis.parse("supports.stiffness=7e4:1.3e5:16", machine), GridAxis.parse("drive.phase_offset=1.1:2.04:16", machine)]
    points = design_points(axes)
    walls = {}
    for method in ("linear", "periodic"):
        for workers in (1, 2):
            with tempfile.TemporaryDirectory() as folder:
                definition = SweepDefinition(machine.to_dict(), axes, method)
                summary = run_sweep(definition, ResultStore(Path(folder) / "r.parquet"), workers=workers)
            walls[method, workers] = summary.evaluation_s
            print(f"{method:9} {workers} worker(s): {len(points)} designs in {summary.evaluation_s:.2f} s "
                  f"({summary.evaluation_s / len(points) * 1e3:.0f} ms per design; {summary.wall_s:.2f} s with the cluster's start)")
        print(f"{method:9} speed-up with 2 workers: {walls[method, 1] / walls[method, 2]:.2f}x")


if __name__ == "__main__":
    main()
