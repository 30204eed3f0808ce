"""pneuvib against MuJoCo on the same reference machine, in one run.

MuJoCo runs the MJCF that pneuvib exports (``<equality connect>`` closures,
springs and dampers on the slide joints, motors on the actuators) and steps
from rest to the steady state. pneuvib gives the ellipse by its time
simulation, by the periodic collocation and by the linear model. Every
method's error is against a converged reference (collocation with H = 6,
checked against MuJoCo at a 10 µs step). Wall time per design is measured as
in a sweep over the design parameters (F0, Δφ, k, c, ω): each engine's model
is built once beforehand (build times are printed separately), and the
linear model is timed both for one design alone and for a batch of designs
solved together. Ratios are to MuJoCo at the step that reaches 0.1 %.
Run: python benchmarks/vs_mujoco.py
"""

from __future__ import annotations

import time

import numpy as np

from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.steady_state import PeriodicOrbit
from pneuvib.export.mujoco_simulation import MujocoMachine
from pneuvib.linear import LinearModel
from pneuvib.machine import load_machine
from pneuvib.simulation import SimulationSettings
from pneuvib.steady_state import simulate_machine

KEYS = ("xa", "za", "a", "b")
BATCH = 1000


def timed(function, repeats=3):
    """The value and the best wall time of ``repeats`` calls (this shared machine's timings are noisy)."""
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
    engines = {}
    for name, build in (
        ("MuJoCo model (MJCF compile), 50 us", lambda: MujocoMachine(machine, timestep=5e-5)),
        ("pneuvib periodic collocation", lambda: PeriodicOrbit(machine)),
        ("pneuvib reduced dynamics (linear model)", lambda: ReducedMachineDynamics(machine)),
    ):
        engines[name], wall = timed(build, 1)
        print(f"build once: {name}: {wall * 1e3:.1f} ms")
    mujoco_50us, orbit, dynamics = engines.values()
    rows = []
    ellipse, wall = timed(lambda: MujocoMachine(machine, timestep=1e-4).steady_state(periods=10).ellipse, 1)
    rows.append(("MuJoCo RK4, 100 us step, 10 periods", error(ellipse), wall))
    ellipse, wall = timed(lambda: mujoco_50us.steady_state(periods=10).ellipse, 3)
    rows.append(("MuJoCo RK4, 50 us step, 10 periods", error(ellipse), wall))
    mujoco_wall = wall
    for steps, tolerance in ((32, 1e-2), (64, 1e-6)):
        settings = SimulationSettings(steps_per_period=steps)
        ellipse, wall = timed(lambda: simulate_machine(machine, settings, tolerance=tolerance).ellipse)
        rows.append((f"pneuvib time simulation, {steps} steps/period, tol {tolerance:g}", error(ellipse), wall))
    ellipse, wall = timed(lambda: orbit.solve().ellipse)
    rows.append(("pneuvib periodic collocation, H = 3", error(ellipse), wall))
    ellipse, wall = timed(lambda: LinearModel(machine, dynamics=dynamics).response().ellipse, 200)
    rows.append(("pneuvib linear model, one design", error(ellipse), wall))
    designs = design_batch(machine, BATCH)
    responses, wall = timed(lambda: [model.response() for model in LinearModel.for_designs(machine, designs, dynamics=dynamics)], 5)
    rows.append((f"pneuvib linear model, batch of {BATCH} designs", error(responses[0].ellipse), wall / BATCH))
    print(f"{'method':58} {'error':>9} {'wall/design':>12} {'vs MuJoCo 50 us':>16}")
    for name, err, wall in rows:
        print(f"{name:58} {err:9.1e} {wall * 1e3:9.3f} ms {mujoco_wall / wall:14.1f}x")


def design_batch(machine, count):
    """The nominal design, then count − 1 random ones within ±30 % of it (seeded)."""
    nominal = nominal_vector(machine)
    spread = np.random.default_rng(0).uniform(-0.3, 0.3, (count - 1, len(nominal)))
    return np.vstack([nominal, nominal * (1.0 + spread)])


if __name__ == "__main__":
    main()
