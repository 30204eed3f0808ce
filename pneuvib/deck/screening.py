"""Screening a feed: a size distribution at a feed rate in; the products, the partition curve,
the efficiency and the capacity out.

The model is kinetic along the deck, in the two-regime form of Ferrara, Preti & Schena
(1988, "Modelling of screening operations", Int. J. Miner. Process. 22, 193–222), with the
per-trial passage probability of Gaudin (1939, *Principles of Mineral Dressing*) and the
stratification of fines to the mesh that Soldinger (1999, "Interrelation of stratification and
passage in the screening process", Miner. Eng. 12, 497–516) measured ahead of their passage:

* **Classes.** The feed's sieve analysis (``feed.sizes``, ``feed.passing``) gives a class j
  between each pair of sizes, of mass share ΔP_j and size d_j (the geometric mean of its bounds;
  half the upper bound for the class from 0).
* **Trials.** A particle at the mesh meets it once a landing: from the deck profile (the particle
  model's placement ensemble at each point), n(x) = landings per period × f / |v(x)| trials per
  metre of deck. A slide that never lands makes no trials.
* **Passage per trial** (Gaudin, with the mesh's open area A₀): p_j = A₀ (1 − d_j / w)² for
  d_j < w, else 0; with A₀ = (w / (w + c))² it is Gaudin's ((w − d) / (w + c))².
* **The bed.** The mass per metre of deck is λ(x) = ṁ(x) / |v(x)|, its depth
  h = ṁ / (ρ_bulk · width · |v|), and one layer at the mesh holds λ₁ = ρ_bulk · width · d̄ per
  metre, d̄ the mass-mean size of the passable classes (the fines form that layer).
* **Stratification and crowding.** The passable classes stratify to the mesh ahead of the rest
  (``stratification`` σ = 1, the default: Soldinger's fast stratification) or stay mixed through the
  bed (σ = 0, Ferrara's crowded regime as first stated); the share of each passable class that
  is at the mesh is φ = min(1, λ₁ / (λ_p + (1 − σ)(λ − λ_p))), λ_p the passable mass per metre.
  Where φ = 1 every passable particle meets the mesh (Ferrara's first-order, separated regime);
  where φ < 1 the rate is set by one layer at the mesh (his crowded regime). The bed is reported
  **thin** where h is at most its mass-mean particle size (one layer) and **crowded** elsewhere.
* **Along the deck**, from the end the flow comes from: dṁ_j/dx = ln(1 − p_j) n(x) φ(x) ṁ_j, and
  the undersize product gains what the bed loses. In the thin limit each class passes
  1 − (1 − p_j)^N after N = ∫ n dx trials, Gaudin's per-landing form.

Figures (Wills & Finch, *Wills' Mineral Processing Technology*, 8th ed., 2016, ch. 8):

* the **partition curve**: each class's fraction reporting to the oversize, at d_j;
* **d50**, the size with half to each product (log-linear between classes), and the
  **imperfection** I = (d75 − d25) / (2 d50);
* the **efficiency** E = R_u · R_o, the recovery of the feed finer than the aperture to the
  undersize times the recovery of the feed coarser than it to the oversize;
* the **capacity**, the largest feed rate at which R_u stays at or above a target recovery.

Where the flow does not run one way over the whole deck (a split, a pile-up, material at rest),
the material does not cross it: there are no products and no capacity, and the result says why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Optional

import casadi
import numpy as np

from pneuvib.deck.deck_profile import DeckProfile, one_way
from pneuvib.exceptions import InputError
from pneuvib.machine.parameters import Load

DEFAULT_TARGET_RECOVERY = 0.9
STEPS = 8  # exponential steps between two deck points
RATES = 32  # feed rates tried at once in each pass of the capacity search
RATE_SPAN = (1e-4, 1e4)  # the capacity search's range, × the feed's rate
CROSSING_TOLERANCE = 1e-12  # the capacity's recovery matches its target to this
CROSSING_ITERATIONS = 40


@dataclass(frozen=True)
class SizeClasses:
    """The feed's size classes.

    Attributes:
        lower, upper: Each class's bounds [m], shape (J,).
        sizes: Each class's size d_j [m], shape (J,).
        shares: Each class's mass share ΔP_j [-], shape (J,), summing to 1.
    """

    lower: np.ndarray
    upper: np.ndarray
    sizes: np.ndarray
    shares: np.ndarray

    @classmethod
    def of(cls, feed) -> "SizeClasses":
        """The classes of ``feed``'s sieve analysis."""
        edges, passing = np.asarray(feed.sizes, dtype=float), np.asarray(feed.passing, dtype=float)
        lower, upper = edges[:-1], edges[1:]
        sizes = np.where(lower > 0.0, np.sqrt(np.maximum(lower, 1e-300) * upper), upper / 2.0)
        return cls(lower, upper, sizes, np.diff(passing))

    def finer(self, size: float) -> np.ndarray:
        """Each class's share of its mass finer than ``size`` (linear within the class) [-]."""
        return np.clip((size - self.lower) / (self.upper - self.lower), 0.0, 1.0)


