"""The material's passage over a spatial machine's deck: streamlines of its conveying velocity.

On a spatial deck the material moves across the deck as well as along it. The deck points'
conveying velocities v = (v₁ along the deck, v₂ across it) [m/s], each point's placement ensemble's
mean on a grid of points along × across (:func:`~pneuvib.deck.surface_motion.surface_positions`),
are interpolated bilinearly, and so are their landings per period. Material fed at the feed end in
equal shares at the grid's lanes follows the field, ds/dt = v₁ and dw/dt = v₂. The deck's sides,
taken at the grid's outer lanes (a particle's size in from the edges), hold it in: at a side its
motion across stops and it moves on along the side.

When v₁ has one sign at every point (the flow runs one way, as :func:`one_way` asks of a planar deck),
each lane's streamline is integrated in s from end to end (the midpoint rule, ``STEPS`` steps per
grid interval), with its

* residence time τ = ∫ ds / |v₁| and
* landings n = ∫ f L / |v₁| ds (L the landings per period, f = ω/2π the drive's frequency).

The deck's residence time is the lanes' mean. With a ``[screen]``, Gaudin's p per landing
(:meth:`Screen.passage_probability`) gives each lane's passing fraction 1 − (1 − p)ⁿ, and the deck's
is their mean, since each lane carries an equal share of the feed. A deck where v₁ changes sign has no
crossing (None). The splits and pile-ups are where the across-mean of v₁ changes sign along the
deck (:func:`~pneuvib.deck.deck_profile.sign_changes`). With one lane this is the planar deck's
march along its centre line.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from pneuvib.deck.deck_profile import Screening, Split, one_way, sign_changes

STEPS = 16  # midpoint steps per grid interval along the deck


@dataclass(frozen=True)
class SurfaceTransport:
    """The material's passage over a spatial deck (see the module's notes).

    Attributes:
        mean_velocity: The area mean of (v₁, v₂) over the deck [m/s], shape (2,).
        splits: Where the across-mean v₁ changes sign.
        residence_times: Each lane's time to cross the deck [s], shape (lanes,); empty without a crossing.
        screening: With a ``[screen]`` and a crossing, the passage of ``material.particle_size``; else None.
        order: The grid's along positions' indices from the feed end, shape (k,); empty without a crossing.
        lanes: Each lane's (w [m], v₁ [m/s], landings per period [-]) at those positions, shape
            (lanes, k, 3), the feed end first; empty without a crossing.
    """

    mean_velocity: np.ndarray
    splits: tuple[Split, ...]
    residence_times: np.ndarray
    screening: Optional[Screening]
    order: np.ndarray
    lanes: np.ndarray

    @property
    def residence_time(self) -> Optional[float]:
        """The lanes' mean time to cross the deck [s]; None where the flow does not cross it."""
        return float(self.residence_times.mean()) if len(self.residence_times) else None

    @property
    def exits(self) -> np.ndarray:
        """Where each lane's streamline leaves the deck, w at its discharge end [m], shape (lanes,)."""
        return self.lanes[:, -1, 0] if self.lanes.size else np.zeros(0)


