"""Gradient-based design against design of experiments, and the periodic solve against time simulation.

Prints, in one run on the reference machine:
1. the paper's problem (maximise xa within ±30 %) by IPOPT on the periodic
   orbit: wall time and dynamics evaluations to the optimum, side by side
   with the smallest full grid (n^3 periodic solves) whose best point is
   within 0.1 % of the same objective, and the ratio. Its optimum is a corner
   of the box, which every grid contains;
2. the same for the target problem (section 5's 2.5 x 0.5 mm ellipse within
   the supply, stroke and stiffness limits), whose optimum lies inside the
   phase range: the optimiser's count includes its linear-model screen;
3. the periodic steady state by collocation against the time simulation's
   route to the same 0.1 % accuracy (the fastest of the step/tolerance
   settings tried that reaches it), and the ratio.
Evaluations are reduced-dynamics evaluations (one state sample each, with its
Jacobian). Run: python benchmarks/optimise.py
"""

from __future__ import annotations

import time

from pneuvib.steady_state import PeriodicOrbit
from pneuvib.dynamics import MachineDynamics
from pneuvib.machine import load_machine
from pneuvib.model import MachineModel
from pneuvib.optimisation import DesignProblem, Target, grid_search
from pneuvib.simulation import SimulationSettings, TimeSimulation
from pneuvib.steady_state import simulate_machine, steady_state_by_simulation

LARGEST_GRID = 24  # points per design variable tried before giving up on the grid


def main():
    machine = load_machine()
    problem = DesignProblem(machine)
    paper = problem.solve_paper("xa")
    print(
        f"paper problem, IPOPT: xa = {paper.objective * 1e3:.6f} mm at {paper.design} (active: {paper.active_bounds}); "
        f"{paper.iterations} iterations, {paper.evaluations} dynamics evaluations, {paper.wall_s:.2f} s"
    )
    compare_with_grid(problem, paper, problem.box(), "xa", maximise=True)
    nine = grid_search(problem.orbit, problem.box(), 9)
    print(
        f"  (the 9^3 DOE grid of the tests: {nine.evaluations} evaluations, {nine.wall_s:.1f} s, "
        f"{nine.evaluations / paper.evaluations:.0f}x the evaluations of IPOPT)"
    )

    target = Target(a=2.5e-3, b=0.5e-3, alpha=0.0)
    closest = problem.solve_target(target)
    print(
        f"target problem (a = 2.5 mm, b = 0.5 mm, alpha = 0), IPOPT from a linear-model screen: squared error "
        f"{closest.objective:.6f} at {closest.design} (active: {closest.active_bounds}); {closest.iterations} iterations, "
        f"{closest.evaluations} dynamics evaluations, {closest.wall_s:.2f} s"
    )
    compare_with_grid(problem, closest, problem.physical_limits(), problem.target_score(target), maximise=False)

    for label, design in (("reference machine", {}), ("light damping, c = 150 N s/m", {"supports.damping": 150.0})):
        compare_periodic_with_time_simulation(machine.with_overrides(design), label)


def compare_with_grid(problem, result, bounds, objective, *, maximise):
    """The smallest n^3 grid whose best point is within 0.1 % of the optimiser's objective."""
    evaluations = wall = 0.0
    for points in range(2, LARGEST_GRID + 1):
        grid = grid_search(problem.orbit, bounds, points, objective)
        evaluations, wall = evaluations + grid.evaluations, wall + grid.wall_s
        best = grid.best_objective if maximise else -grid.best_objective
        if (best >= result.objective * (1 - 1e-3)) if maximise else (best <= result.objective * (1 + 1e-3)):
            print(
                f"  grid: {points}^3 = {grid.designs} periodic solves reach {best:.6g} (within 0.1 %): "
                f"{grid.evaluations} dynamics evaluations, {grid.wall_s:.2f} s"
            )
            print(
                f"  ratio grid/IPOPT: {grid.evaluations / result.evaluations:.1f}x evaluations, {grid.wall_s / result.wall_s:.1f}x wall time"
            )
            return
    print(
        f"  grid: no n^3 grid up to {LARGEST_GRID}^3 reaches it within 0.1 % (best {best:.6g}); "
        f"the grids tried took {evaluations:.0f} evaluations, {wall:.1f} s: ratio > {evaluations / result.evaluations:.0f}x"
    )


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
    print(
        f"  periodic collocation (H = 3): error {error(periodic.ellipse):.1e}, {periodic.iterations} Newton iterations, "
        f"{periodic.evaluations} evaluations, {periodic_wall * 1e3:.1f} ms"
    )
    print(
        f"  time simulation, fastest route to 0.1 %: {steps} steps/period, tolerance {tolerance:g}, {periods} periods, "
        f"error {err:.1e}, {wall * 1e3:.1f} ms"
    )
    print(f"  ratio time simulation / periodic: {wall / periodic_wall:.2f}x")


if __name__ == "__main__":
    main()
