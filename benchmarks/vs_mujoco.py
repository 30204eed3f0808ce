"""pneuvib against MuJoCo on the same reference machine, in one run.

MuJoCo runs the MJCF that pneuvib exports (``<equality connect>`` closures,
springs and dampers on the slide joints, motors on the actuators) and steps
from rest to the steady state. pneuvib gives the ellipse by its time
simulation, by the periodic collocation and by the linear model. Every
method's error is against a converged reference (collocation with H = 6,
checked against MuJoCo at a 10 µs step), and its wall time per design
includes building the model, as in a sweep; ratios are to MuJoCo.
Run: python benchmarks/vs_mujoco.py
"""

from __future__ import annotations

import time

from pneuvib.differentiable import PeriodicOrbit
from pneuvib.export.mujoco_simulation import MujocoMachine
from pneuvib.linear import LinearModel
from pneuvib.machine import load_machine
from pneuvib.simulation import SimulationSettings
from pneuvib.steady_state import simulate_machine

KEYS = ("xa", "za", "a", "b")


def timed(function, repeats=3):
    best, value = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        value = function()
        best = min(best, time.perf_counter() - start)
    return value, best


def main():
    machine = load_machine()
    reference = PeriodicOrbit(machine, harmonics=6).solve().ellipse
    fine = MujocoMachine(machine, timestep=1e-5).steady_state(periods=10).ellipse

    def error(ellipse):
        return max(abs(getattr(ellipse, k) / getattr(reference, k) - 1) for k in KEYS)

    print(f"reference: collocation H = 6; MuJoCo at 10 us differs from it by {error(fine):.1e}")
    rows = []
    for step in (1e-4, 5e-5):
        ellipse, wall = timed(lambda: MujocoMachine(machine, timestep=step).steady_state(periods=10).ellipse, 1)
        rows.append((f"MuJoCo RK4, {step * 1e6:.0f} us step, 10 periods", error(ellipse), wall))
    for steps, tolerance in ((32, 1e-2), (64, 1e-6)):
        settings = SimulationSettings(steps_per_period=steps)
        ellipse, wall = timed(lambda: simulate_machine(machine, settings, tolerance=tolerance).ellipse)
        rows.append((f"pneuvib time simulation, {steps} steps/period, tol {tolerance:g}", error(ellipse), wall))
    ellipse, wall = timed(lambda: PeriodicOrbit(machine).solve().ellipse)
    rows.append(("pneuvib periodic collocation, H = 3", error(ellipse), wall))
    ellipse, wall = timed(lambda: LinearModel(machine).response().ellipse)
    rows.append(("pneuvib linear model", error(ellipse), wall))
    mujoco_wall = rows[1][2]  # MuJoCo at the step that reaches 0.1 %
    print(f"{'method':58} {'error':>9} {'wall/design':>12} {'vs MuJoCo 50 us':>16}")
    for name, err, wall in rows:
        print(f"{name:58} {err:9.1e} {wall * 1e3:9.1f} ms {mujoco_wall / wall:14.1f}x")


if __name__ == "__main__":
    main()
