"""Exact derivatives of the conveying velocity with respect to a deck point's harmonics.

In its periodic regime a particle repeats a fixed sequence of phases (stick,
slide, flight) every k periods. For that sequence, the event times are
implicit functions of the deck's harmonics h = (A_t, φ_t, A_n, φ_n, ω, α):
the cycle is the solution z of a square system G(z, h) = 0, and the
conveying velocity is an explicit V(z, h). Here

* z holds the cycle's event times τ_0 … τ_{m−1} (the cycle starts at the first
  event of the regime's window and closes at τ_m = τ_0 + kT), and the parts of
  the state just after τ_0 that the event does not reset (w after a take-off
  from a slide or a slipping landing, h' after a rebound);
* G holds each phase's end condition at the next event — take-off N = 0,
  slip start |ü_t − g_t| − μN = 0, slip stop w = 0, landing h = 0 — and the
  closure: the state after τ_m equals the state after τ_0;
* V = Σ Δξ / (kT), the phases' closed-form displacements.

The closed forms are the particle model's own (:mod:`particle_model`), built
symbolically in CasADi (SX), so dV/dh = ∂V/∂h − ∂V/∂z (∂G/∂z)⁻¹ ∂G/∂h is exact
(the implicit function theorem). It holds while the sequence does not change:
at a regime's edge (a new event appears, a bounce drops below the threshold)
the velocity is continuous but its derivative jumps. A motion that never
repeats (chaos, ``ConveyingResult.cycle`` None) has no derivative: it is
averaged, and ``gradient`` is None. A particle at rest has v = 0 and dv/dh = 0.

Material placed at many phases (:mod:`placement_ensemble`) conveys at the share-weighted mean of
the motions it reaches; its gradient is each motion's gradient (from its first placement) weighted
by its share, the shares held fixed (they change only where a motion appears or vanishes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Union

import casadi
import numpy as np

from pneuvib.deck.particle_model import GRAVITY, ConveyingResult, DeckHarmonics, DeckKinematics, ParticleModel, Phase
from pneuvib.deck.placement_ensemble import DEFAULT_PLACEMENTS, PlacementEnsemble, checked_placements, placement_ensemble
from pneuvib.dynamics.jacobian_callback import JacobianCallback

REMEMBERED = 256  # gradients kept, by their harmonics
HARMONIC_NAMES = ("tangential_amplitude", "tangential_phase", "normal_amplitude", "normal_phase", "angular_frequency", "inclination")


@dataclass(frozen=True)
class ConveyingGradient:
    """The conveying velocity of one deck point and its derivatives.

    Attributes:
        result: The event-driven model's figures: one placement's, or the ensemble's.
        gradient: ∂v/∂h in ``HARMONIC_NAMES`` order ([m/s per m], [m/s per rad], …, [m/s per rad/s],
            [m/s per rad]), shape (6,); None when the motion was averaged (no cycle).
        events: The cycle's events in order (a phase's entry), empty at rest.
        residual: max |G| at the model's events, scaled to O(1): how exactly they close the cycle.
    """

    result: Union[ConveyingResult, PlacementEnsemble]
    gradient: Optional[np.ndarray]
    events: tuple[str, ...]
    residual: float


class ConveyingSensitivity:
    """The conveying velocity with its exact gradient, one CasADi Function per event sequence.

    Args:
        model: The particle model (its μ and e are fixed in each Function).
        placements: Placement phases of the ensemble (1: the particle placed at t = 0 alone).

    Raises:
        InputError: ``placements`` below 1.
    """

    def __init__(self, model: ParticleModel, placements: int = DEFAULT_PLACEMENTS):
        self.model = model
        self.placements = checked_placements(placements)
        self._functions: dict = {}
        self._remembered: dict = {}

    def gradient(self, harmonics: DeckHarmonics) -> ConveyingGradient:
        """The ensemble's v and ∂v/∂h at ``harmonics``: each motion's, weighted by its share (the
        last ``REMEMBERED`` asked are kept: a design problem asks for the same points twice)."""
        if harmonics in self._remembered:
            return self._remembered[harmonics]
        found = self._ensemble_gradient(harmonics)
        if len(self._remembered) >= REMEMBERED:
            self._remembered.pop(next(iter(self._remembered)))
        self._remembered[harmonics] = found
        return found

    def _ensemble_gradient(self, harmonics: DeckHarmonics) -> ConveyingGradient:
        ensemble = placement_ensemble(self.model, harmonics, self.placements)
        parts = [self.placement_gradient(harmonics, ensemble.placement_start(a)) for a in ensemble.attractors]
        missing = any(part.gradient is None for part in parts)
        gradient = None if missing else sum(a.share * part.gradient for a, part in zip(ensemble.attractors, parts))
        return ConveyingGradient(ensemble, gradient, parts[0].events, max(part.residual for part in parts))

    def placement_gradient(self, harmonics: DeckHarmonics, start: float = 0.0) -> ConveyingGradient:
        """v and ∂v/∂h at ``harmonics`` of the particle placed at rest at time ``start`` [s]."""
        sequence: list[Phase] = []
        result = self.model.convey(harmonics, sequence=sequence, start=start)
        if result.regime == "rest":
            return ConveyingGradient(result, np.zeros(len(HARMONIC_NAMES)), (), 0.0)
        if result.cycle is None:
            return ConveyingGradient(result, None, (), math.nan)
        period = harmonics.period
        start, end = result.window
        cycle = [p for p in sequence if p.start < end and p.entry != "continue"]  # a continued slide is one phase
        phases = [p for p in cycle if p.start >= start]
        if phases:
            shift = math.floor(phases[0].start / period) * period  # the motion is T-periodic: times from there
            times = [p.start - shift for p in phases]
            state = (phases[0].velocity, phases[0].normal_velocity)
            free = _free_state(phases[0], phases[-1])
        else:  # one slide through the whole window: the cycle starts at the window, with the w it has there
            running = cycle[-1]
            w, _ = self.model.slide(DeckKinematics(harmonics), running.start, running.velocity, running.sigma, start)
            phases, times, state, free = [running], [], (float(w), 0.0), (True, False)
        key = (
            tuple((p.mode, p.sigma, p.entry, p.stuck, p.rebound, math.copysign(1.0, p.velocity)) for p in phases),
            bool(times),
            free,
            result.cycle,
        )
        if key not in self._functions:
            self._functions[key] = self._build(phases, result.cycle, bool(times), free)
        z = np.r_[times, [value for value, unknown in zip(state, free) if unknown]]
        h = np.array([getattr(harmonics, name) for name in HARMONIC_NAMES], dtype=float)
        g, _, g_z, g_h, v_z, v_h = (np.array(value) for value in self._functions[key](z, h))
        gradient = (v_h - v_z @ np.linalg.solve(g_z, g_h)).ravel()
        events = tuple(p.entry for p in phases) if times else ()
        return ConveyingGradient(result, gradient, events, float(np.max(np.abs(g))))

    def _build(self, phases: list[Phase], cycle: int, from_event: bool, free: tuple[bool, bool]) -> casadi.Function:
        """The Function (z, h) → (G, V, ∂G/∂z, ∂G/∂h, ∂V/∂z, ∂V/∂h) of one event sequence over
        ``cycle`` periods; ``free`` says which of (w, h') after the first event are unknowns."""
        h = casadi.SX.sym("h", len(HARMONIC_NAMES))
        d = DeckKinematics(DeckHarmonics(*(h[i] for i in range(len(HARMONIC_NAMES)))), casadi)
        span = cycle * 2.0 * math.pi / d.w
        m = len(phases)
        n_times = m if from_event else 0
        z = casadi.SX.sym("z", n_times + sum(free))
        unknowns = iter(z[n_times + i] for i in range(sum(free)))
        start = [next(unknowns) if unknown else casadi.SX(0.0) for unknown in free]
        times = [z[j] for j in range(n_times)] if from_event else [casadi.SX(0.0)]
        w, v = start
        conditions, displacement = [], casadi.SX(0.0)
        for j, phase in enumerate(phases):
            t0, t1 = times[j], times[j + 1] if j + 1 < len(times) else times[0] + span
            following = phases[(j + 1) % m]
            gap = None
            if phase.mode == "stick":
                w_end, dxi, v_end = casadi.SX(0.0), casadi.SX(0.0), casadi.SX(0.0)
            elif phase.mode == "slide":
                (w_end, dxi), v_end = self.model.slide(d, t0, w, phase.sigma, t1), casadi.SX(0.0)
            else:
                w_end, dxi, gap, v_end = self.model.flight(d, t0, w, v, t1)
            displacement += dxi
            if from_event:
                conditions.append(self._end_condition(d, phase, following, t1, w_end, gap))
                w, v = self._transition(phase, following, w_end, v_end)
            else:
                w, v = w_end, casadi.SX(0.0)
        for after, before, unknown in zip((w, v), start, free):
            if unknown:
                conditions.append((after - before) / (d.an * d.w))
        g = casadi.vertcat(*conditions)
        velocity = displacement / span
        return casadi.Function(
            "conveying_cycle",
            [z, h],
            [g, velocity, casadi.jacobian(g, z), casadi.jacobian(g, h), casadi.jacobian(velocity, z), casadi.jacobian(velocity, h)],
            ["z", "h"],
            ["G", "V", "G_z", "G_h", "V_z", "V_h"],
        )

    def _end_condition(self, d: DeckKinematics, phase: Phase, following: Phase, t, w_end, gap):
        """The condition, scaled to O(1), that ends ``phase`` at t where ``following`` begins."""
        if following.entry == "takeoff":  # N = 0
            return d.normal_force(t) / GRAVITY
        if following.entry == "slip":  # |ü_t − g_t| = μN, the slide going against the friction needed
            return (-following.sigma * d.friction_needed(t) - self.model.mu * d.normal_force(t)) / GRAVITY
        if following.entry == "stop":  # w = 0
            return w_end / (d.an * d.w)
        if following.entry == "landing":  # h = 0
            return gap / d.an
        raise AssertionError(f"{phase.mode} ended by {following.entry!r}: not an event")

    def _transition(self, phase: Phase, following: Phase, w_end, v_end):
        """(w, h') just after the event that begins ``following``, from their values just before."""
        if following.entry == "takeoff":
            return w_end, casadi.SX(0.0)
        if following.entry in ("slip", "stop"):
            return casadi.SX(0.0), casadi.SX(0.0)
        impact = -v_end  # landing: h' < 0 before it
        limit = self.model.mu * (1.0 + self.model.e) * impact
        w = casadi.SX(0.0) if following.stuck else w_end - math.copysign(1.0, following.velocity) * limit
        return w, (self.model.e * impact if following.rebound else casadi.SX(0.0))


def _free_state(first: Phase, last: Phase) -> tuple[bool, bool]:
    """Which of (w, h') just after the cycle's first event depend on the state before it."""
    if first.entry == "takeoff":
        return last.mode == "slide", False
    if first.entry == "landing":
        return not first.stuck, first.rebound
    return False, False  # slip or stop: w = 0, on the deck


class ConveyingVelocities(JacobianCallback):
    """CasADi Function 'conveying_velocities': N deck points' harmonics h (6 N, in ``HARMONIC_NAMES``
    order per point) → their conveying velocities v (N) [m/s], with the exact Jacobian (block
    diagonal). An averaged point (a chaotic motion) has no derivative: its row is 0.

    Args:
        sensitivity: The particle model's sensitivities.
        points: N.
    """

    def __init__(self, sensitivity: ConveyingSensitivity, points: int):
        self.sensitivity = sensitivity
        self.points = points
        super().__init__("conveying_velocities", [len(HARMONIC_NAMES) * points], points, self._velocities)

    def _velocities(self, harmonics: np.ndarray):
        size = len(HARMONIC_NAMES)
        velocities, jacobian = np.zeros(self.points), np.zeros((self.points, size * self.points))
        for i in range(self.points):
            found = self.sensitivity.gradient(DeckHarmonics(*harmonics[size * i : size * (i + 1)]))
            velocities[i] = found.result.conveying_velocity
            if found.gradient is not None:
                jacobian[i, size * i : size * (i + 1)] = found.gradient
        return velocities, [jacobian]
