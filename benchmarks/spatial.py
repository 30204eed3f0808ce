"""The spatial reference machine (the hexapod) by each route, in one run: the steady state by the
linear model, the periodic orbit (collocation on the compiled dynamics in six coordinates), the
reduced time simulation and the full chain's; the design problem; the material on the deck.

Each figure is the best of three; a route's model building is included where a user pays for it
(each call builds its machine's models), and the periodic orbit's Newton solve is also given alone.
The steady states' CM amplitudes are compared with the reduced time simulation's at a 1e-9 tolerance.
Run: python benchmarks/spatial.py
"""

from __future__ import annotations

import numpy as np

from pneuvib.deck.surface_motion import surface_harmonics, surface_positions
from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.deck.surface_particle_model import SurfaceParticleModel
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.machine import load_machine
from pneuvib.optimisation.design_problem import DesignProblem
from pneuvib.simulation import SimulationSettings
from pneuvib.steady_state.periodic_orbit import PeriodicOrbit
from pneuvib.steady_state.time_domain import simulate_machine
from pneuvib.steady_state.methods import steady_state_of
from timing import best_of

REPEATS = 3


def main():
    machine = load_machine("hexapod")
    reference = simulate_machine(machine, SimulationSettings(integrator="reduced"), tolerance=1e-9)
    routes = {
        "linear model": lambda: steady_state_of(machine, "linear"),
        "periodic orbit (collocation, H = 3)": lambda: steady_state_of(machine, "periodic"),
        "reduced time simulation (CVODES)": lambda: simulate_machine(machine, SimulationSettings(integrator="reduced")),
        "full chain time simulation (RK4, 64 steps a period)": lambda: simulate_machine(machine),
    }
    print("hexapod steady state, model building included:")
    walls = {}
    for name, route in routes.items():
        walls[name] = best_of(REPEATS if "full" not in name else 1, route)
        error = np.max(np.abs(route().cm_amplitude / reference.cm_amplitude - 1.0))
        print(f"  {name:52} {walls[name] * 1e3:9.1f} ms   CM amplitudes off by {error:.1e}")
    full = walls["full chain time simulation (RK4, 64 steps a period)"]
    print(
        "  against the full chain: "
        + ", ".join(f"{name.split(' (')[0]} {full / wall:.2f}x" for name, wall in walls.items() if "full" not in name)
    )

    def build():
        dynamics = ReducedMachineDynamics(machine)
        return dynamics.function, dynamics.rest, dynamics.inverse_dynamics_jacobians

    print(
        f"  building every SX Function of the compiled dynamics alone (the time simulation's, the rest Functions and the "
        f"collocation's Jacobians: each route builds its own): {best_of(REPEATS, build) * 1e3:.0f} ms"
    )
    collocation = PeriodicOrbit(machine)
    design = nominal_vector(machine)
    guess = collocation.initial_guess(design)
    solve = best_of(REPEATS, lambda: collocation.solve(design, guess, sensitivities=False))
    print(
        f"  the periodic orbit's Newton solve alone, from the linear orbit: {solve * 1e3:.1f} ms "
        f"({collocation.solve(design, guess, sensitivities=False).iterations} iterations)"
    )
    problem = DesignProblem(machine)
    for objective in ("xa", "a"):
        result = problem.solve_paper(objective)
        print(
            f"design problem, maximise {objective} (F0, dphi, k within +-30 %, the strokes): {result.nominal_objective * 1e3:.3f} -> "
            f"{result.objective * 1e3:.3f} mm, {result.status}, {result.iterations} iterations, {result.wall_s:.2f} s"
        )
    positions = surface_positions(machine, 5, 3)
    harmonics = surface_harmonics(machine, steady_state_of(machine, "periodic").period_poses(), machine.drive.angular_frequency, positions)
    model = SurfaceParticleModel(machine.material.friction, machine.material.restitution)
    times = [best_of(1, lambda h=h: model.convey(h)) for h in harmonics]
    regimes = [model.convey(h).regime for h in harmonics]
    print(
        f"deck: {len(positions)} points, {np.sum(times):.2f} s in all, per point {np.min(times) * 1e3:.0f} to {np.max(times) * 1e3:.0f} ms "
        f"(regimes: {', '.join(sorted(set(regimes)))})"
    )


if __name__ == "__main__":
    main()
