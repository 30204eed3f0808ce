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
from typing import Optional

import numpy as np

from pneuvib.deck.deck_profile import DeckProfile
from pneuvib.exceptions import InvalidParameterError
from pneuvib.machine.parameters import Load

DEFAULT_TARGET_RECOVERY = 0.9
STEPS = 8  # exponential steps between two deck points
RATES = 32  # feed rates tried at once in each pass of the capacity search
RATE_SPAN = (1e-4, 1e4)  # the capacity search's range, × the feed's rate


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


class ScreeningModel:
    """The kinetic screening model of a machine's deck (see the module's notes).

    Args:
        machine: A machine with a ``[screen]`` and a ``[feed]``.
        stratification: σ in [0, 1]: 1 when the fines stratify to the mesh ahead of the rest, 0
            for a bed mixed through its depth.

    Raises:
        InvalidParameterError: No ``[screen]`` or no ``[feed]``, or σ out of [0, 1].
    """

    def __init__(self, machine, *, stratification: float = 1.0):
        if machine.feed is None:
            raise InvalidParameterError("feed", None, "a [feed] section: mass_flow [kg/s], sizes [m], passing [-] (or a feed file)")
        if machine.screen is None:
            raise InvalidParameterError("screen", None, "a [screen] section: aperture, wire_diameter [m] (or a feed file)")
        if not (isinstance(stratification, (int, float)) and 0.0 <= stratification <= 1.0):
            raise InvalidParameterError("stratification", stratification, "a number in [0, 1]")
        self.screen, self.feed, self.width = machine.screen, machine.feed, machine.deck_width
        self.stratification = float(stratification)
        self.classes = SizeClasses.of(self.feed)
        ratio = np.clip(1.0 - self.classes.sizes / self.screen.aperture, 0.0, 1.0)
        self.probability = self.screen.open_fraction * ratio**2  # p_j per trial
        self.passable = self.probability > 0.0
        self.log_keep = np.log1p(-self.probability)  # ln(1 − p_j) ≤ 0
        passable_share = self.classes.shares[self.passable].sum()
        self.layer_size = (
            float(self.classes.shares[self.passable] @ self.classes.sizes[self.passable] / passable_share) if passable_share > 0 else 0.0
        )

    # -- along the deck ---------------------------------------------------------------------------

    def _flow(self, profile: DeckProfile):
        """(s from the feed end [m], |v| [m/s], trials per metre n [1/m], v) at the deck points."""
        s, v = profile.positions, profile.velocities
        frequency = profile.points[0].harmonics.angular_frequency / (2.0 * math.pi)
        landings = np.array([c.landings_per_period for c in profile.conveying])
        if v[0] < 0.0:  # toward −x: from the +x end
            s, v, landings = s[::-1], v[::-1], landings[::-1]
        distance = np.abs(s - s[0])
        return distance, np.abs(v), landings * frequency / np.abs(v), v

    def _presented_share(self, flows: np.ndarray, speed) -> np.ndarray:
        """φ, the share of each passable class at the mesh, at mass flows (R, J) and |v| [-], shape (R,)."""
        per_metre = flows / np.reshape(speed, (-1, 1))  # λ_j [kg/m]
        total = per_metre.sum(axis=1)
        passable = per_metre[:, self.passable].sum(axis=1)
        layer = self.feed.bulk_density * self.width * self.layer_size  # λ₁ [kg/m]
        presented = passable + (1.0 - self.stratification) * (total - passable)
        return np.minimum(1.0, layer / np.maximum(presented, 1e-300))

    def _march(self, profile: DeckProfile, feed_rates: np.ndarray):
        """The classes' flows at every deck point, shape (points, R, J), and the path (s, |v|, n, v).

        Between deck points |v| and n are linear; each of ``STEPS`` steps is exponential in the
        classes (exact for a thin bed, and stable however fast a class passes), with φ taken at
        the step's middle from a half step at its start's φ (second order where the bed crowds)."""
        distance, speed, trials, velocity = self._flow(profile)
        flows = feed_rates[:, None] * self.classes.shares[None, :]
        history = [flows]
        for k in range(len(distance) - 1):
            h = (distance[k + 1] - distance[k]) / STEPS
            for i in range(STEPS):
                a, c = i / STEPS, (i + 1) / STEPS
                mean_trials = trials[k] + (trials[k + 1] - trials[k]) * (a + c) / 2.0  # ∫ n over the step / h
                exponent = self.log_keep[None, :] * mean_trials * h  # ln(1 − p_j) × the trials in the step, shape (1, J)
                start_share = self._presented_share(flows, speed[k] + (speed[k + 1] - speed[k]) * a)
                middle = flows * np.exp(0.5 * exponent * start_share[:, None])
                share = self._presented_share(middle, speed[k] + (speed[k + 1] - speed[k]) * (a + c) / 2.0)
                flows = flows * np.exp(exponent * share[:, None])
            history.append(flows)
        return np.array(history), (distance, speed, trials, velocity)

    def _recovery(self, oversize: np.ndarray, feed: np.ndarray) -> np.ndarray:
        """R_u of products with oversize rates (R, J) from feed rates (R, J)."""
        finer = self.classes.finer(self.screen.aperture)
        fines = feed @ finer
        return np.where(fines > 0.0, (feed - oversize) @ finer / np.maximum(fines, 1e-300), 1.0)

    def screen_profile(self, profile: DeckProfile, *, target_recovery: float = DEFAULT_TARGET_RECOVERY) -> ScreenResult:
        """The feed screened on the deck of ``profile`` (the deck profile of the machine's steady state).

        Raises:
            InvalidParameterError: ``target_recovery`` not in (0, 1).
        """
        if not (isinstance(target_recovery, (int, float)) and 0.0 < target_recovery < 1.0):
            raise InvalidParameterError("target_recovery", target_recovery, "a fraction in (0, 1)")
        rate, classes = self.feed.mass_flow, self.classes
        feed = rate * classes.shares
        v = profile.velocities
        if not (np.all(v > 0.0) or np.all(v < 0.0)):
            where = ", ".join(f"{split.kind} at s = {split.position:+.3f} m" for split in profile.splits) or "material at rest"
            reason = f"the flow does not run one way over the deck ({where}): it does not cross the deck"
            return ScreenResult(
                classes, rate, False, reason, feed, None, None, None, None, None, None, None, None, None, target_recovery, (), None, None
            )
        grid = np.geomspace(RATE_SPAN[0] * rate, RATE_SPAN[1] * rate, RATES)  # the capacity search's first pass, marched along
        history, (distance, speed, trials, velocity) = self._march(profile, np.r_[rate, grid])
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
        capacity, reason = self._capacity(profile, target_recovery, first_pass)
        flows = history[:, 0, :]
        totals = flows.sum(axis=1)
        depth = totals / (self.feed.bulk_density * self.width * speed)
        positions = profile.positions if velocity[0] > 0.0 else profile.positions[::-1]
        mean_size = flows @ classes.sizes / np.maximum(totals, 1e-300)  # the bed's mass-mean size there [m]
        bed = tuple(
            BedPoint(
                float(positions[k]),
                float(depth[k]),
                float(totals[k]),
                float(velocity[k]),
                "thin" if depth[k] <= mean_size[k] else "crowded",
            )
            for k in range(len(positions))
        )
        holdup = float(np.trapezoid(totals / speed, distance))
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
            float(np.trapezoid(trials, distance)),
        )

    def recovery(self, profile: DeckProfile, feed_rates) -> np.ndarray:
        """R_u at each of ``feed_rates`` [kg/s] on the deck of ``profile`` (flowing one way) [-]."""
        rates = np.atleast_1d(np.asarray(feed_rates, dtype=float))
        history, _ = self._march(profile, rates)
        return self._recovery(history[-1], rates[:, None] * self.classes.shares[None, :])

    def _capacity(self, profile: DeckProfile, target: float, first_pass) -> tuple[float, str]:
        """(the largest feed rate with R_u ≥ target [kg/s], why there is none): ``first_pass``, the
        recoveries (rates, R_u) on a geometric grid over ``RATE_SPAN`` × the feed's rate, then a finer
        grid in the bracket, log-linear in between."""
        rates, found = first_pass
        low = high = None
        for attempt in range(2):
            if attempt:
                rates = np.geomspace(low, high, RATES)
                found = self.recovery(profile, rates)
            above = np.flatnonzero(found >= target)
            if not above.size:
                return 0.0, f"even a feed of {rates[0]:.3g} kg/s recovers {found[0]:.3f} of its fines, below the target {target:g}"
            last = above[-1]
            if last == len(rates) - 1:
                return float(
                    rates[-1]
                ), f"the recovery stays above {target:g} up to {rates[-1]:.3g} kg/s, the search's end: the capacity is at least that"
            low, high = rates[last], rates[last + 1]
        r_low, r_high = found[last], found[last + 1]
        x = math.log(low) + (r_low - target) / (r_low - r_high) * (math.log(high) - math.log(low))
        return float(math.exp(x)), ""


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
    by_position = {round(b.position, 12): b for b in result.bed}
    s = profile.positions
    bed = [by_position[round(float(position), 12)] for position in s]
    contact = np.array([1.0 - c.flight_fraction for c in profile.conveying])
    per_metre = np.array([b.mass_flow / abs(b.conveying_velocity) for b in bed]) * contact  # [kg/m]
    depth = np.array([b.depth for b in bed])
    x = s * math.cos(beta) - 0.5 * depth * math.sin(beta)
    z = height + s * math.sin(beta) + 0.5 * depth * math.cos(beta)
    mass = float(np.trapezoid(per_metre, s))
    if not mass > 0.0:
        return None
    centre_x, centre_z = float(np.trapezoid(per_metre * x, s) / mass), float(np.trapezoid(per_metre * z, s) / mass)
    inertia = float(np.trapezoid(per_metre * ((x - centre_x) ** 2 + (z - centre_z) ** 2), s))
    return Load(mass=mass, x=centre_x, z=centre_z, inertia=inertia)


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
        InvalidParameterError: As :class:`ScreeningModel` and the steady state.
        NumericalFailureError: The loaded bed does not settle within ``LOAD_ITERATIONS`` steady states.
    """
    from pneuvib.deck.deck_profile import deck_profile
    from pneuvib.exceptions import NumericalFailureError
    from pneuvib.steady_state.methods import steady_ellipse

    def screened(candidate):
        steady = steady_ellipse(candidate, method)
        profile = deck_profile(candidate, steady.period, points, placements)
        model = ScreeningModel(candidate, stratification=stratification)
        return steady, profile, model.screen_profile(profile, target_recovery=target_recovery)

    def with_load(values):
        mass, x, z, inertia = values
        return machine.with_overrides({"load.mass": mass, "load.x": x, "load.z": z, "load.inertia": max(inertia, 0.0)})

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
                raise NumericalFailureError(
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
