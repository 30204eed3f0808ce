"""A particle on a vibrating deck surface: the point-mass model of conveying in two directions.

The planar model (:mod:`pneuvib.deck.particle_model`) conveys along one deck direction; on a
spatial machine's deck the material moves in the deck's plane. Deck frame (a deck point's frame,
its own rotation left out): t = (t₁, t₂) in the deck's plane, t₁ along the deck toward its +x end
and t₂ across it, n normal to it, away from the deck. Gravity in that frame is (g_t, g_n), g_n < 0.
The deck point moves harmonically, u = Re(C e^{iωt}) per axis. Per unit mass, relative to the deck,
with the relative tangential velocity w (2-D) and the gap h:

* **contact**: the normal force is N = ü_n − g_n (≥ 0, else the particle takes off);
  **stick** holds while |ü_t − g_t| ≤ μ N; in **slide**, w' = g_t − ü_t − μ N w/|w| (Coulomb
  friction opposes the slip's direction, which may turn), and a slide that stops (|w| → 0) sticks
  if the friction suffices, or slips on along −(ü_t − g_t);
* **flight**: h'' = g_n − ü_n and w' = g_t − ü_t, in closed form;
* **impact** at landing: h' → −e h' (Newton), and |w| falls by at most μ (1 + e) |h'| (a Coulomb
  impulse against w); a rebound slower than ``BOUNCE_THRESHOLD`` × |C_n| ω stays on the deck.

Stick and flight are explicit in time, their events (take-off, slip start, landing) roots of
explicit functions bracketed on a grid and refined by Brent's method; a slide, whose direction
turns, is integrated by ``SLIDE_STEPS`` Runge–Kutta steps to its take-off (a closed-form root of N)
or the period's end, and stops in the first step whose constant-rate motion passes w = 0, that
step resolved by as many again (2048 steps change the velocity by 1e-7 relative). The
particle starts at rest on the deck at its placement time (t = 0 unless a placement ensemble
(:mod:`~pneuvib.deck.placement_ensemble`) places it at N phases) and is followed until its state repeats at the
period boundaries (1 to ``LONGEST_CYCLE`` periods), or its figures are averaged over the second
half of ``max_periods`` periods. With no motion or gravity across the deck this is the planar model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Optional

import casadi
import numpy as np
from scipy.optimize import brentq

from pneuvib.deck.particle_model import BOUNCE_THRESHOLD, HOP_FLIGHT, LONGEST_CYCLE, MATCH, TRANSIENT, checked_material, next_rising_root

GRID = 64  # bracketing samples per period for the explicit roots
STOP = 1e-8  # a slide stops at |w| below this × |C| ω
SLIDE_STEPS = 512  # Runge–Kutta steps over a slide's horizon (at most a period)
STOP_MISS = 0.25  # a step's constant-rate motion passing within this × |w| of w = 0 holds a stop
JUNCTION_PHASE = 1e-9  # stick ends this close in phase (× the period) are one junction


@lru_cache(maxsize=1)
def _slide_function() -> casadi.Function:
    """(x₀ = (ξ, w, t) [m, m/s, s], p, Δt [s]) → the states after 0 … ``SLIDE_STEPS`` RK4 steps of
    Δt, shape (5, steps + 1), with p = (ω, μ, w_floor, −ω²|C| (3), arg C (3), g (3)): in a slide
    w' = g_t − ü_t − μ max(N, 0) w/|w|, along −(ü_t − g_t) while |w| is below the floor."""
    state, p, step = casadi.SX.sym("x", 5), casadi.SX.sym("p", 12), casadi.SX.sym("dt")

    def rate(x):
        angle = p[0] * x[4]
        f1, f2, normal = (p[3 + k] * casadi.cos(angle + p[6 + k]) - p[9 + k] for k in range(3))
        speed, size = casadi.hypot(x[2], x[3]), casadi.fmax(casadi.hypot(f1, f2), 1e-300)
        moving = speed > p[2]
        d1, d2 = casadi.if_else(moving, x[2] / speed, -f1 / size), casadi.if_else(moving, x[3] / speed, -f2 / size)
        friction = p[1] * casadi.fmax(normal, 0.0)
        return casadi.vertcat(x[2], x[3], -f1 - friction * d1, -f2 - friction * d2, 1.0)

    k1 = rate(state)
    k2 = rate(state + step / 2 * k1)
    k3 = rate(state + step / 2 * k2)
    k4 = rate(state + step * k3)
    one = casadi.Function("slide_step", [state, p, step], [state + step / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    x0, p0, dt = casadi.MX.sym("x", 5), casadi.MX.sym("p", 12), casadi.MX.sym("dt")
    path = one.mapaccum("slide_path", SLIDE_STEPS)(x0, casadi.repmat(p0, 1, SLIDE_STEPS), casadi.repmat(dt, 1, SLIDE_STEPS))
    return casadi.Function("slide", [x0, p0, dt], [casadi.horzcat(x0, path)]).expand()


@dataclass(frozen=True)
class SurfaceHarmonics:
    """A deck point's periodic motion in its deck frame, SI units.

    Attributes:
        coefficients: C per axis (t₁, t₂, n), u = Re(C e^{iωt}) [m], complex, shape (3,).
        angular_frequency: ω [rad/s].
        gravity: Gravity in the deck frame (g_t₁, g_t₂, g_n) [m/s²], shape (3,); g_n < 0.
    """

    coefficients: np.ndarray
    angular_frequency: float
    gravity: np.ndarray

    @property
    def throw_number(self) -> float:
        """Γ = |C_n| ω² / |g_n|: above 1 the material leaves the deck once a period."""
        return float(abs(self.coefficients[2]) * self.angular_frequency**2 / -self.gravity[2])

    @property
    def speed(self) -> float:
        """The deck point's largest velocity amplitude, max |C| ω [m/s]."""
        return float(np.max(np.abs(self.coefficients))) * self.angular_frequency

    def displacement(self, t, order: int = 0) -> np.ndarray:
        """The ``order``-th time derivative of u at times t, shape (..., 3)."""
        factor = (1j * self.angular_frequency) ** order
        return np.real(factor * self.coefficients * np.exp(1j * self.angular_frequency * np.asarray(t, dtype=float))[..., None])


@dataclass(frozen=True)
class SurfaceConveying:
    """What a particle does on one deck point in its periodic (or averaged) regime.

    Attributes:
        velocity: Mean velocity in the deck's plane (t₁, t₂) [m/s], shape (2,).
        flight_fraction: Share of the time in flight [-].
        regime: "rest", "slide", "hop" (one flight a period, period 1) or "multi-period".
        cycle: The motion repeats every ``cycle`` periods; None when averaged (no repeat found).
        periods: Periods over which the figures are taken.
        landings_per_period: Landings per period [-], a screen's trials, counted as the planar model
            counts them: the first of each bounce sequence, or one whose rebound flew at least
            ``HOP_FLIGHT`` of a period.
    """

    velocity: np.ndarray
    flight_fraction: float
    regime: str
    cycle: Optional[int]
    periods: int
    landings_per_period: float

    @property
    def speed(self) -> float:
        """|velocity| [m/s]."""
        return float(np.linalg.norm(self.velocity))

    @property
    def conveying_velocity(self) -> np.ndarray:
        """The velocity (t₁, t₂) [m/s], by the planar result's name (a placement ensemble's mean)."""
        return self.velocity


def _grid(t0: float, end: float, period: float) -> np.ndarray:
    """Times in (t0, end] for bracketing roots: geometric just after t0, then ``GRID`` a period, and end."""
    grid = np.unique(np.r_[t0 + np.geomspace(period / 8192.0, period / GRID, 8), np.arange(t0 + period / GRID, end, period / GRID), end])
    return grid[(grid > t0) & (grid <= end)]


class SurfaceParticleModel:
    """The point-mass model on a deck surface (see the module's notes).

    Args:
        friction: Coulomb μ > 0.
        restitution: Newton's e in [0, 1).
        max_periods: Periods followed at most.

    Raises:
        InputError: μ, e or the periods out of range, naming the machine-file key.
    """

    # placements' velocities within this × the deck's speed are one motion: the slides are integrated and the repeats
    # matched to MATCH × 1e3, and on the hexapod's deck placements of one motion differed by up to 1e-3 × the speed
    same_velocity = 1e-2

    def __init__(self, friction: float, restitution: float = 0.0, *, max_periods: int = 200):
        self.mu, self.e, self.max_periods = checked_material(friction, restitution, max_periods)
        self._record: Optional[list] = None  # (t, position t₁ t₂, gap) samples of the motion, while trajectory() follows it

    def trajectory(self, harmonics: SurfaceHarmonics, times) -> tuple[np.ndarray, np.ndarray, SurfaceConveying]:
        """The particle's motion relative to its deck point over the last period of its regime: (its
        travel in the deck's plane from that period's start (t₁, t₂) [m], shape (k, 2), the gap h [m],
        shape (k,), the regime) at ``times`` [s] modulo the period, between the samples of each piece
        (a stick's ends, a slide's Runge–Kutta steps, a flight's grid) linearly."""
        self._record = []
        try:
            result = self.convey(harmonics)
            samples = np.array(self._record)
        finally:
            self._record = None
        period = 2.0 * math.pi / harmonics.angular_frequency
        order = np.argsort(samples[:, 0], kind="stable")
        samples = samples[order]
        end = samples[-1, 0]
        start = end - period
        at = start + np.mod(np.asarray(times, dtype=float), period)
        origin = np.array([np.interp(start, samples[:, 0], samples[:, k]) for k in (1, 2)])
        travel = np.column_stack([np.interp(at, samples[:, 0], samples[:, k]) - origin[k - 1] for k in (1, 2)])
        return travel, np.interp(at, samples[:, 0], samples[:, 3]), result

    def convey(self, harmonics: SurfaceHarmonics, start: float = 0.0, junctions: Optional[dict] = None) -> SurfaceConveying:
        """The particle's regime on the deck point, placed at rest at t = ``start`` [s] (the periods
        counted from there).

        ``junctions`` (a dict that :func:`~pneuvib.deck.placement_ensemble.placement_ensemble` shares
        between its placements) holds the periodic regimes reached from each stick's end: the motion
        after a stick depends only on its end's phase (the particle at rest on the deck, w = 0), so
        a placement whose stick ends at a phase already followed (to ``JUNCTION_PHASE`` of a period)
        takes that regime. An averaged (chaotic) one is not shared: its window depends on the start."""
        h = harmonics
        period = 2.0 * math.pi / h.angular_frequency
        scale = max(float(np.max(np.abs(h.coefficients))) * h.angular_frequency, 1e-12)  # [m/s]
        t, position, w, gap, v = float(start), np.zeros(2), np.zeros(2), 0.0, 0.0
        mode = self._contact_mode(h, t, w, scale)
        boundaries, flight_time, landing_count, flying, landings = [], [], [], 0.0, 0
        bouncing, lifted = False, t  # in a bounce sequence; the last lift-off [s]
        passed: list = []  # the stick ends this placement passed, to share its regime from
        for index in range(1, self.max_periods + 1):
            end = start + index * period
            while t < end:
                if mode == "stick":
                    if self._record is not None:
                        self._record.append((t, *position, 0.0))
                    t, mode = self._stick(h, t, end, period)
                    v, lifted = 0.0, t
                    if self._record is not None:
                        self._record.append((t, *position, 0.0))
                    if junctions is not None and mode != "stick":
                        key = ("stick end", round(math.fmod(t, period) / period / JUNCTION_PHASE))
                        if key in junctions:
                            return junctions[key]
                        passed.append(key)
                elif mode == "slide":
                    t, position, w, mode = self._slide(h, t, end, position, w, scale)
                    v, lifted = 0.0, t
                else:
                    begun = t
                    t, position, w, gap, v, landed = self._flight(h, t, end, position, w, gap, v, period)
                    flying += t - begun
                    if landed:
                        if not bouncing or t - lifted >= HOP_FLIGHT * period:  # a rebound that flew a hop lands anew
                            landings += 1
                        w, gap = self._impulse(w, v), 0.0
                        rebound = -self.e * v
                        if rebound > BOUNCE_THRESHOLD * abs(h.coefficients[2]) * h.angular_frequency:
                            v, bouncing, lifted = rebound, True, t
                        else:
                            v, mode, bouncing, lifted = 0.0, self._contact_mode(h, t, w, scale), False, t
            boundaries.append((mode, position.copy(), w.copy(), gap, v))
            flight_time.append(flying)
            landing_count.append(landings)
            result = self._repeats(boundaries, flight_time, landing_count, index, period, scale, scale / h.angular_frequency)
            if result is not None:
                if junctions is not None:
                    junctions.update((key, result) for key in passed)
                return result
        half = self.max_periods // 2
        span = self.max_periods - half
        velocity = (boundaries[-1][1] - boundaries[half - 1][1]) / (span * period)
        fraction = (flight_time[-1] - flight_time[half - 1]) / (span * period)
        rate = (landing_count[-1] - landing_count[half - 1]) / span
        return SurfaceConveying(velocity, float(fraction), "multi-period", None, span, float(rate))

    # -- the pieces -------------------------------------------------------------------------------

    @staticmethod
    def _normal_force(h: SurfaceHarmonics, t) -> np.ndarray:
        return h.displacement(t, 2)[..., 2] - h.gravity[2]

    @staticmethod
    def _friction_needed(h: SurfaceHarmonics, t) -> np.ndarray:
        return h.displacement(t, 2)[..., :2] - h.gravity[:2]

    def _contact_mode(self, h: SurfaceHarmonics, t: float, w: np.ndarray, scale: float) -> str:
        """On the deck at t with relative velocity w: stick, slide or (no normal force) flight."""
        if self._normal_force(h, t) < 0.0:
            return "flight"
        if np.linalg.norm(w) > STOP * scale:
            return "slide"
        return "stick" if np.linalg.norm(self._friction_needed(h, t)) <= self.mu * self._normal_force(h, t) else "slide"

    @staticmethod
    def _first_root(function, t0: float, end: float, period: float) -> Optional[float]:
        """The first t in (t0, end] where ``function`` (vectorised over times) turns positive, or None:
        bracketed on a grid (geometric just after t0) and refined by Brent's method."""
        grid = _grid(t0, end, period)
        values = function(grid)
        positive = np.flatnonzero(values > 0.0)
        if not positive.size:
            return None
        k = positive[0]
        if k == 0:
            return float(grid[0])
        return brentq(lambda s: float(function(np.array([s]))[0]), grid[k - 1], grid[k], xtol=1e-15, rtol=1e-13)

    def _stick(self, h: SurfaceHarmonics, t0: float, end: float, period: float) -> tuple[float, str]:
        """Stuck from t0: the next take-off or slip start, or the period's end."""

        def takeoff(t):
            return -self._normal_force(h, t)

        def slip(t):
            return np.linalg.norm(self._friction_needed(h, t), axis=-1) - self.mu * self._normal_force(h, t)

        candidates = [(self._first_root(takeoff, t0, end, period), "flight"), (self._first_root(slip, t0, end, period), "slide")]
        found = [(t, mode) for t, mode in candidates if t is not None]
        if not found:
            return end, "stick"
        return min(found)

    def _slide(self, h: SurfaceHarmonics, t0: float, end: float, position: np.ndarray, w: np.ndarray, scale: float):
        """Slipping from t0 (w may be 0: it then starts along −(ü_t − g_t)): integrated to take-off
        (a closed-form root of N), stop or the period's end. Returns (t, position, w, mode).

        The slide is ``SLIDE_STEPS`` classical Runge–Kutta steps over that horizon in one CasADi
        call; a stop is the first step after which w has turned against itself (or fallen below
        twice the floor), placed within that step at the least |w| of its constant-rate motion."""
        omega, c = h.angular_frequency, h.coefficients
        amplitude = omega**2 * np.abs(c)
        lift = next_rising_root(
            (amplitude[2] * math.cos(np.angle(c[2])), -amplitude[2] * math.sin(np.angle(c[2])), float(h.gravity[2])), omega, t0
        )  # −N = ω²|C_n| cos(ωt + arg C_n) + g_n rises through 0
        horizon = min(end, lift)
        parameters = np.r_[omega, self.mu, STOP * scale, -amplitude, np.angle(c), h.gravity]
        step = (horizon - t0) / SLIDE_STEPS
        path = np.asarray(_slide_function()(np.r_[position, w, t0], parameters, step))  # (5, steps + 1)
        stop = self._first_stop(h, path, step, scale)
        if self._record is not None:
            kept = path[:, : (path.shape[1] if stop is None else stop[0] + 1)]
            self._record.extend(zip(kept[4], kept[0], kept[1], np.zeros(kept.shape[1])))
        if stop is None:
            return horizon, path[:2, -1], path[2:4, -1], "flight" if lift <= end else "slide"
        k, _ = stop
        fine = np.asarray(_slide_function()(path[:, k], parameters, step / SLIDE_STEPS))  # the step that holds it, resolved
        j, tau = self._first_stop(h, fine, step / SLIDE_STEPS, scale) or (SLIDE_STEPS, 0.0)
        rate = self._slide_rates(h, fine[4, j : j + 1], fine[2:4, j : j + 1], scale)[:, 0]
        t = fine[4, j] + tau
        moved = fine[:2, j] + fine[2:4, j] * tau + 0.5 * rate * tau**2
        return t, moved, np.zeros(2), self._contact_mode(h, t, np.zeros(2), scale)

    def _first_stop(self, h: SurfaceHarmonics, path: np.ndarray, step: float, scale: float) -> Optional[tuple[int, float]]:
        """(k, τ): the slide sampled every ``step`` in ``path`` (5, n) stops τ after sample k, where the
        k-th step's constant-rate motion passes w = 0 (within ``STOP_MISS`` of |w|); None if it does not."""
        velocities, floor = path[2:4], 2.0 * STOP * scale
        rates = self._slide_rates(h, path[4], velocities, scale)
        closest = np.clip(-np.sum(velocities * rates, axis=0) / np.maximum(np.sum(rates * rates, axis=0), 1e-300), 0.0, step)
        miss = np.hypot(*(velocities + rates * closest))
        speeds = np.hypot(*velocities)
        stopped = np.flatnonzero(((speeds > floor) & (closest < step) & (miss <= STOP_MISS * speeds + floor))[:-1])
        return None if not stopped.size else (int(stopped[0]), float(closest[stopped[0]]))

    def _slide_rates(self, h: SurfaceHarmonics, t: np.ndarray, w: np.ndarray, scale: float) -> np.ndarray:
        """w' in a slide at times t with relative velocities w (2, n) [m/s²], shape (2, n)."""
        needed = self._friction_needed(h, t).T  # (2, n)
        speed = np.hypot(*w)
        moving = speed > STOP * scale
        direction = np.where(moving, w / np.where(moving, speed, 1.0), -needed / np.maximum(np.hypot(*needed), 1e-300))
        return -needed - self.mu * np.maximum(self._normal_force(h, t), 0.0) * direction

    def _flight(
        self, h: SurfaceHarmonics, t0: float, end: float, position: np.ndarray, w: np.ndarray, gap0: float, v: float, period: float
    ):
        """In flight from t0 at gap gap0 and gap rate v (closed form): to landing or the period's end.
        Returns (t, position, w, gap, gap rate, landed)."""
        u0, u1 = h.displacement(t0), h.displacement(t0, 1)

        def state(t):
            tau = np.asarray(t, dtype=float) - t0
            u, du = h.displacement(t), h.displacement(t, 1)
            g = h.gravity
            slip = w + g[:2] * tau[..., None] - (du[..., :2] - u1[:2])
            moved = position + w * tau[..., None] + 0.5 * g[:2] * tau[..., None] ** 2 - (u[..., :2] - u0[:2] - u1[:2] * tau[..., None])
            gap = gap0 + v * tau + 0.5 * g[2] * tau**2 - (u[..., 2] - u0[2] - u1[2] * tau)
            gap_rate = v + g[2] * tau - (du[..., 2] - u1[2])
            return moved, slip, gap, gap_rate

        grid = _grid(t0, end, period)
        gaps = state(grid)[2]
        lifted = np.flatnonzero(gaps > 1e-12 * abs(h.coefficients[2]))  # the gap's round-off near a take-off is not a landing
        landing = float(grid[0]) if not lifted.size else None
        if lifted.size:
            down = np.flatnonzero(gaps[lifted[0] :] <= 0.0)
            if down.size:
                k = lifted[0] + down[0]
                landing = brentq(lambda t: float(state(np.array([t]))[2][0]), grid[k - 1], grid[k], xtol=1e-15, rtol=1e-13)
        t = end if landing is None else landing
        if self._record is not None:
            flown = np.r_[t0, grid[grid < t], t]
            path, _, heights, _ = state(flown)
            self._record.extend(zip(flown, path[:, 0], path[:, 1], np.maximum(heights, 0.0)))
        moved, slip, gap, gap_rate = state(np.array([t]))
        return t, moved[0], slip[0], 0.0 if landing is not None else float(gap[0]), float(gap_rate[0]), landing is not None

    def _impulse(self, w: np.ndarray, v: float) -> np.ndarray:
        """w after a landing's Coulomb impulse at gap rate v < 0, |Δw| ≤ μ (1 + e) |v|, against w."""
        speed = np.linalg.norm(w)
        reduction = self.mu * (1.0 + self.e) * abs(v)
        return np.zeros(2) if speed <= reduction else w * (1.0 - reduction / speed)

    def _repeats(
        self, boundaries: list, flight_time: list, landing_count: list, index: int, period: float, scale: float, size: float
    ) -> Optional[SurfaceConveying]:
        """The figures once the state at a period boundary repeats 1..LONGEST_CYCLE periods back, to
        ``MATCH`` (× 1e3: the slides are integrated) of the motion's speed ``scale`` [m/s] and size [m]."""
        if index <= TRANSIENT + LONGEST_CYCLE:
            return None
        mode, _, w, gap, v = boundaries[-1]
        for cycle in range(1, LONGEST_CYCLE + 1):
            other_mode, _, other_w, other_gap, other_v = boundaries[-1 - cycle]
            if (
                mode == other_mode
                and np.linalg.norm(w - other_w) <= MATCH * scale * 1e3
                and abs(v - other_v) <= MATCH * scale * 1e3
                and abs(gap - other_gap) <= MATCH * size * 1e3
            ):
                velocity = (boundaries[-1][1] - boundaries[-1 - cycle][1]) / (cycle * period)
                fraction = (flight_time[-1] - flight_time[-1 - cycle]) / (cycle * period)
                moving = np.linalg.norm(velocity) > 1e-12 * scale
                regime = ("hop" if cycle == 1 else "multi-period") if fraction > 0 else ("slide" if moving else "rest")
                rate = (landing_count[-1] - landing_count[-1 - cycle]) / cycle
                return SurfaceConveying(velocity, float(fraction), regime, cycle, cycle, float(rate))
        return None
