"""The conveying model's speed: one deck point (with and without its exact gradient), placement
ensembles against one placement, a 21-point deck profile from a known steady state, and the convey
design problem.

Run: python benchmarks/convey.py
"""

from __future__ import annotations

import math

from pneuvib.deck import DeckHarmonics, ParticleModel, deck_profile
from pneuvib.deck.conveying_sensitivity import ConveyingSensitivity
from pneuvib.deck.placement_ensemble import placement_ensemble
from pneuvib.machine import load_machine
from pneuvib.optimisation.conveying_goal import ConveyingGoal
from pneuvib.optimisation.design_problem import DesignProblem
from pneuvib.steady_state.methods import steady_state_of
from timing import best_of

OMEGA = 2 * math.pi * 16


def main():
    print("one deck point (an elliptic motion, A_t = 0.6 A_n, e = 0 unless said):")
    for throw, mu, e in ((0.6, 0.5, 0.0), (1.5, 0.5, 0.0), (2.5, 0.5, 0.0), (3.2, 0.5, 0.0), (1.5, 0.5, 0.3), (2.5, 0.5, 0.3)):
        normal = throw * 9.81 / OMEGA**2
        harmonics = DeckHarmonics(0.6 * normal, 0.3, normal, 1.9, OMEGA)
        model = ParticleModel(mu, e)
        result = model.convey(harmonics)
        wall = best_of(20, lambda: model.convey(harmonics))
        ensemble = best_of(20, lambda: placement_ensemble(model, harmonics))
        sensitivity = ConveyingSensitivity(model)
        sensitivity.gradient(harmonics)  # its Function built once per event sequence
        with_gradient = best_of(20, lambda: sensitivity.gradient(harmonics))
        kind = "averaged over 500 periods (chaotic)" if result.cycle is None else f"repeats every {result.cycle} period(s)"
        print(
            f"  Γ = {throw:.1f}, μ = {mu}, e = {e}: {result.regime:12} {kind:36} one placement {wall * 1e3:7.3f} ms, "
            f"16 placements {ensemble * 1e3:7.3f} ms ({ensemble / wall:4.1f}×), with their gradient {with_gradient * 1e3:7.3f} ms "
            f"({with_gradient / ensemble:.2f}× the 16)"
        )
    print("placement ensembles at one bouncing deck point (Γ 2.2, μ 0.3, e 0.3, A_t = 0.4 A_n: two motions):")
    normal = 2.2 * 9.81 / OMEGA**2
    harmonics, model = DeckHarmonics(0.4 * normal, 2.1, normal, 1.6, OMEGA, 0.05), ParticleModel(0.3, 0.3)
    one = best_of(10, lambda: placement_ensemble(model, harmonics, 1))
    for placements in (8, 16, 32):
        wall = best_of(10, lambda: placement_ensemble(model, harmonics, placements))
        found = placement_ensemble(model, harmonics, placements)
        print(
            f"  {placements:2d} placements: {wall * 1e3:6.2f} ms ({wall / one:4.1f}x one placement's {one * 1e3:.2f} ms), "
            f"{len(found.attractors)} motions, shares {', '.join(f'{a.share:.3f}' for a in found.attractors)}"
        )
    machine = load_machine()
    steady = steady_state_of(machine, "periodic")
    deck_profile(machine, steady.period)  # warm up
    single = best_of(10, lambda: deck_profile(machine, steady.period, placements=1))
    wall = best_of(10, lambda: deck_profile(machine, steady.period))
    print(
        f"21-point deck profile of the reference machine from its periodic steady state: {wall * 1e3:.1f} ms with 16 placements "
        f"a point, {single * 1e3:.1f} ms with one ({wall / single:.1f}x)"
    )
    for overrides in ({"material.restitution": 0.3, "material.friction": 0.3}, {"material.restitution": 0.3, "deck.inclination": 0.1}):
        loaded = machine.with_overrides(overrides)
        period = steady_state_of(loaded, "periodic").period
        single = best_of(3, lambda: deck_profile(loaded, period, placements=1))
        wall = best_of(3, lambda: deck_profile(loaded, period))
        label = ", ".join(f"{k}={v:g}" for k, v in overrides.items())
        print(f"  with {label}: {wall * 1e3:.1f} ms against {single * 1e3:.1f} ms ({wall / single:.1f}x)")
    wall_steady = best_of(10, lambda: steady_state_of(machine, "periodic"))
    print(f"  the steady state itself (periodic collocation): {wall_steady * 1e3:.1f} ms")
    result = DesignProblem(machine).solve_convey(ConveyingGoal(0.005))
    print(
        f"optimize --problem convey (5 mm/s, 21 points, {result.starts} starts): {result.wall_s:.2f} s, "
        f"{result.iterations} IPOPT iterations in the best start, verdict {result.verdict}"
    )


if __name__ == "__main__":
    main()
