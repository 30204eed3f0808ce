"""Gradient-based design against design of experiments, and the periodic solve against time simulation.

Prints, in one run on the reference machine:
1. the paper's problem (maximise xa within ±30 %) by IPOPT on the periodic
   orbit: wall time and dynamics evaluations to the optimum, side by side
   with the smallest full grid (n^3 periodic solves) whose best point is
   within 0.1 % of the same objective, and the ratio;
2. the periodic steady state by collocation against the time simulation's
   route to the same 0.1 % accuracy (the fastest of the step/tolerance
   settings tried that reaches it), and the ratio.
Run: python benchmarks/optimise.py
"""

from __future__ import annotations

import time

from pneuvib.differentiable import PeriodicOrbit
from pneuvib.dynamics import MachineDynamics
from pneuvib.machine import load_machine
from pneuvib.optimisation import DesignProblem, grid_search
from pneuvib.model import MachineModel
from pneuvib.simulation import SimulationSettings, TimeSimulation
from pneuvib.steady_state import simulate_machine, steady_state_by_simulation


def main():
    machine = load_machine()
    problem = DesignProblem(machine)
    optimum = problem.solve_paper("xa")
    print(f"IPOPT: xa = {optimum.objective * 1e3:.6f} mm at {optimum.design}; {optimum.iterations} iterations, "
          f"{optimum.evaluations} dynamics evaluations, {optimum.wall_s:.2f} s")
    for points in range(2, 10):
        grid = grid_search(problem.orbit, problem.box(), points)
        if grid.best_objective >= optimum.objective * (1 - 1e-3):
            break
    print(f"grid: {points}^3 = {grid.designs} periodic solves reach {grid.best_objective * 1e3:.6f} mm "
          f"(within 0.1 %): {grid.evaluations} dynamics evaluations, {grid.wall_s:.2f} s")
    print(f"ratio grid/IPOPT: {grid.evaluations / optimum.evaluations:.1f}x evaluations, {grid.wall_s / optimum.wall_s:.1f}x wall time")
    nine = grid_search(problem.orbit, problem.box(), 9)
    print(f"(a 9^3 DOE grid, as in the tests: {nine.evaluations} evaluations, {nine.wall_s:.1f} s, "
          f"{nine.evaluations / optimum.evaluations:.0f}x the evaluations of IPOPT)")

    for label, design in (("reference machine", {}), ("light damping, c = 150 N s/m", {"supports.damping": 150.0})):
        compare_periodic_with_time_simulation(machine.with_overrides(design), label)


def compare_periodic_with_time_simulation(machine, label):
    """Both routes to a 0.1 % ellipse, models built beforehand, side by side."""
    reference = simulate_machine(machine, SimulationSettings(steps_per_period=512), tolerance=1e-10, max_periods=2000).ellipse

    def error(ellipse):
        return max(abs(getattr(ellipse, k) / getattr(reference, k) - 1) for k in ("xa", "za", "a", "b"))

    orbit = PeriodicOrbit(machine)
    orbit.solve()  # warm-up: CasADi builds its solver
    start = time.perf_counter()
    periodic = orbit.solve()
    periodic_wall = time.perf_counter() - start
    best = None
    for steps in (16, 24, 32, 64):
        settings = SimulationSettings(steps_per_period=steps)
        dynamics = MachineDynamics(MachineModel(machine), baumgarte_kp=settings.baumgarte_kp, baumgarte_kd=settings.baumgarte_kd)
        simulation = TimeSimulation(dynamics, settings)
        for tolerance in (1e-2, 1e-3, 1e-4):
            start = time.perf_counter()
            simulated = steady_state_by_simulation(simulation, tolerance=tolerance, max_periods=2000)
            wall = time.perf_counter() - start
            if error(simulated.ellipse) < 1e-3 and (best is None or wall < best[0]):
                best = (wall, steps, tolerance, simulated.periods, error(simulated.ellipse))
    wall, steps, tolerance, periods, err = best
    print(f"{label}:")
    print(f"  periodic collocation (H = 3): error {error(periodic.ellipse):.1e}, {periodic.iterations} IPOPT iterations, "
          f"{periodic.evaluations} evaluations, {periodic_wall * 1e3:.1f} ms")
    print(f"  time simulation, fastest route to 0.1 %: {steps} steps/period, tolerance {tolerance:g}, {periods} periods, "
          f"error {err:.1e}, {wall * 1e3:.1f} ms")
    print(f"  ratio time simulation / periodic: {wall / periodic_wall:.2f}x")


if __name__ == "__main__":
    main()