@dataclass(frozen=True)
class BedPoint:
    """The bed at one deck point.

    Attributes:
        position: Deck coordinate s [m].
        depth: Bed depth h [m].
        mass_flow: Mass flow over the deck there [kg/s].
        conveying_velocity: The conveying velocity there [m/s].
        regime: "thin" (the bed no deeper than its mass-mean particle size: one layer, separated)
            or "crowded" (deeper).
    """

    position: float
    depth: float
    mass_flow: float
    conveying_velocity: float
    regime: str


@dataclass(frozen=True)
class ScreenResult:
    """A feed screened on the deck.

    Attributes:
        classes: The feed's size classes.
        feed_rate: The feed rate ṁ [kg/s].
        crosses: The flow runs one way over the whole deck; else there are no products.
        reason: Why there are no products or no capacity ("" where there are).
        feed: Each class's feed rate [kg/s], shape (J,).
        undersize, oversize: Each class's rate in the product through the mesh and over it
            [kg/s], shape (J,); None where the flow does not cross.
        to_oversize: The partition curve, each class's fraction to the oversize [-]; or None.
        d50: The size with half to each product [m]; None where the curve does not cross 0.5.
        imperfection: (d75 − d25) / (2 d50) [-]; or None.
        undersize_recovery: R_u, the feed finer than the aperture recovered to the undersize [-].
        oversize_recovery: R_o, the feed coarser than the aperture recovered to the oversize [-].
        efficiency: R_u · R_o [-]; or None.
        capacity: The largest feed rate with R_u ≥ ``target_recovery`` [kg/s]; 0 where even a
            thin feed falls short (``reason`` says so), the search's end where it holds beyond
            (``reason`` says so); None where the flow does not cross.
        target_recovery: The target of the capacity [-].
        bed: The bed at each deck point, from the feed end; empty where the flow does not cross.
        holdup: The mass on the deck, ∫ ṁ / |v| dx [kg]; or None.
        trials: Trials at the mesh over the deck, ∫ n dx [-]; or None.
        aperture: The mesh's aperture w [m].
    """

    classes: SizeClasses
    feed_rate: float
    crosses: bool
    reason: str
    feed: np.ndarray
    undersize: Optional[np.ndarray]
    oversize: Optional[np.ndarray]
    to_oversize: Optional[np.ndarray]
    d50: Optional[float]
    imperfection: Optional[float]
    undersize_recovery: Optional[float]
    oversize_recovery: Optional[float]
    efficiency: Optional[float]
    capacity: Optional[float]
    target_recovery: float
    bed: tuple[BedPoint, ...]
    holdup: Optional[float]
    trials: Optional[float]
    aperture: float = 0.0

    @property
    def discharge_depth(self) -> Optional[float]:
        """The bed's depth at the discharge end at the feed's rate [m]; None where nothing crosses."""
        return self.bed[-1].depth if self.bed else None


