"""A periodic steady state in fresh processes: the planar reference machine and the hexapod, each
first with an empty Function store (every SX Function built) and then again (read back from the
store, pneuvib.dynamics.function_store), as `simulate --method periodic --json` reports its wall_s
(model building included), and the whole process' time. The store lives in a temporary folder
(PNEUVIB_CACHE), so neither run sees this machine's own; compiled C libraries start empty there too.
The first process leaves the Functions slow to read back (the hexapod's collocation Jacobians and
rest linearisation) to a background compile (function_store's BACKGROUND_INSTRUCTIONS); the later
processes start once it has finished, and load its libraries.
Run: python benchmarks/fresh_process.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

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


def background_compiles() -> int:
    """The background compiles of stored Functions running now (Linux: /proc)."""
    running = 0
    for cmdline in Path("/proc").glob("[0-9]*/cmdline"):
        try:
            running += b"pneuvib.dynamics.function_store" in cmdline.read_bytes()
        except OSError:
            pass
    return running


def wait_for_compiles(limit: float = 600.0) -> float:
    """Wait until no background compile runs; the time waited [s]."""
    start = time.perf_counter()
    while background_compiles() and time.perf_counter() - start < limit:
        time.sleep(0.2)
    return time.perf_counter() - start


def main():
    with tempfile.TemporaryDirectory() as cache:
        figures = {}
        for machine in ("reference", "hexapod"):
            first = simulate(machine, cache)
            waited = wait_for_compiles()
            later = min((simulate(machine, cache) for _ in range(RUNS)), key=lambda pair: pair[0])
            figures[machine] = later[0]
            print(
                f"{machine:9}  first process: wall_s {first[0]:.3f} s (process {first[1]:.2f} s);  "
                f"background compile {waited:.1f} s;  later processes: wall_s {later[0]:.3f} s (process {later[1]:.2f} s)"
            )
        print(f"hexapod / reference, later processes' wall_s: {figures['hexapod'] / figures['reference']:.2f}x")


if __name__ == "__main__":
    main()
