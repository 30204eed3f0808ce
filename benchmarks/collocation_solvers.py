"""The periodic orbit's square collocation system: casadi.rootfinder (Newton) against IPOPT, side by side.

Both start from the linear model's orbit and use the same exact Jacobian; the
figures are the best of five solves each, in one run.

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
        ipopt = casadi.nlpsol("collocation_by_ipopt", "ipopt", {"x": x, "p": ps, "f": 0, "g": orbit.collocation(x, ps)}, IPOPT_OPTIONS)
        start = orbit.initial_guess(p)
        walls = {}
        for name in ("newton", "ipopt"):
            best = np.inf
            for _ in range(5):
                evaluations, clock = orbit.dynamics.evaluations, time.perf_counter()
                if name == "newton":
                    solution, stats = np.array(orbit.solver(start, p)).ravel(), orbit.solver.stats()
                else:
                    solution, stats = np.array(ipopt(x0=start, p=p, lbg=0, ubg=0)["x"]).ravel(), ipopt.stats()
                best = min(best, time.perf_counter() - clock)
                evaluations = orbit.dynamics.evaluations - evaluations
            residual = np.max(np.abs(orbit.residual.value_and_jacobians(solution, p)[0][: orbit.state_size]))
            walls[name] = best
            print(
                f"{label:28} {name:6}: {stats['iter_count']} iterations, {evaluations} evaluations, {best * 1e3:6.2f} ms, "
                f"residual {residual:.1e}"
            )
        print(f"{label:28} IPOPT / Newton wall time: {walls['ipopt'] / walls['newton']:.2f}x")


if __name__ == "__main__":
    main()