@dataclass(frozen=True)
class DeckPath:
    """The deck as the flow crosses it, from its feed end.

    Attributes:
        distance: Each deck point's distance from the feed end [m], shape (N,).
        speed: Each point's |v| [m/s], shape (N,).
        landings: Each point's landings per period [-], shape (N,).
        velocity: Each point's conveying velocity v [m/s], shape (N,), positive toward +x.
        order: The deck points' indices in the profile (positions from −x to +x), in this order.
        frequency: The drive's frequency f [Hz].
    """

    distance: np.ndarray
    speed: np.ndarray
    landings: np.ndarray
    velocity: np.ndarray
    order: np.ndarray
    frequency: float

    @classmethod
    def of(cls, positions, velocities, landings, frequency: float) -> "DeckPath":
        """The path of deck points at ``positions`` (increasing) [m] conveying at ``velocities``
        (one way) [m/s] with ``landings`` per period, at ``frequency`` [Hz]."""
        s, v, n = (np.asarray(a, dtype=float) for a in (positions, velocities, landings))
        order = np.arange(len(s)) if v[0] > 0.0 else np.arange(len(s))[::-1]  # toward −x: from the +x end
        return cls(np.abs(s[order] - s[order[0]]), np.abs(v[order]), n[order], v[order], order, float(frequency))

    @classmethod
    def of_profile(cls, profile: DeckProfile) -> "DeckPath":
        """The path over a deck profile's points."""
        landings = [c.landings_per_period for c in profile.conveying]
        return cls.of(profile.positions, profile.velocities, landings, profile.points[0].harmonics.angular_frequency / (2.0 * math.pi))

    @property
    def trials(self) -> np.ndarray:
        """Trials per metre n = landings f / |v| at each point [1/m]."""
        return self.landings * self.frequency / self.speed


