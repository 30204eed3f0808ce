"""A particle on a vibrating deck: the event-driven point-mass model of vibratory conveying.

Deck frame (the deck point's frame, its own rotation left out): t along the
deck, positive toward its +x end; n normal to it, away from the deck. The deck
slopes by α in the world (its +x end up for α > 0), so gravity has
g_t = −g sin α and g_n = −g cos α. The deck point moves harmonically,
u_t = A_t cos(ωt + φ_t) and u_n = A_n cos(ωt + φ_n) (the first harmonics of
the machine's steady state). Per unit mass, relative to the deck:

* **contact**: the normal force is N = ü_n − g_n (it must stay ≥ 0);
  **stick** holds while |ü_t − g_t| ≤ μ N; in **slide** the relative velocity
  w obeys w' = g_t − σ μ N − ü_t with σ = sign w;
* **flight**: the gap h and w obey h'' = g_n − ü_n and w' = g_t − ü_t;
* **impact** at landing (h = 0, h' < 0): h' → −e h' (Newton), and w changes
  by at most μ (1 + e) |h'| (a Coulomb impulse), sticking if that suffices.
  A rebound slower than ``BOUNCE_THRESHOLD`` × A_n ω is taken as a landing
  that stays (so that bouncing ends after finitely many events). A landing
  counts (``landings_per_period``, the screen's trials) as the first of its
  bounce sequence, or where the rebound before it flew at least
  ``HOP_FLIGHT`` of a period: a hop of its own, as where every landing
  rebounds into the next hop (a small e on a deck thrown above Γ = 1).

Every piece is integrated in closed form (the deck motion is harmonic): w and
h are explicit in time, and the events are located exactly, take-off
(N = 0, falling) and slip start (|ü_t − g_t| = μ N, rising) as the roots of
harmonic functions, slip stop (w = 0) and landing (h = 0) by Brent's method on
the explicit expressions. The particle starts at rest on the deck at t = 0
and is followed until its state repeats at the period boundaries (period 1
to ``LONGEST_CYCLE`` periods), or, if it does not (chaos), its figures are
averaged over the second half of ``max_periods`` periods (1000 by default; a
chaotic motion's mean velocity still scatters by a few per cent between such
windows, and the result says it was averaged: ``cycle`` is None).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
from scipy.optimize import brentq

from pneuvib.exceptions import InputError

GRAVITY = 9.81  # [m/s²], as the dynamics' (Pinocchio's default)
BOUNCE_THRESHOLD = 1e-3  # a rebound slower than this × A_n ω stays on the deck
HOP_FLIGHT = 0.25  # a rebound that flies this share of a period is a hop of its own: its landing counts
LONGEST_CYCLE = 4  # periods: a motion repeating after more is averaged as chaotic
TRANSIENT = 2  # periods always let pass before the state may count as repeating
MATCH = 1e-9  # relative agreement of two period-boundary states that counts as a repeat
_SAMPLES_PER_PERIOD = 64  # the bracketing grid of the explicit roots
_EARLY = np.geomspace(1.0 / 8192.0, 1.0 / 64.0, 8)  # its first, geometric steps [periods]
_GRID = np.arange(1, _SAMPLES_PER_PERIOD + 1) / _SAMPLES_PER_PERIOD  # one period's grid [periods]
_FIRST_GRID = np.concatenate((_EARLY[1:], _GRID))  # the first period's, after _EARLY[0] [periods]
_ON_REGIME = "regime boundary states"  # the junctions' entry of the regimes' states at period boundaries
_CHAOTIC = "chaotic regime"  # the junctions' entry of an averaged (chaotic) regime
SETTLE_PERIODS = 64  # a placement not periodic after this many periods joins the chaotic regime already averaged


@dataclass(frozen=True)
class DeckHarmonics:
    """A deck point's periodic motion in the deck frame, SI units.

    Attributes:
        tangential_amplitude: A_t in u_t = A_t cos(ωt + φ_t) [m].
        tangential_phase: φ_t [rad].
        normal_amplitude: A_n in u_n = A_n cos(ωt + φ_n) [m].
        normal_phase: φ_n [rad].
        angular_frequency: ω [rad/s].
        inclination: The deck's slope in the world, +x end up [rad].
    """

    tangential_amplitude: float
    tangential_phase: float
    normal_amplitude: float
    normal_phase: float
    angular_frequency: float
    inclination: float = 0.0

    @property
    def throw_number(self) -> float:
        """Γ = A_n ω² / (g cos α): above 1 the material leaves the deck once a period."""
        return self.normal_amplitude * self.angular_frequency**2 / (GRAVITY * math.cos(self.inclination))

    @property
    def period(self) -> float:
        """2π/ω [s]."""
        return 2.0 * math.pi / self.angular_frequency

    @property
    def speed(self) -> float:
        """The deck point's larger velocity amplitude, max(A_t, A_n) ω [m/s]."""
        return max(self.tangential_amplitude, self.normal_amplitude) * self.angular_frequency


