"""Speed of the closed-chain time simulation on the reference machine.

Prints µs per dynamics evaluation (leg forces + Pinocchio constraint
dynamics), and for several steps per period: wall seconds per simulated
second and the steady ellipse's error against a converged run (1024 steps
per period). Run: python benchmarks/simulate.py
"""

from __future__ import annotations


import numpy as np

from pneuvib.dynamics import MachineDynamics
from pneuvib.machine import load_machine
from pneuvib.model import MachineModel
from pneuvib.simulation import SimulationSettings, TimeSimulation
from pneuvib.steady_state import simulate_machine
from timing import best_of


def main():
    machine = load_machine()
    model = MachineModel(machine)
    dynamics = MachineDynamics(model, baumgarte_kp=100.0, baumgarte_kd=20.0)
    q = model.reference_configuration()
    v = np.zeros(model.model.nv)
    evaluations = 2000
    per_eval = best_of(5, lambda: [dynamics.acceleration(0.01 * i, q, v) for i in range(evaluations)]) / evaluations
    print(f"dynamics evaluation: {per_eval * 1e6:.1f} us (forces + constraintDynamics, nv = {model.model.nv}, 6 closures)")

    reference = simulate_machine(machine, SimulationSettings(steps_per_period=1024)).ellipse
    print("steps/period  wall s per simulated s  ellipse error (max over xa, za, a, b)")
    for steps in (16, 32, 64, 128):
        settings = SimulationSettings(steps_per_period=steps)
        simulation = TimeSimulation(dynamics, settings)
        periods = round(machine.drive.frequency)  # 1 s of machine time
        wall = best_of(3, lambda: simulation.run(steps * periods))
        ellipse = simulate_machine(machine, settings).ellipse
        error = max(abs(getattr(ellipse, k) / getattr(reference, k) - 1) for k in ("xa", "za", "a", "b"))
        print(f"{steps:12d}  {wall:22.3f}  {error:.2e}")
    result = simulate_machine(machine)
    print(f"steady state from rest (default 64 steps/period): {result.periods} periods, {result.wall_s:.3f} s wall")


if __name__ == "__main__":
    main()
