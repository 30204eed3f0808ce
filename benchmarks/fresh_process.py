"""A periodic steady state in fresh processes: the planar reference machine and the hexapod, each
first with an empty Function store (every SX Function built) and then again (read back from the
store, pneuvib.dynamics.function_store), as `simulate --method periodic --json` reports its wall_s
(model building included), and the whole process' time. The store lives in a temporary folder
(PNEUVIB_CACHE), so neither run sees this machine's own; compiled C libraries start empty there too,
which only the planar machine's collocation uses past a few thousand samples.
Run: python benchmarks/fresh_process.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

RUNS = 3  # second-process runs, best taken


def simulate(machine: str, cache: str) -> tuple[float, float]:
    """(the reported wall_s, the process' time) of one fresh `simulate --method periodic` [s]."""
    start = time.perf_counter()
    completed = subprocess.run(
        [sys.executable, "-m", "pneuvib.cli.main", "simulate", "--machine", machine, "--method", "periodic", "--json"],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PNEUVIB_CACHE": cache},
    )
    return json.loads(completed.stdout)["wall_s"], time.perf_counter() - start


def main():
    with tempfile.TemporaryDirectory() as cache:
        figures = {}
        for machine in ("reference", "hexapod"):
            first = simulate(machine, cache)
            later = min((simulate(machine, cache) for _ in range(RUNS)), key=lambda pair: pair[0])
            figures[machine] = later[0]
            print(
                f"{machine:9}  first process: wall_s {first[0]:.3f} s (process {first[1]:.2f} s);  "
                f"later processes: wall_s {later[0]:.3f} s (process {later[1]:.2f} s)"
            )
        print(f"hexapod / reference, later processes' wall_s: {figures['hexapod'] / figures['reference']:.2f}x")


if __name__ == "__main__":
    main()
