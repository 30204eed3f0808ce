"""pneuvib dem on LIGGGHTS: particle-steps per second on one core, and the share of the run's wall
time spent outside the engine (the steady state, writing the inputs, starting the processes,
reading their output, the particle model beside it), for cells and for strips (the strip's cost a
step, its particles held); and the coupled run against the one-way run.

Run: python benchmarks/dem.py   (needs Debian's liggghts)
"""

from __future__ import annotations

import time as clock

from pneuvib.dem.coupling import coupled_orbit
from pneuvib.dem.dem_profile import dem_profile
from pneuvib.dem.dem_strip import dem_strip
from pneuvib.dem.liggghts_strip import strip_steps
from pneuvib.dem.liggghts_engine import LiggghtsEngine
from pneuvib.machine import load_machine
from pneuvib.machine.machine_file import feed_overrides
from pneuvib.steady_state.methods import steady_state_of


def main():
    machine = load_machine(None, {"material.restitution": 0.3})
    engine = LiggghtsEngine()
    for particles, duration, points in ((100, 1.0, 3), (196, 1.0, 1)):
        start = clock.perf_counter()
        period = steady_state_of(machine, "periodic").period
        profile = dem_profile(machine, period, engine, particles=particles, duration=duration, points=points, window=(0.1, 0.3))
        wall = clock.perf_counter() - start
        inside = sum(cell.wall_s for cell in profile.cells)
        steps = sum(cell.steps * cell.cell.particles for cell in profile.cells)
        print(
            f"{profile.particles} particles a cell x {len(profile.cells)} cell(s), {profile.duration:.2f} s of machine time, "
            f"steps of {profile.cells[0].cell.step * 1e6:.2f} us: {wall:.2f} s in all, {steps / inside / 1e6:.2f} M particle-steps/s "
            f"in the engine, {100 * (wall - inside) / wall:.1f} % of the wall time outside it"
        )

    for label, overrides, options in (
        ("a thin layer, plain deck", {}, dict(fill="layer", window=(0.25, 0.4), duration=1.0)),
        ("the gravel fed, 5 mm mesh", feed_overrides("gravel"), dict(window=(0.3, 0.4), duration=0.5)),
    ):
        strip_machine = machine.with_overrides(overrides)
        start = clock.perf_counter()
        period = steady_state_of(strip_machine, "periodic").period
        strip = dem_strip(strip_machine, period, engine, **options)
        wall = clock.perf_counter() - start
        inside = strip.result.wall_s
        steps = strip_steps(strip.strip)[0] * len(strip.result.period_velocities)
        print(
            f"strip, {label}: {strip.particles} particles over {strip.strip.high - strip.strip.low:.2f} x {strip.strip.width:.4f} m, "
            f"{strip.duration:.2f} s of machine time in {steps} steps: {inside:.1f} s in the engine ({inside / steps * 1e6:.0f} us "
            f"a step), {100 * (wall - inside) / wall:.1f} % of the wall time outside it"
        )

    start = clock.perf_counter()
    period = steady_state_of(machine, "periodic").period
    dem_profile(machine, period, engine, particles=64, duration=0.5, points=3, cell=0.024)
    one_way = clock.perf_counter() - start
    start = clock.perf_counter()
    coupled = coupled_orbit(machine, engine, particles=64, duration=0.5, points=3, cell=0.024)
    both = clock.perf_counter() - start
    print(
        f"coupled (a 64-particle bed in 24 mm cells, 3 cells, 0.5 s): {both:.2f} s against {one_way:.2f} s one way "
        f"({both / one_way:.2f}x), {coupled.exchanges} exchange(s), settled {coupled.settled}"
    )


if __name__ == "__main__":
    main()