@dataclass(frozen=True)
class ConveyingResult:
    """What a particle does on one deck point in its periodic (or averaged) regime.

    Attributes:
        conveying_velocity: Mean velocity along the deck, positive toward +x [m/s].
        flight_fraction: Share of the time in flight [-].
        takeoff_phase: ωt mod 2π at the first take-off of the regime [rad], or None.
        landing_phase: ωt mod 2π at the first landing of the regime [rad], or None.
        regime: "rest" (sticks), "slide" (slips, never flies), "hop" (one flight a period, period 1)
            or "multi-period" (flights outlast a period, or the motion repeats only after k > 1
            periods, or never: chaos).
        cycle: The motion repeats every ``cycle`` periods; None when it does not (averaged).
        periods: Periods over which the figures are taken.
        landings_per_period: Landings (the first of each bounce sequence) per period.
        window: (start, end) of the time over which the figures are taken [s].
    """

    conveying_velocity: float
    flight_fraction: float
    takeoff_phase: Optional[float]
    landing_phase: Optional[float]
    regime: str
    cycle: Optional[int]
    periods: int
    landings_per_period: float
    window: tuple = (0.0, 0.0)

    @property
    def averaged(self) -> bool:
        """True when the motion did not repeat (chaotic) and was averaged."""
        return self.cycle is None


@dataclass(frozen=True)
class Phase:
    """One phase of a particle's motion, as :meth:`ParticleModel.convey` records it.

    Attributes:
        mode: "stick", "slide" or "flight".
        sigma: In a slide, the sign of the relative velocity (±1); else 0.
        start: When it begins [s].
        velocity: The tangential relative velocity w at the start [m/s].
        normal_velocity: In a flight, the normal relative velocity h' at the start [m/s]; else 0.
        entry: The event that began it: "start" (t = 0), "takeoff", "slip", "stop", "landing", or
            "continue" (a slide followed on into a further period: no event).
        stuck: After a landing, the Coulomb impulse brought w to 0.
        rebound: After a landing, the particle bounced (h' = e |h'⁻|, not below the bounce threshold).
    """

    mode: str
    sigma: float
    start: float
    velocity: float
    normal_velocity: float
    entry: str
    stuck: bool = False
    rebound: bool = False