class ScreeningModel:
    """The kinetic screening model of a machine's deck (see the module's notes).

    Args:
        machine: A machine with a ``[screen]`` and a ``[feed]``.
        stratification: σ in [0, 1]: 1 when the fines stratify to the mesh ahead of the rest, 0
            for a bed mixed through its depth.

    Raises:
        InputError: No ``[screen]`` or no ``[feed]``, or σ out of [0, 1].
    """

    def __init__(self, machine, *, stratification: float = 1.0):
        if machine.feed is None:
            raise InputError("feed", None, "a [feed] section: mass_flow [kg/s], sizes [m], passing [-] (or a feed file)")
        if machine.screen is None:
            raise InputError("screen", None, "a [screen] section: aperture, wire_diameter [m] (or a feed file)")
        if not (isinstance(stratification, (int, float)) and 0.0 <= stratification <= 1.0):
            raise InputError("stratification", stratification, "a number in [0, 1]")
        self.screen, self.feed, self.width = machine.screen, machine.feed, machine.deck_width
        self.frequency = machine.drive.frequency  # [Hz]
        self.stratification = float(stratification)
        self.classes = SizeClasses.of(self.feed)
        self.probability = self.screen.passage_probability(self.classes.sizes)  # p_j per trial
        self.passable = self.probability > 0.0
        self.log_keep = np.log1p(-self.probability)  # ln(1 − p_j) ≤ 0
        passable_share = self.classes.shares[self.passable].sum()
        self.layer_size = (
            float(self.classes.shares[self.passable] @ self.classes.sizes[self.passable] / passable_share) if passable_share > 0 else 0.0
        )

    # -- along the deck ---------------------------------------------------------------------------

    def march_inputs(self) -> list:
        """The model's own inputs of :func:`march_function`: ln(1 − p_j), the shares, the passable
        classes (1, else 0), λ₁ = ρ_bulk width d̄ [kg/m] and 1 − σ."""
        layer = self.feed.bulk_density * self.width * self.layer_size
        return [self.log_keep, self.classes.shares, self.passable.astype(float), layer, 1.0 - self.stratification]

    def _march(self, path: DeckPath, feed_rates: np.ndarray) -> np.ndarray:
        """The classes' flows at every point of ``path`` at each feed rate [kg/s], shape (points, R, J)."""
        march = march_function(len(path.distance), len(self.classes.shares)).map(len(feed_rates))
        flows = np.array(march(feed_rates[None, :], path.distance, path.speed, path.landings, path.frequency, *self.march_inputs()))
        return flows.reshape(len(self.classes.shares), len(feed_rates), len(path.distance)).transpose(2, 1, 0)

    def _recovery(self, oversize: np.ndarray, feed: np.ndarray) -> np.ndarray:
        """R_u of products with oversize rates (R, J) from feed rates (R, J)."""
        finer = self.classes.finer(self.screen.aperture)
        fines = feed @ finer
        return np.where(fines > 0.0, (feed - oversize) @ finer / np.maximum(fines, 1e-300), 1.0)

    def screen_profile(self, profile: DeckProfile, *, target_recovery: float = DEFAULT_TARGET_RECOVERY) -> ScreenResult:
        """The feed screened on the deck of ``profile`` (the deck profile of the machine's steady state).

        Raises:
            InputError: ``target_recovery`` not in (0, 1).
        """
        if not one_way(profile.velocities):
            where = ", ".join(f"{split.kind} at s = {split.position:+.3f} m" for split in profile.splits) or "material at rest"
            return self._no_crossing(where, target_recovery)
        return self.screen_lanes((DeckPath.of_profile(profile),), profile.positions, target_recovery=target_recovery)

    def screen_surface(self, transport, positions, *, target_recovery: float = DEFAULT_TARGET_RECOVERY) -> ScreenResult:
        """The feed screened on a spatial machine's deck, along the streamlines of its
        :class:`~pneuvib.deck.surface_transport.SurfaceTransport` (its lanes, each fed an equal share
        over an equal share of the deck's width), at the grid's along ``positions`` [m], ascending.

        Raises:
            InputError: ``target_recovery`` not in (0, 1).
        """
        if transport.residence_time is None:
            where = ", ".join(f"{split.kind} at s = {split.position:+.3f} m" for split in transport.splits)
            return self._no_crossing(where or "its along-deck velocity changes sign across it, or the material rests", target_recovery)
        positions = np.asarray(positions, dtype=float)
        distance = np.abs(positions[transport.order] - positions[transport.order[0]])
        frequency = self.frequency
        paths = tuple(
            DeckPath(distance, np.abs(lane[:, 1]), lane[:, 2], lane[:, 1], transport.order, frequency) for lane in transport.lanes
        )
        return self.screen_lanes(paths, positions, target_recovery=target_recovery)

    def _no_crossing(self, where: str, target_recovery: float) -> ScreenResult:
        self._check_target(target_recovery)
        reason = f"the flow does not run one way over the deck ({where}): it does not cross the deck"
        rate = self.feed.mass_flow
        return ScreenResult(
            self.classes,
            rate,
            False,
            reason,
            rate * self.classes.shares,
            *([None] * 9),
            target_recovery,
            (),
            None,
            None,
            aperture=self.screen.aperture,
        )

    @staticmethod
    def _check_target(target_recovery: float) -> None:
        if not (isinstance(target_recovery, (int, float)) and 0.0 < target_recovery < 1.0):
            raise InputError("target_recovery", target_recovery, "a fraction in (0, 1)")

    def screen_lanes(self, paths: tuple, positions, *, target_recovery: float = DEFAULT_TARGET_RECOVERY) -> ScreenResult:
        """The feed screened along ``paths``, lanes of the deck that cross it one way, each fed an equal
        share of the feed over an equal share of its width (one lane: a planar deck), the products
        their sum; the deck points' ``positions`` [m] (the paths' ``order`` picks them from the feed end).

        Raises:
            InputError: ``target_recovery`` not in (0, 1).
        """
        self._check_target(target_recovery)
        rate, classes = self.feed.mass_flow, self.classes
        feed = rate * classes.shares
        grid = np.geomspace(RATE_SPAN[0] * rate, RATE_SPAN[1] * rate, RATES)  # the capacity search's first pass, marched along
        # a lane of the deck's width at the whole feed is each lane at its share of both: the lanes' mean is the deck's
        histories = np.array([self._march(path, np.r_[rate, grid]) for path in paths])  # (lanes, points, R, J)
        history = histories.mean(axis=0)
        first_pass = (grid, self._recovery(history[-1, 1:], grid[:, None] * classes.shares[None, :]))
        oversize = history[-1, 0]
        undersize = feed - oversize
        to_oversize = np.where(feed > 0.0, oversize / np.maximum(feed, 1e-300), np.nan)
        coarser = 1.0 - classes.finer(self.screen.aperture)
        recovery = float(self._recovery(oversize[None, :], feed[None, :])[0])
        coarse = feed @ coarser
        oversize_recovery = float(oversize @ coarser / coarse) if coarse > 0.0 else 1.0
        d50 = _size_at(classes.sizes, to_oversize, 0.5)
        d25, d75 = _size_at(classes.sizes, to_oversize, 0.25), _size_at(classes.sizes, to_oversize, 0.75)
        imperfection = None if None in (d25, d50, d75) else (d75 - d25) / (2.0 * d50)
        capacity, reason = self.capacity(paths, target_recovery, first_pass)
        totals = histories[:, :, 0, :].sum(axis=2)  # (lanes, points)
        speeds = np.array([path.speed for path in paths])
        depths = totals / (self.feed.bulk_density * self.width * speeds)
        depth, flow, velocity = depths.mean(axis=0), totals.mean(axis=0), np.array([path.velocity for path in paths]).mean(axis=0)
        flows = history[:, 0, :]
        mean_size = flows @ classes.sizes / np.maximum(flows.sum(axis=1), 1e-300)  # the bed's mass-mean size there [m]
        points = np.asarray(positions, dtype=float)[paths[0].order]
        bed = tuple(
            BedPoint(
                float(points[k]), float(depth[k]), float(flow[k]), float(velocity[k]), "thin" if depth[k] <= mean_size[k] else "crowded"
            )
            for k in range(len(points))
        )
        distance = paths[0].distance
        holdup = float(np.mean([np.trapezoid(totals[k] / speeds[k], distance) for k in range(len(paths))]))
        trials = float(np.mean([np.trapezoid(path.trials, distance) for path in paths]))
        return ScreenResult(
            classes,
            rate,
            True,
            reason,
            feed,
            undersize,
            oversize,
            to_oversize,
            d50,
            imperfection,
            recovery,
            oversize_recovery,
            recovery * oversize_recovery,
            capacity,
            target_recovery,
            bed,
            holdup,
            trials,
            aperture=self.screen.aperture,
        )

    def recovery(self, deck, feed_rates) -> np.ndarray:
        """R_u at each of ``feed_rates`` [kg/s] on ``deck``: a :class:`DeckPath`, lanes of them (a
        tuple, as :meth:`screen_lanes` takes), or a deck profile flowing one way [-]."""
        paths = deck if isinstance(deck, tuple) else (deck if isinstance(deck, DeckPath) else DeckPath.of_profile(deck),)
        rates = np.atleast_1d(np.asarray(feed_rates, dtype=float))
        oversize = np.mean([self._march(path, rates)[-1] for path in paths], axis=0)
        return self._recovery(oversize, rates[:, None] * self.classes.shares[None, :])

    def passage(self, path: DeckPath, feed_rate: float) -> np.ndarray:
        """Each class's fraction through the mesh over ``path`` at ``feed_rate`` [kg/s] [-], shape (J,)."""
        oversize = self._march(path, np.array([float(feed_rate)]))[-1, 0]
        feed = float(feed_rate) * self.classes.shares
        return np.where(feed > 0.0, 1.0 - oversize / np.maximum(feed, 1e-300), 0.0)

    def discharge_depth(self, path: DeckPath, feed_rate: float) -> float:
        """The bed's depth at the discharge end at ``feed_rate`` [kg/s] on ``path`` [m]."""
        oversize = self._march(path, np.array([float(feed_rate)]))[-1, 0]
        return float(oversize.sum() / (self.feed.bulk_density * self.width * path.speed[-1]))

    def capacity(self, path, target: float, first_pass=None) -> tuple[float, str]:
        """(the largest feed rate with R_u ≥ target [kg/s], why there is none) on ``path``, a
        :class:`DeckPath` or lanes of them (:meth:`recovery`): on a geometric grid of
        ``RATES`` rates over ``RATE_SPAN`` × the feed's rate (``first_pass``, (rates, R_u), if
        already marched), then a finer grid in the bracket, and the crossing in it by the Illinois
        method (to ``CROSSING_TOLERANCE`` in R_u)."""
        if first_pass is None:
            grid = np.geomspace(RATE_SPAN[0] * self.feed.mass_flow, RATE_SPAN[1] * self.feed.mass_flow, RATES)
            first_pass = (grid, self.recovery(path, grid))
        rates, found = first_pass
        low = high = None
        for attempt in range(2):
            if attempt:
                rates = np.geomspace(low, high, RATES)
                found = self.recovery(path, rates)
            above = np.flatnonzero(found >= target)
            if not above.size:
                return 0.0, f"even a feed of {rates[0]:.3g} kg/s recovers {found[0]:.3f} of its fines, below the target {target:g}"
            last = above[-1]
            if last == len(rates) - 1:
                return float(
                    rates[-1]
                ), f"the recovery stays above {target:g} up to {rates[-1]:.3g} kg/s, the search's end: the capacity is at least that"
            low, high = rates[last], rates[last + 1]
        # the crossing itself, by the Illinois method in log ṁ within the last bracket
        x_low, x_high, r_low, r_high = math.log(low), math.log(high), found[last] - target, found[last + 1] - target
        x, side = x_low, 0
        for _ in range(CROSSING_ITERATIONS):
            x = x_low + r_low / (r_low - r_high) * (x_high - x_low)
            r = float(self.recovery(path, [math.exp(x)])[0]) - target
            if abs(r) <= CROSSING_TOLERANCE or x_high - x_low <= 1e-15 * abs(x):
                break
            if r > 0.0:
                x_low, r_low = x, r
                if side == -1:
                    r_high *= 0.5
                side = -1
            else:
                x_high, r_high = x, r
                if side == 1:
                    r_low *= 0.5
                side = 1
        return float(math.exp(x)), ""


