"""Agreement of pneuvib's routes with the independent models the tests compare them with.

The tests' tolerances sit near ten times these figures, so that a regression
shows; this prints the figures they come from, each against its reference:
- reduced: the time simulation (--json of pneuvib simulate) against the
  hand-written 3-DOF platform on massless legs (tests/reduced_platform_model.py);
- periodic: the collocation against the full chain's time simulation (linear
  springs, gas springs, the chamber drive);
- mujoco: the time simulation against MuJoCo at a 50 us step;
- drake: the planar and spatial URDFs in Drake (SAP, extrapolated in the step).
Run: python benchmarks/accuracy.py [reduced|periodic|mujoco|drake ...]
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

TESTS = Path(__file__).resolve().parents[1] / "tests"
sys.path.insert(0, str(TESTS))

from pneuvib.ellipse import Ellipse  # noqa: E402
from pneuvib.machine import load_machine  # noqa: E402
from pneuvib.simulation import SimulationSettings  # noqa: E402
from pneuvib.steady_state import PeriodicOrbit, simulate_machine  # noqa: E402

AXES = ("xa", "za", "a", "b")


def relative(ours: Ellipse, theirs: Ellipse) -> float:
    return max(abs(getattr(ours, key) / getattr(theirs, key) - 1.0) for key in AXES)


def reduced():
    from reduced_platform_model import ReducedPlatformModel
    from test_reduced_model import DESIGN_POINTS, MASSLESS

    for design in DESIGN_POINTS:
        machine = load_machine(overrides=MASSLESS + design)
        harmonics = ReducedPlatformModel(machine).steady_harmonics()
        error = relative(simulate_machine(machine).ellipse, Ellipse.from_harmonics(*harmonics))
        print(f"reduced   {','.join(design) or 'nominal':70s} ellipse {error:.2e}")


def periodic():
    reference = load_machine()
    designs = {"nominal": {}, "design": {"supports.stiffness": 7e4, "drive.phase_offset": 2.042, "drive.force_amplitude": 845.0}}
    for name, design in designs.items():
        machine = reference.with_overrides(design)
        orbit = PeriodicOrbit(machine).solve()
        simulated = simulate_machine(machine, SimulationSettings(steps_per_period=128), tolerance=1e-8)
        print(
            f"periodic  {name:10s} ellipse {relative(orbit.ellipse, simulated.ellipse):.2e}, alpha "
            f"{abs(orbit.ellipse.alpha - simulated.ellipse.alpha):.1e} rad, mean {np.max(np.abs(orbit.mean - simulated.mean)):.1e} m"
        )
    for name, design in {"gas": {"supports.model": "gas"}, "chamber": {"drive.model": "chamber", "drive.force_amplitude": 300.0}}.items():
        machine = reference.with_overrides(design)
        error = relative(
            PeriodicOrbit(machine).solve().ellipse, simulate_machine(machine, SimulationSettings(steps_per_period=128)).ellipse
        )
        print(f"periodic  {name:10s} ellipse {error:.2e}")


def mujoco():
    from pneuvib.export.mujoco_simulation import MujocoMachine
    from test_mujoco import PRELOADED

    reference = load_machine()
    for name, design in {"nominal": [], "design": ["supports.stiffness=7e4", "drive.phase_offset=2.042"], "preloaded": PRELOADED}.items():
        machine = reference.with_overrides(design)
        ours, theirs = simulate_machine(machine), MujocoMachine(machine, timestep=5e-5).steady_state(periods=10)
        print(
            f"mujoco    {name:10s} ellipse {relative(ours.ellipse, theirs.ellipse):.2e}, alpha "
            f"{abs(ours.ellipse.alpha - theirs.ellipse.alpha):.1e} rad, mean {np.max(np.abs(ours.mean - theirs.mean)):.1e} m"
        )


def drake():
    import test_drake
    from pneuvib.steady_state.time_domain import simulate_machine
    from test_spatial_machine import EXAMPLE

    machine = load_machine()
    period = machine.drive.period
    coarse, fine = test_drake.drake_harmonics(machine, period / 320), test_drake.drake_harmonics(machine, period / 640)
    found = 2 * fine - coarse  # first order in the step
    ours = simulate_machine(machine).as_dict()
    e = ours["ellipse"]
    phases = max(abs(math.remainder(found[2] - e["phase_x"], 2 * math.pi)), abs(math.remainder(found[3] - e["phase_z"], 2 * math.pi)))
    print(
        f"drake     planar     xa {abs(found[0] / e['xa'] - 1):.2e}, za {abs(found[1] / e['za'] - 1):.2e}, phases {phases:.1e} rad, "
        f"mean z {abs(found[4] - ours['mean']['z']):.1e} m"
    )
    spatial = load_machine(EXAMPLE)
    period, harmonics = spatial.drive.period, []
    for step in (period / 320, period / 640):
        plant, times, states = test_drake.simulate_in_drake(
            spatial, test_drake.REPOSITORY / "urdf" / "pneuvib_spatial.urdf", step, periods=30
        )
        start = plant.GetBodyByName("platform").floating_positions_start()
        harmonics.append(test_drake.last_period_harmonics(spatial, step, times, states[start + 4 : start + 7])[1])
    found = 2 * harmonics[1] - harmonics[0]
    ours = simulate_machine(spatial, SimulationSettings(integrator="reduced"), tolerance=1e-8)
    print(
        f"drake     spatial    CM amplitudes {np.max(np.abs(np.abs(found) / ours.cm_amplitude - 1)):.2e}, "
        f"phases {np.max(np.abs(np.angle(found) - ours.cm_phase)):.1e} rad"
    )


ROUTES = {"reduced": reduced, "periodic": periodic, "mujoco": mujoco, "drake": drake}

if __name__ == "__main__":
    for name in sys.argv[1:] or ROUTES:
        ROUTES[name]()