class DeckKinematics:
    """The harmonic deck motion and its derivatives, scalar and vectorised.

    ``functions`` provides cos and sin: numpy's for numbers and arrays, or CasADi's, so that
    the same closed forms build the symbolic cycle of :mod:`conveying_sensitivity`.
    """

    def __init__(self, h: DeckHarmonics, functions=np):
        self.cos, self.sin = functions.cos, functions.sin
        self.w = h.angular_frequency
        self.at, self.pt, self.an, self.pn = h.tangential_amplitude, h.tangential_phase, h.normal_amplitude, h.normal_phase
        self.gt, self.gn = -GRAVITY * self.sin(h.inclination), -GRAVITY * self.cos(h.inclination)

    def u(self, t, amplitude, phase, order):
        theta = self.w * t + phase
        if order == 0:
            return amplitude * self.cos(theta)
        if order == 1:
            return -amplitude * self.w * self.sin(theta)
        return -amplitude * self.w**2 * self.cos(theta)

    def ut(self, t, order=0):
        return self.u(t, self.at, self.pt, order)

    def un(self, t, order=0):
        return self.u(t, self.an, self.pn, order)

    def normal_force(self, t):
        """N per unit mass in contact [m/s²]."""
        return self.un(t, 2) - self.gn

    def friction_needed(self, t):
        """The tangential force per unit mass that keeps the particle stuck [m/s²]."""
        return self.ut(t, 2) - self.gt

    def harmonic(self, ct: float, cn: float, constant: float):
        """(P, Q, C) of ct ü_t + cn ü_n + constant = P cos ωt + Q sin ωt + C."""
        p = -(self.w**2) * (ct * self.at * math.cos(self.pt) + cn * self.an * math.cos(self.pn))
        q = self.w**2 * (ct * self.at * math.sin(self.pt) + cn * self.an * math.sin(self.pn))
        return p, q, constant

    def next_rising_root(self, coefficients, t0: float) -> float:
        """The first t > t0 where P cos ωt + Q sin ωt + C crosses 0 upwards (inf if never)."""
        return next_rising_root(coefficients, self.w, t0)


def next_rising_root(coefficients, angular_frequency: float, t0: float) -> float:
    """The first t > t0 where P cos ωt + Q sin ωt + C, ``coefficients`` = (P, Q, C), crosses 0
    upwards at ω = ``angular_frequency`` [rad/s] (inf if never)."""
    p, q, c = coefficients
    r = math.hypot(p, q)
    if r == 0.0 or abs(c) >= r:
        return math.inf
    delta = math.atan2(q, p)
    angle = delta - math.acos(-c / r)  # R cos(ωt − δ) + C = 0 with −R sin(ωt − δ) > 0
    period = 2.0 * math.pi / angular_frequency
    t = angle / angular_frequency
    t += math.ceil((t0 - t) / period) * period
    if t <= t0:  # a root at t0 itself is the event that began this phase
        t += period
    return t


def checked_material(friction: float, restitution: float, max_periods: int) -> tuple[float, float, int]:
    """(μ, e, periods) of a particle model, checked.

    Raises:
        InputError: μ, e or the periods out of range, naming the machine-file key.
    """
    if not (friction > 0 and math.isfinite(friction)):
        raise InputError("material.friction", friction, "a finite number > 0")
    if not 0.0 <= restitution < 1.0:
        raise InputError("material.restitution", restitution, "a number in [0, 1)")
    if not (isinstance(max_periods, int) and max_periods > TRANSIENT + 2 * LONGEST_CYCLE):
        raise InputError("max_periods", max_periods, f"an integer > {TRANSIENT + 2 * LONGEST_CYCLE}")
    return friction, restitution, max_periods