def surface_transport(
    along: np.ndarray,
    across: np.ndarray,
    velocities: np.ndarray,
    landings: np.ndarray,
    frequency: float,
    passage_probability: Optional[float] = None,
) -> SurfaceTransport:
    """The passage over a deck whose grid has ``along`` (k,) × ``across`` (m,) points [m], both ascending.

    Args:
        along: The points' deck coordinates s along the deck [m].
        across: Their coordinates w across it [m]; the outer two are the sides.
        velocities: (v₁, v₂) at each point [m/s], shape (k, m, 2).
        landings: Landings per period at each point [-], shape (k, m).
        frequency: The drive's frequency f [Hz].
        passage_probability: Gaudin's p per landing, or None (no screen).
    """
    along, across = np.asarray(along, dtype=float), np.asarray(across, dtype=float)
    velocities, landings = np.asarray(velocities, dtype=float), np.asarray(landings, dtype=float)
    centre_line = velocities[..., 0].mean(axis=1)
    area = np.trapezoid(velocities.mean(axis=1), along, axis=0) / (along[-1] - along[0])
    splits = tuple(sign_changes(along, centre_line))
    if not one_way(velocities[..., 0]):
        return SurfaceTransport(area, splits, np.zeros(0), None, np.zeros(0, dtype=int), np.zeros((0, 0, 3)))
    forward = velocities[0, 0, 0] > 0.0
    ends = (along[0], along[-1]) if forward else (along[-1], along[0])
    steps = STEPS * (len(along) - 1)
    h = (ends[1] - ends[0]) / steps
    w = across.copy()
    low, high = across[0], across[-1]
    time, count = np.zeros(len(w)), np.zeros(len(w))
    field = np.dstack([velocities, landings[..., None]])

    def slope(s, w):  # dw/ds, 1/|v₁|, L at (s, w)
        v1, v2, rate = _bilinear(along, across, field, s, w).T
        return v2 / v1, 1.0 / np.abs(v1), rate

    def sample(s, w):  # (w, v₁, L) of each lane at s
        v1, _, rate = _bilinear(along, across, field, s, w).T
        return np.column_stack([w, v1, rate])

    samples = [sample(ends[0], w)]
    for i in range(steps):
        s = ends[0] + i * h
        middle = np.clip(w + 0.5 * h * slope(s, w)[0], low, high)
        drift, slowness, rate = slope(s + 0.5 * h, middle)
        w = np.clip(w + h * drift, low, high)
        time += abs(h) * slowness
        count += abs(h) * frequency * rate * slowness
        if (i + 1) % STEPS == 0:
            samples.append(sample(ends[0] + (i + 1) * h, w))
    screening = None
    if passage_probability is not None:
        passing = 1.0 - (1.0 - passage_probability) ** count
        screening = Screening(float(passage_probability), float(count.mean()), float(passing.mean()))
    order = np.arange(len(along)) if forward else np.arange(len(along))[::-1]
    return SurfaceTransport(area, splits, time, screening, order, np.stack(samples, axis=1))


def _bilinear(along: np.ndarray, across: np.ndarray, values: np.ndarray, s: float, w: np.ndarray) -> np.ndarray:
    """``values`` (k, m, c) on the grid, interpolated at (s, each w) (one s, w (n,)), shape (n, c)."""
    i = np.clip(np.searchsorted(along, s) - 1, 0, len(along) - 2)
    u = (s - along[i]) / (along[i + 1] - along[i])
    rows = (1.0 - u) * values[i] + u * values[i + 1]  # (m, c) at s
    if len(across) == 1:
        return np.repeat(rows, len(w), axis=0)
    j = np.clip(np.searchsorted(across, w) - 1, 0, len(across) - 2)
    t = ((w - across[j]) / (across[j + 1] - across[j]))[:, None]
    return (1.0 - t) * rows[j] + t * rows[j + 1]


def deck_transport(machine, points: list) -> SurfaceTransport:
    """:func:`surface_transport` of a spatial machine's deck points
    (:func:`~pneuvib.deck.surface_motion.surface_profile` on a grid of
    :func:`~pneuvib.deck.surface_motion.surface_positions`, w varying fastest), with its
    ``[screen]``'s passage of ``material.particle_size``, if it has one."""
    positions = np.array([point.position for point in points])
    along, across = np.unique(positions[:, 0]), np.unique(positions[:, 1])
    shape = (len(along), len(across))
    velocities = np.array([point.conveying.conveying_velocity for point in points]).reshape(*shape, 2)
    landings = np.array([point.conveying.landings_per_period for point in points]).reshape(shape)
    screen = machine.screen
    probability = None if screen is None else float(screen.passage_probability(machine.material.particle_size))
    return surface_transport(along, across, velocities, landings, machine.drive.frequency, probability)
