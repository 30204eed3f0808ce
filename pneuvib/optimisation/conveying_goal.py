"""The convey design problem's goal: a conveying velocity, one way and uniform along the deck.

The objective is the deck's mean squared relative deviation from the target,
J = Σ wᵢ ((vᵢ − v*) / v*)², with trapezoidal weights wᵢ over the deck's
length (Σ wᵢ = 1): it is 0 only when every point conveys at v*, so it asks
for the velocity, its direction and its uniformity at once. The throw number
at every point stays inside a window (a hopping regime that stays periodic:
above Γ ≈ 3.3 a flight outlasts a period and the motion turns chaotic).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneuvib.deck.deck_profile import DEFAULT_POINTS, DeckProfile
from pneuvib.deck.placement_ensemble import DEFAULT_PLACEMENTS, checked_placements
from pneuvib.exceptions import InputError

DEFAULT_THROW_WINDOW = (1.2, 3.0)  # hopping at every point, and periodic (Γ < 3.3)
UNIFORM_TOLERANCE = 0.1  # every point within ±10 % of the target counts as uniform


def throw_violation(throw_numbers, window: tuple[float, float]) -> float:
    """How far the throw numbers leave ``window`` = (Γ_min, Γ_max), at the worst point (0 inside) [-]."""
    low, high = window
    throws = np.asarray(throw_numbers, dtype=float)
    return float(max(0.0, low - throws.min(), throws.max() - high))


def checked_deck(throw_window: tuple[float, float], points: int, placements: int) -> None:
    """A deck goal's throw window, deck points and placements, checked.

    Raises:
        InputError: A window not 0 <= LO < HI, fewer than 2 points or no placement.
    """
    low, high = throw_window
    if not (math.isfinite(low) and math.isfinite(high) and 0.0 <= low < high):
        raise InputError("throw_window", (low, high), "LO:HI with 0 <= LO < HI, e.g. 1.2:3.0")
    if not (isinstance(points, int) and points >= 2):
        raise InputError("points", points, "an integer >= 2")
    checked_placements(placements)


@dataclass(frozen=True)
class ConveyingGoal:
    """A wanted conveying velocity along the whole deck.

    Attributes:
        velocity: v* [m/s], positive toward the deck's +x end; its sign is the direction.
        throw_window: (Γ_min, Γ_max) that every deck point's throw number keeps [-].
        points: Deck points N, from end to end.
        placements: Placement phases per deck point (the velocity is the ensemble's).
    """

    velocity: float
    throw_window: tuple[float, float] = DEFAULT_THROW_WINDOW
    points: int = DEFAULT_POINTS
    placements: int = DEFAULT_PLACEMENTS

    def __post_init__(self):
        if not (math.isfinite(self.velocity) and self.velocity != 0.0):
            raise InputError("target_velocity", self.velocity, "a finite, nonzero velocity [m/s] (its sign is the direction)")
        checked_deck(self.throw_window, self.points, self.placements)

    @staticmethod
    def weights(positions: np.ndarray) -> np.ndarray:
        """Trapezoidal weights over the deck coordinates, summing to 1."""
        s = np.asarray(positions, dtype=float)
        spans = np.diff(s)
        weights = np.zeros(len(s))
        weights[:-1] += spans / 2.0
        weights[1:] += spans / 2.0
        return weights / weights.sum()

    def squared_error(self, velocities, positions: np.ndarray):
        """J = Σ wᵢ ((vᵢ − v*) / v*)² (numbers or a CasADi expression of the velocities)."""
        weights = self.weights(positions)
        return sum(float(w) * ((velocities[i] - self.velocity) / self.velocity) ** 2 for i, w in enumerate(weights))

    def throw_violation(self, throw_numbers: np.ndarray) -> float:
        """How far the throw numbers leave the window, at the worst point (0 inside) [-]."""
        return throw_violation(throw_numbers, self.throw_window)

    def deviation(self, profile: DeckProfile) -> float:
        """The largest relative deviation from the target over the deck, max |vᵢ − v*| / |v*| [-]."""
        return float(np.max(np.abs(profile.velocities - self.velocity)) / abs(self.velocity))

    def one_way(self, profile: DeckProfile) -> bool:
        """Every deck point conveys in the target's direction."""
        return bool(np.all(np.sign(self.velocity) * profile.velocities > 0.0))

    def verdict(self, profile: DeckProfile) -> str:
        """ "uniform" (every point within ±``UNIFORM_TOLERANCE`` of the target), "one-way" (every point
        conveys the target's way, not uniformly) or "split" (some point rests or conveys the other way)."""
        if not self.one_way(profile):
            return "split"
        return "uniform" if self.deviation(profile) <= UNIFORM_TOLERANCE else "one-way"
