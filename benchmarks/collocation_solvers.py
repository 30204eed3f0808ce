"""The periodic orbit's square collocation system: pneuvib's batched Newton, CasADi's rootfinder
(Newton) and IPOPT, side by side.

All three start from the linear model's orbit and use the same exact Jacobian (CasADi's AD of the
compiled reduced dynamics); the figures are the best of five solves each, in one run.

Run: python benchmarks/collocation_solvers.py
"""

from __future__ import annotations

import time

import casadi
import numpy as np

from pneuvib.machine import load_machine
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.steady_state.periodic_orbit import IPOPT_OPTIONS, PeriodicOrbit

MACHINES = {
    "linear springs, ideal drive": {},
    "gas springs": {"supports.model": "gas"},
    "chamber drive (F0 = 300 N)": {"drive.model": "chamber", "drive.force_amplitude": 300.0},
}


def main():
    for label, overrides in MACHINES.items():
        machine = load_machine(overrides=overrides)
        orbit, p = PeriodicOrbit(machine), nominal_vector(machine)
        x, ps = casadi.MX.sym("x", orbit.state_size), casadi.MX.sym("p", 5)
        residual = casadi.Function("collocation", [x, ps], [orbit.collocation(x, ps)])
        ipopt = casadi.nlpsol("collocation_by_ipopt", "ipopt", {"x": x, "p": ps, "f": 0, "g": residual(x, ps)}, IPOPT_OPTIONS)
        rootfinder = casadi.rootfinder("collocation_by_rootfinder", "newton", residual, {"abstol": 1e-9, "max_iter": 30})
        start = orbit.initial_guess(p)
        walls = {}
        for name in ("pneuvib", "rootfinder", "ipopt"):
            best = np.inf
            for _ in range(5):
                clock = time.perf_counter()
                if name == "pneuvib":
                    state = orbit.solve(p, guess=start, sensitivities=False)
                    solution, iterations = state.state, state.iterations
                elif name == "rootfinder":
                    solution, iterations = np.array(rootfinder(start, p)).ravel(), rootfinder.stats()["iter_count"]
                else:
                    solution, iterations = np.array(ipopt(x0=start, p=p, lbg=0, ubg=0)["x"]).ravel(), ipopt.stats()["iter_count"]
                best = min(best, time.perf_counter() - clock)
            largest = float(np.max(np.abs(np.array(residual(solution, p)))))
            walls[name] = best
            print(f"{label:28} {name:10}: {iterations} iterations, {best * 1e3:6.2f} ms, residual {largest:.1e}")
        print(
            f"{label:28} wall time against pneuvib's Newton: rootfinder {walls['rootfinder'] / walls['pneuvib']:.2f}x, "
            f"IPOPT {walls['ipopt'] / walls['pneuvib']:.2f}x"
        )


if __name__ == "__main__":
    main()