@lru_cache(maxsize=8)
def march_function(points: int, classes: int) -> casadi.Function:
    """The CasADi Function 'screen_march': the kinetic model along the deck, for numbers and for
    derivatives, shared by every feed of ``classes`` size classes on ``points`` deck points.

    Inputs: the feed rate [kg/s]; each point's distance from the feed end [m], its |v| [m/s] and
    landings per period; f [Hz]; then ln(1 − p_j), the classes' shares, the passable classes
    (1, else 0), the layer at the mesh λ₁ [kg/m] and 1 − σ. Output: the classes' mass flows at each
    point [kg/s], shape (classes, points).

    Between deck points |v| and n = landings f / |v| are linear; each of ``STEPS`` steps is
    exponential in the classes (exact for a thin bed, and stable however fast a class passes), with
    φ = min(1, λ₁ / (λ_p + (1 − σ)(λ − λ_p))) taken at the step's middle from a half step at its
    start's φ (second order where the bed crowds)."""
    rate, frequency, layer, mixed = (casadi.SX.sym(name) for name in ("rate", "frequency", "layer", "mixed"))
    distance, speed, landings = (casadi.SX.sym(name, points) for name in ("distance", "speed", "landings"))
    log_keep, shares, passable = (casadi.SX.sym(name, classes) for name in ("log_keep", "shares", "passable"))

    def share(flows, speed_there):
        per_metre = flows / speed_there  # λ_j [kg/m]
        total, fines = casadi.sum1(per_metre), casadi.dot(per_metre, passable)
        # the ratio capped at 1e9: where the fines are gone its derivative would overflow, and 0 × inf is NaN
        return casadi.fmin(1.0, layer / casadi.fmax(fines + mixed * (total - fines), 1e-9 * layer + 1e-300))

    trials = landings * frequency / speed
    flows = rate * shares
    history = [flows]
    for k in range(points - 1):
        h = (distance[k + 1] - distance[k]) / STEPS
        for i in range(STEPS):
            a, c = i / STEPS, (i + 1) / STEPS
            mean_trials = trials[k] + (trials[k + 1] - trials[k]) * (a + c) / 2.0  # ∫ n over the step / h
            exponent = log_keep * (mean_trials * h)  # ln(1 − p_j) × the trials in the step
            middle = flows * casadi.exp(0.5 * share(flows, speed[k] + (speed[k + 1] - speed[k]) * a) * exponent)
            flows = flows * casadi.exp(share(middle, speed[k] + (speed[k + 1] - speed[k]) * (a + c) / 2.0) * exponent)
        history.append(flows)
    return casadi.Function(
        "screen_march",
        [rate, distance, speed, landings, frequency, log_keep, shares, passable, layer, mixed],
        [casadi.horzcat(*history)],
        ["rate", "distance", "speed", "landings", "frequency", "log_keep", "shares", "passable", "layer", "mixed"],
        ["flows"],
    )


