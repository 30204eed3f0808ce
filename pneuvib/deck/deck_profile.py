"""Conveying and screening along the deck: the particle model at points from end to end.

* **Velocity profile**: the particle model (:mod:`particle_model`) at each deck
  point, placed at rest at N phases over a period (:mod:`placement_ensemble`):
  each point's velocity is the share-weighted mean of the motions it reaches,
  and the point is multistable where it reaches more than one; the profile's
  mean over the deck (trapezoidal, by length).
* **Splits**: where the velocity changes sign between two points (linear
  interpolation): material on either side moves apart (a split, v falls
  through 0 toward +x) or together (a pile-up, v rises through 0).
* **Residence time** ∫ ds / |v| over the deck, when the flow runs one way over
  all of it (None otherwise: the material never crosses).
* **Screening** (with a ``[screen]``): Gaudin's probability that a particle of
  size d passes a square aperture w of wire c at one landing,
  p = A₀ (1 − d/w)² with A₀ the mesh's open area (``Screen.passage_probability``;
  ((w − d) / (w + c))² for the square mesh's own); the landings while it crosses the deck,
  n = ∫ (landings per period × f) / |v| ds; and the fraction passing,
  1 − (1 − p)ⁿ. Its limits: one particle size, no stratification through a
  bed (a thin layer), and a landing counts as one trial wherever it falls.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.interruption import raise_if_interrupted
from pneuvib.deck.deck_motion import DeckPoint, deck_motion, deck_positions
from pneuvib.deck.particle_model import ParticleModel
from pneuvib.deck.placement_ensemble import DEFAULT_PLACEMENTS, PlacementEnsemble, checked_placements, placement_ensemble
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.machine.parameters import Machine

DEFAULT_POINTS = 21


@dataclass(frozen=True)
class Split:
    """Where the conveying velocity changes sign.

    Attributes:
        position: Deck coordinate [m].
        kind: "split" (the material moves apart there) or "pile-up" (it meets).
    """

    position: float
    kind: str


@dataclass(frozen=True)
class Screening:
    """A screen's passage of particles of one size while they cross the deck.

    Attributes:
        passage_probability: Gaudin's p per landing [-].
        landings: Landings while crossing the deck [-].
        passing_fraction: 1 − (1 − p)ⁿ [-].
    """

    passage_probability: float
    landings: float
    passing_fraction: float


@dataclass(frozen=True)
class DeckProfile:
    """The deck from end to end.

    Attributes:
        points: Each deck point's motion.
        conveying: The particle model at each point, from ``placements`` placement phases.
        mean_conveying_velocity: Length-weighted mean over the deck [m/s], positive toward +x.
        splits: Where the velocity changes sign.
        residence_time: Time to cross the deck [s], or None when the flow does not run one way.
        screening: With a ``[screen]``, the passage of ``material.particle_size``; else None.
        placements: Placement phases per point.
    """

    points: tuple[DeckPoint, ...]
    conveying: tuple[PlacementEnsemble, ...]
    mean_conveying_velocity: float
    splits: tuple[Split, ...]
    residence_time: Optional[float]
    screening: Optional[Screening]
    placements: int = DEFAULT_PLACEMENTS

    @property
    def multistable(self) -> np.ndarray:
        """Which points reach more than one motion."""
        return np.array([c.multistable for c in self.conveying], dtype=bool)

    @property
    def positions(self) -> np.ndarray:
        """Deck coordinates [m]."""
        return np.array([p.position for p in self.points])

    @property
    def velocities(self) -> np.ndarray:
        """Conveying velocities [m/s]."""
        return np.array([c.conveying_velocity for c in self.conveying])


def one_way(velocities) -> bool:
    """The flow runs one way over every deck point (no split, pile-up or rest)."""
    v = np.asarray(velocities, dtype=float)
    return bool(np.all(v > 0.0) or np.all(v < 0.0))


def sign_changes(positions: np.ndarray, velocities: np.ndarray) -> list[Split]:
    """Where ``velocities`` along the deck (at ``positions`` [m], ascending) change sign, by linear
    interpolation: a split where v rises through 0 toward +x (the material moves apart), a
    pile-up where it falls (it meets)."""
    s, v = np.asarray(positions, dtype=float), np.asarray(velocities, dtype=float)
    splits = []
    for i in range(len(s) - 1):
        if v[i] == 0.0 or np.sign(v[i]) == np.sign(v[i + 1]):
            continue
        where = s[i] + (s[i + 1] - s[i]) * v[i] / (v[i] - v[i + 1])
        splits.append(Split(float(where), "split" if v[i] < 0.0 < v[i + 1] else "pile-up"))
    return splits


def deck_profile(
    machine: Machine, period: PlatformPeriod, points: int = DEFAULT_POINTS, placements: int = DEFAULT_PLACEMENTS
) -> DeckProfile:
    """The deck profile of ``machine`` in its steady ``period``, from ``placements`` placement phases
    per point.

    Raises:
        InputError: ``points`` below 2 or ``placements`` below 1.
    """
    placements = checked_placements(placements)
    motion = deck_motion(machine, period, deck_positions(machine, points))
    model = ParticleModel(machine.material.friction, machine.material.restitution)
    conveying = []
    for point in motion:
        raise_if_interrupted()  # a signal that a library caught ends the profile at the next point
        conveying.append(placement_ensemble(model, point.harmonics, placements))
    conveying = tuple(conveying)
    s = np.array([p.position for p in motion])
    v = np.array([c.conveying_velocity for c in conveying])
    mean = float(np.trapezoid(v, s) / (s[-1] - s[0]))
    splits = sign_changes(s, v)
    crosses = one_way(v)
    residence = float(np.trapezoid(1.0 / np.abs(v), s)) if crosses else None
    screening = None
    if machine.screen is not None and crosses:
        probability = float(machine.screen.passage_probability(machine.material.particle_size))
        frequency = period.angular_frequency / (2.0 * np.pi)
        landings = float(np.trapezoid(np.array([c.landings_per_period for c in conveying]) * frequency / np.abs(v), s))
        screening = Screening(float(probability), landings, float(1.0 - (1.0 - probability) ** landings))
    return DeckProfile(tuple(motion), conveying, mean, tuple(splits), residence, screening, placements)
