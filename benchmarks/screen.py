"""``pneuvib screen``'s cost after the steady state: the 21-point deck profile (16 placements a point)
and the kinetic screening model on the shipped gravel feed's 10 size classes, with its capacity search,
on the reference machine conveying one way (drive.phase_offset = -0.3 rad); and optimize --problem
screen on a sloped deck.

Run: python benchmarks/screen.py
"""

from __future__ import annotations

from pneuvib.deck.deck_profile import deck_profile
from pneuvib.deck.screening import ScreeningModel
from pneuvib.machine import load_machine
from pneuvib.machine.machine_file import feed_overrides
from pneuvib.optimisation.design_problem import DesignProblem
from pneuvib.optimisation.screening_goal import ScreenGoal
from pneuvib.steady_state.methods import steady_state_of
from timing import best_of


def main():
    machine = load_machine(None, {**feed_overrides("gravel"), "drive.phase_offset": -0.3})
    period = steady_state_of(machine, "periodic").period
    model = ScreeningModel(machine)
    profile = deck_profile(machine, period)
    result = model.screen_profile(profile)
    print(
        f"reference machine, drive.phase_offset = -0.3, gravel feed {machine.feed.mass_flow} kg/s in {len(result.feed)} classes: "
        f"efficiency {result.efficiency:.4f}, d50 {result.d50 * 1e3:.2f} mm, capacity {result.capacity:.3g} kg/s"
    )
    for placements in (1, 16):
        wall = best_of(5, lambda: deck_profile(machine, period, 21, placements))
        print(f"  21-point deck profile, {placements:2d} placement(s) a point: {wall * 1e3:7.1f} ms")
    screening = best_of(10, lambda: model.screen_profile(profile))
    one_rate = best_of(10, lambda: model.recovery(profile, [machine.feed.mass_flow]))
    print(f"  the screening model with its capacity search: {screening * 1e3:6.1f} ms (one feed rate's march {one_rate * 1e3:.2f} ms)")
    total = best_of(5, lambda: model.screen_profile(deck_profile(machine, period)))
    print(f"  screen after the steady state (profile + screening): {total * 1e3:.1f} ms")
    sloped = load_machine(None, {**feed_overrides("gravel"), "deck.inclination": -0.2, "drive.phase_offset": 0.5})
    for points, placements in ((11, 4), (21, 16)):
        result = DesignProblem(sloped).solve_screen(ScreenGoal(points=points, placements=placements), starts=1)
        summary = result.screening_summary()
        print(
            f"optimize --problem screen (capacity, sloped deck, {points} points x {placements} placements, 1 start): "
            f"{result.wall_s:.1f} s, {result.iterations} IPOPT iterations, {result.status}; capacity "
            f"{summary['start']['capacity']:.3f} -> {summary['design']['capacity']:.3f} kg/s"
        )


if __name__ == "__main__":
    main()