def _size_at(sizes: np.ndarray, to_oversize: np.ndarray, level: float) -> Optional[float]:
    """The size where the partition curve first reaches ``level`` rising, log-linear between classes; None if it does not."""
    for j in range(len(sizes) - 1):
        a, b = to_oversize[j], to_oversize[j + 1]
        if a < level <= b:
            fraction = (level - a) / (b - a)
            return float(math.exp(math.log(sizes[j]) + fraction * (math.log(sizes[j + 1]) - math.log(sizes[j]))))
    return None


def bed_load(machine, profile: DeckProfile, result: ScreenResult) -> Optional[Load]:
    """The bed of ``result`` as a load on the platform: each deck point's mass per metre ṁ/|v|,
    weighted by its share of time on the deck (1 − its flight fraction), at the bed's mid-depth
    above the deck, lumped into a mass, its centre and its moment of inertia about y (platform
    frame). None where the flow does not cross the deck."""
    if not result.crosses:
        return None
    beta, height = machine.deck.inclination, machine.deck_height
    s = profile.positions
    bed = sorted(result.bed, key=lambda point: point.position)  # the bed from the feed end, in the profile's order
    contact = np.array([1.0 - c.flight_fraction for c in profile.conveying])
    per_metre = np.array([b.mass_flow / abs(b.conveying_velocity) for b in bed]) * contact  # [kg/m]
    depth = np.array([b.depth for b in bed])
    lengths = np.diff(np.r_[s[0], (s[1:] + s[:-1]) / 2.0, s[-1]])  # the trapezoidal rule's weights [m]
    x = s * math.cos(beta) - 0.5 * depth * math.sin(beta)
    z = height + s * math.sin(beta) + 0.5 * depth * math.cos(beta)
    return Load.lumped(per_metre * lengths, x, z)


