"""The conveying model's speed: one deck point (with and without its exact gradient), a 21-point deck
profile from a known steady state, and the convey design problem.

Run: python benchmarks/convey.py
"""

from __future__ import annotations

import math

from pneuvib.deck import DeckHarmonics, ParticleModel, deck_profile
from pneuvib.deck.conveying_sensitivity import ConveyingSensitivity
from pneuvib.machine import load_machine
from pneuvib.optimisation.conveying_goal import ConveyingGoal
from pneuvib.optimisation.design_problem import DesignProblem
from pneuvib.steady_state.methods import steady_ellipse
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
        sensitivity = ConveyingSensitivity(model)
        sensitivity.gradient(harmonics)  # its Function built once per event sequence
        with_gradient = best_of(20, lambda: sensitivity.gradient(harmonics))
        kind = "averaged over 500 periods (chaotic)" if result.cycle is None else f"repeats every {result.cycle} period(s)"
        print(
            f"  Γ = {throw:.1f}, μ = {mu}, e = {e}: {result.regime:12} {kind:36} {wall * 1e3:7.3f} ms, "
            f"with its gradient {with_gradient * 1e3:7.3f} ms ({with_gradient / wall:.2f}×)"
        )
    machine = load_machine()
    steady = steady_ellipse(machine, "periodic")
    deck_profile(machine, steady.period)  # warm up
    wall = best_of(10, lambda: deck_profile(machine, steady.period))
    print(f"21-point deck profile of the reference machine from its periodic steady state: {wall * 1e3:.1f} ms")
    wall_steady = best_of(10, lambda: steady_ellipse(machine, "periodic"))
    print(f"  the steady state itself (periodic collocation): {wall_steady * 1e3:.1f} ms")
    result = DesignProblem(machine).solve_convey(ConveyingGoal(0.005))
    print(
        f"optimize --problem convey (5 mm/s, 21 points, {result.starts} starts): {result.wall_s:.2f} s, "
        f"{result.iterations} IPOPT iterations in the best start, verdict {result.verdict}"
    )


if __name__ == "__main__":
    main()
