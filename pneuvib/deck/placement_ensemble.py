"""The material arriving at every phase: the particle model started from placements over a period.

On a bouncing deck (restitution e > 0) one deck point can hold several stable motions, and which
one a particle ends in depends on the phase at which it arrives. Material arrives at every phase,
so a stream of it conveys at the mean over placements. Here a particle is placed at rest on the
deck at N phases ωt₀ = 2π j / N (j = 0 … N − 1), each followed to its regime by
:class:`~pneuvib.deck.particle_model.ParticleModel`; the regimes it reaches are grouped into
distinct motions (attractors: the same regime and cycle, and the same velocity to the model's
``same_velocity`` of the deck's speed), each with its share of the placements. The ensemble's
conveying velocity, flight fraction and landings are the share-weighted means.

Placements share work: a particle's motion after a stick depends only on when the stick ends, so
a placement that reaches the end of a stick already followed joins that motion there
(``junctions`` of :meth:`ParticleModel.convey`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.deck.particle_model import ConveyingResult, DeckHarmonics, ParticleModel
from pneuvib.exceptions import InputError

DEFAULT_PLACEMENTS = 16


@dataclass(frozen=True)
class Attractor:
    """One distinct motion that placements reach.

    Attributes:
        result: Its figures (from the first placement that reached it).
        share: The share of placements that reach it [-].
        placement_phases: The placement phases ωt₀ that reach it [rad].
    """

    result: ConveyingResult
    share: float
    placement_phases: tuple[float, ...]

    @property
    def conveying_velocity(self) -> float:
        """Its mean velocity along the deck [m/s], positive toward +x."""
        return self.result.conveying_velocity

    @property
    def regime(self) -> str:
        """Its regime (see :class:`~pneuvib.deck.particle_model.ConveyingResult`)."""
        return self.result.regime

    @property
    def cycle(self) -> Optional[int]:
        """It repeats every ``cycle`` periods; None when chaotic (averaged)."""
        return self.result.cycle


@dataclass(frozen=True)
class PlacementEnsemble:
    """The particle model from ``placements`` phases on one deck point.

    Attributes:
        attractors: The distinct motions, the largest share first.
        placements: N.
        angular_frequency: ω [rad/s].

    The figures a deck profile reads (``conveying_velocity``, ``flight_fraction``,
    ``landings_per_period``) are share-weighted means; the others (``regime``, ``cycle``,
    ``takeoff_phase``, ``landing_phase``, ``periods``, ``window``) are the largest share's.
    """

    attractors: tuple[Attractor, ...]
    placements: int
    angular_frequency: float

    @property
    def multistable(self) -> bool:
        """More than one motion is reached."""
        return len(self.attractors) > 1

    @property
    def dominant(self) -> ConveyingResult:
        """The largest share's figures."""
        return self.attractors[0].result

    @property
    def conveying_velocity(self) -> float:
        """Σ share × velocity [m/s]."""
        return sum(a.share * a.result.conveying_velocity for a in self.attractors)

    @property
    def flight_fraction(self) -> float:
        """Σ share × flight fraction [-]."""
        return sum(a.share * a.result.flight_fraction for a in self.attractors)

    @property
    def landings_per_period(self) -> float:
        """Σ share × landings per period [-]."""
        return sum(a.share * a.result.landings_per_period for a in self.attractors)

    @property
    def regime(self) -> str:
        return self.dominant.regime

    @property
    def cycle(self) -> Optional[int]:
        return self.dominant.cycle

    @property
    def takeoff_phase(self) -> Optional[float]:
        return self.dominant.takeoff_phase

    @property
    def landing_phase(self) -> Optional[float]:
        return self.dominant.landing_phase

    @property
    def periods(self) -> int:
        return self.dominant.periods

    @property
    def window(self) -> tuple:
        return self.dominant.window

    @property
    def averaged(self) -> bool:
        return self.dominant.averaged

    def placement_start(self, attractor: Attractor) -> float:
        """The time [s] of ``attractor``'s first placement."""
        return attractor.placement_phases[0] / self.angular_frequency


def checked_placements(placements: int) -> int:
    """N, checked.

    Raises:
        InputError: Not an integer >= 1.
    """
    if isinstance(placements, bool) or not isinstance(placements, int) or placements < 1:
        raise InputError("placements", placements, "an integer >= 1")
    return placements


def placement_ensemble(model: ParticleModel, harmonics: DeckHarmonics, placements: int = DEFAULT_PLACEMENTS) -> PlacementEnsemble:
    """The motions a particle reaches on ``harmonics`` from ``placements`` phases over a period:
    a planar deck point's (:class:`ParticleModel`), or a spatial deck's with
    :class:`~pneuvib.deck.surface_particle_model.SurfaceParticleModel` and its
    :class:`~pneuvib.deck.surface_particle_model.SurfaceHarmonics` (velocities (t₁, t₂) then, their
    distance the test of one motion).

    Raises:
        InputError: ``placements`` is not an integer >= 1.
    """
    placements = checked_placements(placements)
    omega, speed = harmonics.angular_frequency, harmonics.speed
    junctions: dict = {}
    groups: list[list] = []  # [result, phases]
    for j in range(placements):
        phase = 2.0 * math.pi * j / placements
        result = model.convey(harmonics, start=phase / omega, junctions=junctions)
        for group in groups:
            if _same_motion(group[0], result, model.same_velocity * speed):
                group[1].append(phase)
                break
        else:
            groups.append([result, [phase]])
    groups.sort(key=lambda group: (-len(group[1]), group[1][0]))
    attractors = tuple(Attractor(result, len(phases) / placements, tuple(phases)) for result, phases in groups)
    return PlacementEnsemble(attractors, placements, omega)


def _same_motion(a: ConveyingResult, b: ConveyingResult, tolerance: float) -> bool:
    """Two regimes are one motion: the same regime and cycle (chaotic ones all alike) and velocity,
    to ``tolerance`` [m/s]."""
    if a.regime != b.regime or a.cycle != b.cycle:
        return False
    if a.cycle is None:
        return True
    return float(np.linalg.norm(np.subtract(a.conveying_velocity, b.conveying_velocity))) <= tolerance