@dataclass(frozen=True)
class LoadedScreening:
    """A feed screened on the machine loaded by its own bed (a fixed point: the bed's load changes the
    deck's motion, which changes the bed).

    Attributes:
        empty: The screened feed on the empty machine, and its deck profile.
        loaded: The screened feed on the loaded machine, and its deck profile.
        machine: The loaded machine (its ``load`` the bed's).
        empty_steady, loaded_steady: The two steady states.
        iterations: Steady states solved on loaded machines until the bed's mass held to
            ``LOAD_TOLERANCE``.
    """

    empty: tuple
    loaded: tuple
    machine: object
    empty_steady: object
    loaded_steady: object
    iterations: int


LOAD_TOLERANCE = 1e-4  # the loaded fixed point stops when the bed's mass changes by less than this share
LOAD_ITERATIONS = 12


def screen_loaded(
    machine, method: str, points: int, placements: int, *, target_recovery: float = DEFAULT_TARGET_RECOVERY, stratification: float = 1.0
) -> LoadedScreening:
    """The feed screened on ``machine`` empty and loaded by its own bed, by the steady state's
    ``method``, on ``points`` deck points with ``placements`` placement phases each.

    Raises:
        InputError: As :class:`ScreeningModel` and the steady state.
        ComputationError: The loaded bed does not settle within ``LOAD_ITERATIONS`` steady states.
    """
    from pneuvib.deck.deck_profile import deck_profile
    from pneuvib.exceptions import ComputationError
    from pneuvib.steady_state.methods import steady_state_of

    def screened(candidate):
        steady = steady_state_of(candidate, method)
        profile = deck_profile(candidate, steady.period, points, placements)
        model = ScreeningModel(candidate, stratification=stratification)
        return steady, profile, model.screen_profile(profile, target_recovery=target_recovery)

    def with_load(values):
        mass, x, z, inertia = values
        return machine.with_overrides(Load(mass, x, z, max(inertia, 0.0)).overrides())

    def vector(load):
        return np.array([load.mass, load.x, load.z, load.inertia])

    empty_steady, empty_profile, empty = screened(machine)
    first = bed_load(machine, empty_profile, empty)
    steady, profile, result, loaded, iterations = empty_steady, empty_profile, empty, machine, 0
    if first is not None:
        # Aitken-relaxed fixed point (Küttler & Wall 2008, the partitioned coupling's usual
        # acceleration): the bed's load overshoots back and forth as the plain iteration goes
        values, relaxation, residual = vector(first), 0.5, None
        scale = np.maximum(np.abs(values), [1e-9, 1e-3, 1e-3, 1e-9])
        while True:
            iterations += 1
            loaded = with_load(values)
            steady, profile, result = screened(loaded)
            following = bed_load(machine, profile, result)
            if following is None:
                break
            change = (vector(following) - values) / scale
            if abs(following.mass - values[0]) <= LOAD_TOLERANCE * values[0]:
                break
            if iterations >= LOAD_ITERATIONS:
                raise ComputationError.numerical(
                    "the loaded machine's screening",
                    f"the bed's mass still moved from {values[0]:.4g} to {following.mass:.4g} kg after {LOAD_ITERATIONS} steady states",
                    "a lower feed rate, or the empty machine's figures",
                )
            if residual is not None:
                step = change - residual
                relaxation = float(np.clip(-relaxation * (residual @ step) / max(step @ step, 1e-300), 0.05, 1.0))
            residual = change
            values = values + relaxation * change * scale
    return LoadedScreening((empty, empty_profile), (result, profile), loaded, empty_steady, steady, iterations)