class ParticleModel:
    """The event-driven point-mass model of a particle on a deck point.

    Args:
        friction: Coulomb μ > 0 (stick and slide).
        restitution: Newton's e in [0, 1).
        max_periods: Periods followed at most (a chaotic motion is averaged over them).

    Raises:
        InputError: μ, e or the periods out of range.
    """

    same_velocity = 1e-6  # placements' velocities within this × the deck's speed are one motion (closed form: to round-off)

    def __init__(self, friction: float, restitution: float = 0.0, *, max_periods: int = 1000):
        self.mu, self.e, self.max_periods = checked_material(friction, restitution, max_periods)

    # -- the closed-form pieces ----------------------------------------------------------------

    def slide(self, d: DeckKinematics, t0: float, w0: float, sigma: float, t):
        """(w, ξ − ξ0) at t in a slide from t0 with w0 in direction σ (numbers, arrays, or CasADi
        expressions on a symbolic deck)."""
        tau = t - t0
        mu = sigma * self.mu
        w = w0 + d.gt * tau - mu * ((d.un(t, 1) - d.un(t0, 1)) - d.gn * tau) - (d.ut(t, 1) - d.ut(t0, 1))
        xi = (
            w0 * tau
            + 0.5 * d.gt * tau**2
            - mu * ((d.un(t) - d.un(t0) - d.un(t0, 1) * tau) - 0.5 * d.gn * tau**2)
            - (d.ut(t) - d.ut(t0) - d.ut(t0, 1) * tau)
        )
        return w, xi

    def _slide_rate(self, d: DeckKinematics, t0: float, w0: float, sigma: float):
        """σ w(t) in a slide from t0, as a function of t (floats or arrays): it falls through 0 at slip stop."""
        c = sigma * (w0 + d.un(t0, 1) * sigma * self.mu + d.ut(t0, 1))
        rate = sigma * (d.gt + sigma * self.mu * d.gn)
        mu_sigma, w, an, at, pn, pt = sigma * self.mu, d.w, d.an, d.at, d.pn, d.pt

        def value(t):
            sin = np.sin if isinstance(t, np.ndarray) else math.sin
            # w = w0 + (g_t + σμ g_n) τ − σμ (u̇_n(t) − u̇_n(t0)) − (u̇_t(t) − u̇_t(t0))
            return c + rate * (t - t0) - sigma * (-mu_sigma * an * w * sin(w * t + pn) - at * w * sin(w * t + pt))

        return value

    @staticmethod
    def _gap(d: DeckKinematics, t0: float, v0: float):
        """The gap h(t) in a flight from the deck at t0 with normal relative velocity v0 (floats or arrays)."""
        u0, du0, gn, an, w, pn = d.un(t0), d.un(t0, 1), d.gn, d.an, d.w, d.pn

        def value(t):
            cos = np.cos if isinstance(t, np.ndarray) else math.cos
            tau = t - t0
            return v0 * tau + 0.5 * gn * tau * tau - (an * cos(w * t + pn) - u0 - du0 * tau)

        return value

    @staticmethod
    def flight(d: DeckKinematics, t0: float, w0: float, v0: float, t):
        """(w, ξ − ξ0, h, h') at t in a flight from the deck at t0 with relative velocities (w0, v0)
        (numbers, arrays, or CasADi expressions on a symbolic deck)."""
        tau = t - t0
        w = w0 + d.gt * tau - (d.ut(t, 1) - d.ut(t0, 1))
        xi = w0 * tau + 0.5 * d.gt * tau**2 - (d.ut(t) - d.ut(t0) - d.ut(t0, 1) * tau)
        h = v0 * tau + 0.5 * d.gn * tau**2 - (d.un(t) - d.un(t0) - d.un(t0, 1) * tau)
        v = v0 + d.gn * tau - (d.un(t, 1) - d.un(t0, 1))
        return w, xi, h, v

    @staticmethod
    def _first_root(function, scalar, t0: float, period: float, horizon: float):
        """The first t in (t0, t0 + horizon] where ``function`` (vectorised; ``scalar`` the same for
        one float) falls through 0: a bracketing grid, one period at a time, then Brent's method;
        inf if none. The grid starts ``_EARLY[0]`` periods after t0, where a slide or a flight
        that just began has grown clear of round-off (each starts from zero)."""
        low_time = t0 + _EARLY[0] * period
        low_value = scalar(low_time)
        grid, start = _FIRST_GRID, t0
        while low_time < t0 + horizon:
            times = start + grid * period
            values = function(times)
            falls = values <= 0
            falls[1:] &= values[:-1] > 0
            falls[0] &= low_value > 0
            k = int(falls.argmax())
            if falls[k]:
                low = low_time if k == 0 else times[k - 1]
                return brentq(scalar, low, times[k], xtol=1e-15 * period, rtol=1e-15, maxiter=200)
            low_time, low_value, start = times[-1], float(values[-1]), times[-1]
            grid = _GRID
        return math.inf

    # -- the event loop ---------------------------------------------------------------------------

    def _contact_mode(self, d: DeckKinematics, t: float, w: float):
        """('flight' | 'stick' | 'slide', σ) for a particle on the deck at t with relative velocity w."""
        normal = d.normal_force(t)
        if normal < 0.0:
            return "flight", 0.0
        if w != 0.0:
            return "slide", math.copysign(1.0, w)
        needed = d.friction_needed(t)
        if abs(needed) <= self.mu * normal:
            return "stick", 0.0
        return "slide", -math.copysign(1.0, needed)

    def convey(
        self,
        harmonics: DeckHarmonics,
        phases: Optional[list] = None,
        sequence: Optional[list] = None,
        *,
        start: float = 0.0,
        junctions: Optional[dict] = None,
    ) -> ConveyingResult:
        """Follow a particle placed at rest on the deck at time ``start`` [s] on ``harmonics`` to its
        periodic regime; its conveying figures there.

        ``phases``, if given, receives each phase as (start [s], end [s], ξ at the start [m],
        state(t) → ((mode, w, h, h'), ξ − ξ_start)), for :meth:`trajectory`; ``sequence``, if
        given, receives each phase's :class:`Phase`, for :mod:`conveying_sensitivity`.
        ``junctions``, a dict shared by several placements on the same harmonics, maps the end of
        each stick (its event and phase ωt mod 2π) to the regime it leads to, and holds the
        regimes' states at period boundaries: the particle's motion after a stick depends on
        nothing but when the stick ends, so a placement that reaches a stick end already followed,
        or a regime's state at a period boundary (to ``MATCH``), stops there with that regime; one
        that has not settled after ``SETTLE_PERIODS`` periods where a chaotic regime was already
        averaged joins that regime.
        """
        passed: list = []
        result = self._follow(harmonics, phases, sequence, start, junctions, passed)
        if junctions is not None:
            for key in passed:
                junctions.setdefault(key, result)
        return result

    def _follow(self, harmonics, phases, sequence, start, junctions, passed) -> ConveyingResult:
        """:meth:`convey`'s event loop; ``passed`` receives the stick ends it passes."""
        d = DeckKinematics(harmonics)
        period = harmonics.period
        scale_x = max(harmonics.normal_amplitude, harmonics.tangential_amplitude) or 1.0
        scale_v = scale_x * d.w
        threshold = max(BOUNCE_THRESHOLD * harmonics.normal_amplitude * d.w, 1e-12)
        takeoff = d.harmonic(0.0, -1.0, d.gn)  # −N rises through 0 at take-off
        slip_up = d.harmonic(1.0, -self.mu, -d.gt + self.mu * d.gn)  # (ü_t − g_t) − μN
        slip_down = d.harmonic(-1.0, -self.mu, d.gt + self.mu * d.gn)  # −(ü_t − g_t) − μN
        if not (math.isfinite(start) and start >= 0.0):
            raise InputError("start", start, "a time >= 0 [s]")
        t, xi, w, v = start, 0.0, 0.0, 0.0
        mode, sigma = self._contact_mode(d, start, 0.0)
        records: list[_Boundary] = []
        events: list[tuple[str, float]] = []
        flight_time, landings, bouncing, lifted = 0.0, 0, False, start
        next_boundary = (math.floor(start / period) + 1) * period
        entry, stuck, rebounded = "start", False, False
        while True:
            if sequence is not None:
                sequence.append(
                    Phase(mode, sigma if mode == "slide" else 0.0, t, w, v if mode == "flight" else 0.0, entry, stuck, rebounded)
                )
            if mode == "stick":
                end, kind = min(
                    (d.next_rising_root(takeoff, t), "takeoff"),
                    (d.next_rising_root(slip_up, t), "slip"),
                    (d.next_rising_root(slip_down, t), "slip"),
                )

                def state(s):
                    return ("stick", 0.0, 0.0, 0.0), 0.0

                if end == math.inf:
                    if phases is not None:
                        phases.append((t, math.inf, xi, state))
                    return ConveyingResult(0.0, 0.0, None, None, "rest", 1, 1, 0.0, (t, t + period))
                if junctions is not None:
                    junction = (kind, round((end % period) / period, 9) % 1.0)
                    if junction in junctions:
                        return junctions[junction]
                    passed.append(junction)
            elif mode == "slide":
                t0, w0, sg = t, w, sigma
                slip_rate = self._slide_rate(d, t0, w0, sg)
                stop = self._first_root(slip_rate, slip_rate, t0, period, period)
                lift = d.next_rising_root(takeoff, t0)
                end, kind = min((lift, "takeoff"), (stop, "stop"), (t0 + period, "continue"))

                def state(s, t0=t0, w0=w0, sg=sg):
                    w_, xi_ = self.slide(d, t0, w0, sg, s)
                    return ("slide", float(w_), 0.0, 0.0), float(xi_)
            else:
                t0, w0, v0 = t, w, v
                gap = self._gap(d, t0, v0)
                end, kind = self._first_root(gap, gap, t0, period, self.max_periods * period), "landing"
                if end == math.inf and v0 == 0.0 and gap(t0 + _EARLY[0] * period) <= 0.0:
                    # placed at rest where N only grazes below 0: the deck catches it before it separates
                    end = t0 + _EARLY[0] * period
                if end == math.inf:
                    raise InputError(
                        "deck motion", f"throw number {harmonics.throw_number:.3g}", f"a throw that lands within {self.max_periods} periods"
                    )

                def state(s, t0=t0, w0=w0, v0=v0):
                    w_, xi_, h_, v_ = self.flight(d, t0, w0, v0, s)
                    return ("flight", float(w_), float(h_), float(v_)), float(xi_)

            if phases is not None:
                phases.append((t, end, xi, state))
            while next_boundary <= end:  # the period boundaries inside this phase
                boundary_state, dxi = state(next_boundary)
                flown = flight_time + (next_boundary - t if mode == "flight" else 0.0)
                records.append(_Boundary(next_boundary, boundary_state, xi + dxi, flown, landings, len(events)))
                found = self._repeats(records, events, scale_v, scale_x, period)
                if found is not None:
                    if junctions is not None:  # the regime's boundary states, for the placements to come
                        known = junctions.setdefault(_ON_REGIME, [])
                        known.extend((record.state, found) for record in records[-1 - found.cycle :])
                    return found
                if junctions is not None:
                    for known_state, regime in junctions.get(_ON_REGIME, ()):
                        if _same(records[-1].state, known_state, scale_v, scale_x):
                            return regime
                    if len(records) >= SETTLE_PERIODS and _CHAOTIC in junctions:
                        return junctions[_CHAOTIC]
                if len(records) >= self.max_periods:
                    first = records[len(records) // 2]
                    averaged = self._figures(first, records[-1], events, period, cycle=None)
                    if junctions is not None:
                        junctions.setdefault(_CHAOTIC, averaged)
                    return averaged
                next_boundary += period
            (_, w_end, _, v_end), dxi = state(end)
            xi += dxi
            if mode == "flight":
                flight_time += end - t
            t = end
            entry, stuck, rebounded = kind, False, False
            if kind == "takeoff":
                mode, w, v, lifted = "flight", w_end, 0.0, t
                events.append(("takeoff", t))
            elif kind in ("slip", "stop"):
                w = 0.0
                mode, sigma = self._contact_mode(d, t, 0.0)
                if kind == "slip" and mode == "stick":  # the friction needed just reached μN: it slips
                    mode, sigma = "slide", -math.copysign(1.0, d.friction_needed(t))
            elif kind == "continue":
                w = w_end
            else:  # landing: Newton's restitution and a Coulomb impulse
                if not bouncing or t - lifted >= HOP_FLIGHT * period:  # a rebound that flew a hop lands anew
                    landings += 1
                    events.append(("landing", t))
                impact = abs(v_end)
                limit = self.mu * (1.0 + self.e) * impact
                stuck = abs(w_end) <= limit
                w = 0.0 if stuck else w_end - math.copysign(limit, w_end)
                rebound = self.e * impact
                rebounded = rebound >= threshold
                if rebounded:
                    mode, v, bouncing, lifted = "flight", rebound, True, t
                else:
                    mode, sigma = self._contact_mode(d, t, w)
                    v, bouncing = 0.0, False
                    if mode == "flight":  # the deck falls away faster than gravity: straight off again
                        events.append(("takeoff", t))
                        lifted = t

    def trajectory(self, harmonics: DeckHarmonics, times) -> tuple[np.ndarray, np.ndarray, ConveyingResult]:
        """The particle's motion relative to its deck point over one period of its regime: (ξ [m], the
        conveyed distance from the window's start, h [m], the gap), at ``times`` [s] modulo the period."""
        phases: list = []
        result = self.convey(harmonics, phases)
        period = harmonics.period
        start = result.window[0]
        starts = np.array([phase[0] for phase in phases])
        first = phases[max(int(np.searchsorted(starts, start, side="right")) - 1, 0)]
        origin = first[2] + first[3](start)[1]
        xi, gap = [], []
        for t in start + np.mod(np.asarray(times, dtype=float), period):
            t0, _, xi0, state = phases[max(int(np.searchsorted(starts, t, side="right")) - 1, 0)]
            (_, _, h, _), dxi = state(t)
            xi.append(xi0 + dxi - origin)
            gap.append(h)
        return np.array(xi), np.array(gap), result

    def _repeats(self, records, events, scale_v, scale_x, period) -> Optional[ConveyingResult]:
        """The regime's figures once the last boundary states repeat with a cycle of k periods."""
        count = len(records) - TRANSIENT
        for k in range(1, LONGEST_CYCLE + 1):
            if count < 2 * k + 1:
                break
            if all(_same(records[-1 - i].state, records[-1 - i - k].state, scale_v, scale_x) for i in range(k + 1)):
                return self._figures(records[-1 - k], records[-1], events, period, cycle=k)
        return None

    @staticmethod
    def _figures(first: "_Boundary", last: "_Boundary", events, period: float, cycle: Optional[int]) -> ConveyingResult:
        periods = round((last.time - first.time) / period)
        duration = last.time - first.time
        window = events[first.events : last.events]
        takeoffs = [t for kind, t in window if kind == "takeoff"]
        landed = [t for kind, t in window if kind == "landing"]
        flights, landings = last.flight - first.flight, last.landings - first.landings
        longest, lifted = 0.0, None  # the longest flight that lands in the window, or goes on past it
        for kind, t in events[: last.events]:
            if kind == "takeoff" and lifted is None:
                lifted = t
            elif kind == "landing" and lifted is not None:
                if t > first.time:
                    longest = max(longest, t - lifted)
                lifted = None
        if lifted is not None:
            longest = max(longest, last.time - lifted)
        if flights == 0.0:
            moved = any(state[0] == "slide" for state in (first.state, last.state)) or abs(last.xi - first.xi) > 0.0
            regime = "slide" if moved else "rest"
        elif cycle == 1 and longest < period and landings == periods:
            regime = "hop"
        else:
            regime = "multi-period"
        phase = lambda t: (2.0 * math.pi * t / period) % (2.0 * math.pi)  # noqa: E731  ωt mod 2π
        return ConveyingResult(
            conveying_velocity=(last.xi - first.xi) / duration,
            flight_fraction=flights / duration,
            takeoff_phase=phase(takeoffs[0]) if takeoffs else None,
            landing_phase=phase(landed[0]) if landed else None,
            regime=regime,
            cycle=cycle,
            periods=periods,
            landings_per_period=landings / periods,
            window=(first.time, last.time),
        )


@dataclass(frozen=True)
class _Boundary:
    """The particle at a period boundary: time, (mode, w, h, h'), ξ, flight time and landings so far,
    and how many events came before."""

    time: float
    state: tuple
    xi: float
    flight: float
    landings: int
    events: int


def _same(a: tuple, b: tuple, scale_v: float, scale_x: float) -> bool:
    """Two boundary states agree to ``MATCH``."""
    return (
        a[0] == b[0] and abs(a[1] - b[1]) <= MATCH * scale_v and abs(a[2] - b[2]) <= MATCH * scale_x and abs(a[3] - b[3]) <= MATCH * scale_v
    )
