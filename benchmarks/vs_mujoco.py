"""pneuvib against MuJoCo on the same reference machine, in one run, like for like.

MuJoCo runs the MJCF that pneuvib exports (``<equality connect>`` closures,
springs and dampers on the slide joints, motors on the actuators). Both
engines simulate from rest with the same stopping rule, period by period
until the CM path repeats within the same tolerance (pneuvib's
``period_change``), so they cover the same span; MuJoCo runs each period's
steps in C with ``mujoco.rollout`` on the drive sampled beforehand, so no
Python runs between its steps; pneuvib's reduced time simulation runs
CVODES in C on the compiled reduced dynamics, one period per call. pneuvib also gives the ellipse by the
periodic collocation and the linear model. Every error is against a
converged reference (collocation with H = 6, checked against MuJoCo at a
10 µs step). Each engine's model is built once beforehand (build times
printed separately); ratios are to MuJoCo at the step that reaches 0.1 %,
per design and per simulated second.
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
from pneuvib.simulation.reduced_time_simulation import ReducedTimeSimulation
from pneuvib.steady_state import simulate_machine
from pneuvib.steady_state.time_domain import steady_state_by_simulation

KEYS = ("xa", "za", "a", "b")
TOLERANCE = 1e-4  # the time routes' stopping rule: a CM path repeating to 1e-4 of the ellipse's size
BATCH = 1000
PERIODIC_BATCH = 256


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
    mujoco_100us = MujocoMachine(machine, timestep=1e-4)
    period = machine.drive.period
    rows = []
    for name, engine in (("MuJoCo RK4 in C (rollout), 100 us step", mujoco_100us), ("MuJoCo RK4 in C (rollout), 50 us step", mujoco_50us)):
        engine.steady_state_rollout(tolerance=TOLERANCE)  # warm up the rollout's thread pool
        (result, periods), wall = timed(lambda: engine.steady_state_rollout(tolerance=TOLERANCE), 3)
        rows.append((f"{name}, {periods} periods", error(result.ellipse), wall, periods))
    mujoco_wall, mujoco_periods = rows[-1][2], rows[-1][3]
    for steps in (32, 64):
        settings = SimulationSettings(steps_per_period=steps)
        result, wall = timed(lambda: simulate_machine(machine, settings, tolerance=TOLERANCE))
        rows.append(
            (f"pneuvib time simulation, {steps} steps/period, {result.periods} periods", error(result.ellipse), wall, result.periods)
        )
    for samples, integration in ((64, 1e-7), (16, 1e-7), (16, 1e-5)):
        simulation = ReducedTimeSimulation(
            machine, SimulationSettings(steps_per_period=samples, integrator="reduced", integration_tolerance=integration)
        )
        steady_state_by_simulation(simulation, tolerance=TOLERANCE)  # its integrators are built on the first run
        result, wall = timed(lambda: steady_state_by_simulation(simulation, tolerance=TOLERANCE), 5)
        rows.append(
            (
                f"pneuvib reduced time simulation (CVODES in C), {samples} samples/period, tol {integration:g}, {result.periods} periods",
                error(result.ellipse),
                wall,
                result.periods,
            )
        )
    ellipse, wall = timed(lambda: orbit.solve().ellipse)
    rows.append(("pneuvib periodic collocation, H = 3", error(ellipse), wall, None))
    ellipse, wall = timed(lambda: LinearModel(machine, dynamics=dynamics).response().ellipse, 200)
    rows.append(("pneuvib linear model, one design", error(ellipse), wall, None))
    designs = design_batch(machine, BATCH)
    states, wall = timed(lambda: orbit.solve_batch(designs[:PERIODIC_BATCH]), 3)
    rows.append((f"pneuvib periodic collocation, batch of {PERIODIC_BATCH} designs", error(states[0].ellipse), wall / PERIODIC_BATCH, None))
    responses, wall = timed(lambda: [model.response() for model in LinearModel.for_designs(machine, designs, dynamics=dynamics)], 5)
    rows.append((f"pneuvib linear model, batch of {BATCH} designs", error(responses[0].ellipse), wall / BATCH, None))
    print(f"stopping rule for both time routes: period-to-period change below {TOLERANCE:g}")
    print(f"{'method':96} {'error':>9} {'wall/design':>12} {'vs MuJoCo 50 us':>16} {'per simulated s':>16} {'ratio':>7}")
    mujoco_per_second = mujoco_wall / (mujoco_periods * period)
    for name, err, wall, periods in rows:
        per_second = f"{wall / (periods * period):13.3f} s {mujoco_per_second / (wall / (periods * period)):6.1f}x" if periods else " " * 24
        print(f"{name:96} {err:9.1e} {wall * 1e3:9.3f} ms {mujoco_wall / wall:14.1f}x {per_second}")


def design_batch(machine, count):
    """The nominal design, then count − 1 random ones within ±30 % of it (seeded)."""
    nominal = nominal_vector(machine)
    spread = np.random.default_rng(0).uniform(-0.3, 0.3, (count - 1, len(nominal)))
    return np.vstack([nominal, nominal * (1.0 + spread)])


if __name__ == "__main__":
    main()
