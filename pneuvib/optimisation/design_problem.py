"""Gradient-based design of the drive and the supports, as one CasADi NLP over the periodic orbit.

The unknowns are the periodic orbit's collocation samples Y together with
the scaled design variables s (each design parameter = nominal × s); the
collocation residual R(Y, p(s)) = 0 is a constraint, so IPOPT optimises the
steady state directly (simultaneous approach) with the exact Jacobians of
:mod:`pneuvib.dynamics.reduced_machine_dynamics`. Problems:

* ``paper``: maximise the CM's x-amplitude ("Platform_Xposition", objective
  ``xa``) or the major semi-axis (``a``) over F0, Δφ and k within a box
  around nominal (±30 % in the paper's section 7).
* ``target``: least squares between the ellipse (a, b, α1) and a target,
  honouring the stroke limits, the actuators' supply limit on F0 (F0 ≤
  F_max/2, so the force F0 (sin + 1) never exceeds F_max and never goes
  below 0, as F0 ≥ 0) and the stiffness range the supports' pressure range
  allows.
* ``convey``: a conveying velocity along the whole deck, one way and as
  uniform as possible (:mod:`conveying_goal`), with every deck point's throw
  number inside a window and the target problem's limits. The velocities come
  from the event-driven particle model on each point's harmonics, with exact
  derivatives for the fixed event sequence
  (:mod:`pneuvib.deck.conveying_sensitivity`), chained through the deck-point
  harmonics to the orbit's samples.
"""

from __future__ import annotations

import itertools
import math
import time as clock
from dataclasses import dataclass, field, replace
from typing import Callable, Optional, Sequence

import casadi
import numpy as np

from pneuvib.deck.conveying_sensitivity import ConveyingSensitivity, ConveyingVelocities
from pneuvib.deck.deck_motion import deck_harmonics_expression, deck_positions
from pneuvib.deck.deck_profile import DeckProfile, deck_profile
from pneuvib.deck.particle_model import ParticleModel
from pneuvib.ellipse.ellipse import ELLIPSE_OUTPUTS, Ellipse
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.exceptions import InvalidParameterError
from pneuvib.linear.linear_model import LinearModel
from pneuvib.machine.design_parameters import NAMES, nominal_vector
from pneuvib.machine.parameters import Machine
from pneuvib.optimisation.conveying_goal import ConveyingGoal
from pneuvib.pneumatics.actuator_supply import max_force_amplitude
from pneuvib.pneumatics.gas_spring import GasSpring
from pneuvib.progress import Progress, ProgressCallback
from pneuvib.steady_state.periodic_orbit import IPOPT_OPTIONS, PeriodicOrbit, PeriodicSteadyState

DESIGN_VARIABLES = ("force_amplitude", "phase_offset", "stiffness")
SCREEN_PHASES = 12  # phase offsets screened for the target problem: every 30° over (−π, π]
TARGET_STARTS = 4  # IPOPT starts of the target problem: the screen's best designs
CONVEY_STARTS = 2  # IPOPT starts of the convey problem: the screen's best designs
REACHED = 1e-6  # largest residual of a target that counts as met
STROKE_CONTACT = 1e-6  # [m]: a stroke this close to its limit presses against it
OBJECTIVES = ("xa", "a")


@dataclass(frozen=True)
class Target:
    """A wanted ellipse (SI: radians here; the CLI's ``--target alpha=`` takes degrees).

    Attributes:
        a: Major semi-axis [m].
        b: Minor semi-axis [m].
        alpha: Inclination α1 of the major axis from +x [rad], or None to leave it free.
    """

    a: float
    b: float
    alpha: Optional[float] = 0.0

    def __post_init__(self):
        for key in ("a", "b"):
            value = getattr(self, key)
            if not (value > 0 and math.isfinite(value)):
                raise InvalidParameterError(f"target.{key}", value, "a finite length > 0 [m]")
        if not self.a >= self.b:
            raise InvalidParameterError("target.b", self.b, f"a minor semi-axis <= a = {self.a} m")

    def residuals(self, a, b, alpha) -> list:
        """Relative errors of a and b, and sin(α1 − α) unless α is free (floats or CasADi expressions)."""
        terms = [(a - self.a) / self.a, (b - self.b) / self.b]
        if self.alpha is not None:
            terms.append(casadi.sin(alpha - self.alpha))
        return terms

    def squared_error(self, ellipse: Ellipse) -> float:
        """The target problem's objective at an ellipse: the sum of the squared residuals."""
        return float(sum(r**2 for r in self.residuals(ellipse.a, ellipse.b, ellipse.alpha)))

    def errors(self, ellipse: Ellipse) -> dict:
        """How far ``ellipse`` is from the target: ``a_relative``, ``b_relative`` [-] and, unless
        the inclination is free, ``alpha_deg``, the axis' angle error folded into (−90°, 90°] [deg]."""
        errors = {"a_relative": (ellipse.a - self.a) / self.a, "b_relative": (ellipse.b - self.b) / self.b}
        if self.alpha is not None:
            folded = math.remainder(ellipse.alpha - self.alpha, math.pi)
            errors["alpha_deg"] = math.degrees(folded if folded > -math.pi / 2 else folded + math.pi)
        return {key: float(value) for key, value in errors.items()}


@dataclass(frozen=True)
class DesignResult:
    """The outcome of a design optimisation (also when IPOPT did not converge).

    Attributes:
        problem: "paper" or "target".
        status: IPOPT's return status.
        success: IPOPT converged.
        design: Design parameter name → value (SI).
        objective: Objective value (xa or a [m] for "paper"; the weighted
            squared relative error for "target").
        ellipse: The ellipse at the design.
        active_bounds: Design parameter name → "lower" or "upper", for bounds that hold.
        kkt_residual: IPOPT's final dual infeasibility (scaled) [-].
        constraint_violation: Largest collocation residual [m/s²].
        iterations: IPOPT iterations.
        evaluations: Reduced-dynamics evaluations, each with its Jacobian, from the
            starting solve (and the target problem's screen) to the final orbit.
        wall_s: Wall time [s], likewise.
        steady_state: The periodic orbit at the design.
        bounds: Design parameter name → (lower, upper).
        target: The target, for "target".
        reachable: For "target": the target was met (every residual below 1e-6).
        residuals: For "target": the objective's terms, relative errors of a and b and
            sin(α1 − α) [-].
        errors: For "target": :meth:`Target.errors`, the angle's in degrees.
        verdict: For "target": "reached"; "unreachable", when limits hold the closest design
            (``limiting`` names them: relaxing any of them would bring the ellipse closer);
            or "not reached", when the closest design found presses against no limit (a
            local minimum: the target may still be reachable elsewhere).
        limiting: For "target": the limits the closest design presses against.
        proven: For "target": the verdict is certain. A reached target is (a design meets
            it); a missed one is not (a local search over ``starts`` starts).
        starts: For "target" and "convey": IPOPT starts (the screen's best designs).
        goal: For "convey": the conveying goal.
        profile: For "convey": the deck profile at the design, by the event-driven model.
        start_profile: For "convey": the deck profile at the start IPOPT's best result came from
            (its periodic orbit), to say which points' regimes changed.
        start_parameters: For "convey": that start's design p = (F0, Δφ, k, c, ω).
        averaged_points: For "convey": deck points whose motion was chaotic (averaged, no
            derivative) at IPOPT's last evaluation.
    """

    problem: str
    status: str
    success: bool
    design: dict
    objective: float
    ellipse: Ellipse
    active_bounds: dict
    kkt_residual: float
    constraint_violation: float
    iterations: int
    evaluations: int
    wall_s: float
    steady_state: PeriodicSteadyState
    bounds: dict
    target: Optional[Target] = None
    reachable: Optional[bool] = None
    residuals: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)
    verdict: Optional[str] = None
    limiting: tuple = ()
    proven: Optional[bool] = None
    starts: int = 1
    goal: Optional[ConveyingGoal] = None
    profile: Optional[DeckProfile] = None
    start_profile: Optional[DeckProfile] = None
    start_parameters: Optional[np.ndarray] = None
    averaged_points: int = 0

    def as_dict(self) -> dict:
        """JSON-ready data (SI units, radians, plus ``alpha_deg``)."""
        data = {
            "problem": self.problem,
            "status": self.status,
            "success": self.success,
            "design": self.design,
            "objective": self.objective,
            "ellipse": self.ellipse.as_dict(),
            "active_bounds": self.active_bounds,
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "kkt_residual": self.kkt_residual,
            "constraint_violation": self.constraint_violation,
            "iterations": self.iterations,
            "evaluations": self.evaluations,
            "wall_s": self.wall_s,
        }
        if self.target is not None:
            data["target"] = {"a": self.target.a, "b": self.target.b, "alpha": self.target.alpha}
            data["reachable"] = self.reachable
            data["residuals"] = self.residuals
            data["errors"] = self.errors
            data["verdict"] = self.verdict
            data["limiting"] = list(self.limiting)
            data["proven"] = self.proven
            data["starts"] = self.starts
        if self.goal is not None:
            data["conveying"] = self.conveying_summary()
        return data

    def conveying_summary(self) -> dict:
        """For "convey": the goal, the verdict and the deck's velocities (SI) at the design."""
        goal, profile = self.goal, self.profile
        throws = np.array([point.throw_number for point in profile.points])
        changed = [float(point.position) for point, now, before in zip(profile.points, profile.conveying, self.start_profile.conveying)
                   if now.regime != before.regime]
        return {
            "target_velocity": goal.velocity,
            "throw_window": list(goal.throw_window),
            "points": goal.points,
            "verdict": self.verdict,
            "one_way": goal.one_way(profile),
            "deviation": goal.deviation(profile),
            "squared_error": float(goal.squared_error(profile.velocities, profile.positions)),
            "mean_conveying_velocity": profile.mean_conveying_velocity,
            "velocity_range": [float(profile.velocities.min()), float(profile.velocities.max())],
            "throw_range": [float(throws.min()), float(throws.max())],
            "throw_violation": goal.throw_violation(throws),
            "regimes": [c.regime for c in profile.conveying],
            "regime_changed_at": changed,
            "start_design": {name: float(self.start_parameters[NAMES.index(name)]) for name in self.design},
            "start_squared_error": float(goal.squared_error(self.start_profile.velocities, self.start_profile.positions)),
            "averaged_points": self.averaged_points,
            "limiting": list(self.limiting),
        }


class DesignProblem:
    """Builds and solves the design NLPs of one machine.

    Args:
        machine: The machine (nominal design = its values).
        variables: Design parameters to vary, from ``design_parameters.NAMES``.
        bounds: Relative half-width of the box around nominal, e.g. 0.3 for ±30 %.
        harmonics: Harmonics of the periodic orbit.
        solver_options: Passed straight to IPOPT through ``casadi.nlpsol``.
    """

    def __init__(
        self,
        machine: Machine,
        *,
        variables: Sequence[str] = DESIGN_VARIABLES,
        bounds: float = 0.3,
        harmonics: Optional[int] = None,
        solver_options: Optional[dict] = None,
    ):
        unknown = [v for v in variables if v not in NAMES]
        if unknown:
            raise InvalidParameterError("variables", unknown[0], "names from " + ", ".join(NAMES))
        if not 0.0 < bounds < 1.0:
            raise InvalidParameterError("bounds", bounds, "a relative half-width in (0, 1), e.g. 0.3 for ±30 %")
        self.machine = machine
        self.variables = tuple(variables)
        self.indices = [NAMES.index(v) for v in self.variables]
        self.nominal = nominal_vector(machine)
        self.relative_bounds = bounds
        self.orbit = PeriodicOrbit(machine, harmonics=harmonics)
        # bounds honoured exactly (IPOPT relaxes them by 1e-8 by default): a design never exceeds its supply limit
        self.solver_options = {**IPOPT_OPTIONS, "ipopt.tol": 1e-10, "ipopt.bound_relax_factor": 0.0, **(solver_options or {})}
        self.samples = self.orbit.samples

    def parameters(self, scaled) -> casadi.MX:
        """p(s): the nominal parameters with the design variables scaled by s."""
        p = casadi.MX(casadi.DM(self.nominal))
        for position, index in enumerate(self.indices):
            p[index] = self.nominal[index] * scaled[position]
        return p

    def box(self, extra: Optional[dict] = None) -> dict:
        """Physical bounds per design variable: nominal ± the relative half-width, tightened by ``extra``."""
        result = {}
        for name, index in zip(self.variables, self.indices):
            low, high = sorted(self.nominal[index] * np.array([1 - self.relative_bounds, 1 + self.relative_bounds]))
            if extra and name in extra:
                low, high = max(low, extra[name][0]), min(high, extra[name][1])
            result[name] = (float(low), float(high))
        return result

    def physical_limits(self) -> dict:
        """The target problem's bounds: the supply (0 <= F0 <= F_max/2), any phase, and the
        stiffness range the supports' pressure range allows; c and ω within ±50 % if designed."""
        supports = [GasSpring.of_leg(self.machine, leg).stiffness_range() for leg in self.machine.legs]
        limits = {
            "force_amplitude": (0.0, max_force_amplitude(self.machine)),
            "phase_offset": (-math.pi, math.pi),
            "stiffness": (max(k[0] for k in supports), min(k[1] for k in supports)),
        }
        for name in ("damping", "angular_frequency"):
            value = self.nominal[NAMES.index(name)]
            limits[name] = (0.5 * value, 1.5 * value)
        return {name: tuple(map(float, limits[name])) for name in self.variables}

    def solve_paper(self, objective: str = "xa", progress: Optional[ProgressCallback] = None) -> DesignResult:
        """Maximise xa (or a) within the box."""
        if objective not in OBJECTIVES:
            raise InvalidParameterError("objective", objective, "one of " + ", ".join(OBJECTIVES))
        index = ELLIPSE_OUTPUTS.index(objective)
        since = (clock.perf_counter(), self.orbit.dynamics.evaluations)
        reference = self.orbit.solve()
        scale = getattr(reference.ellipse, objective)  # the objective is scaled to 1 at nominal
        return self._solve(
            "paper",
            lambda y, s: -self.orbit.ellipse(y)[index] / scale,
            lambda value: -value * scale,
            self.box(),
            reference,
            progress,
            since,
            stroke_limits=False,
        )

    def solve_target(self, target: Target, progress: Optional[ProgressCallback] = None, *, starts: int = TARGET_STARTS) -> DesignResult:
        """Least squares between the ellipse and ``target``, within every physical limit.

        The problem is multimodal in the phase offset (the ellipse's
        inclination turns with it), so IPOPT starts from each of the
        ``starts`` best designs of a coarse screen of the limits by the linear
        model (see :meth:`screen`) and the closest result is kept. Its verdict
        names the limits that stop it, if any (see :class:`DesignResult`).
        """
        if not (isinstance(starts, int) and starts >= 1):
            raise InvalidParameterError("starts", starts, "an integer >= 1")
        since = (clock.perf_counter(), self.orbit.dynamics.evaluations)
        bounds = self.physical_limits()

        def residuals(y):
            e = self.orbit.ellipse(y)
            return casadi.vertcat(*target.residuals(*(e[ELLIPSE_OUTPUTS.index(name)] for name in ("a", "b", "alpha"))))

        results = []
        for start in self.screen(lambda response, design: target.squared_error(response.ellipse), bounds, count=starts):
            reference = self.orbit.solve(start)
            results.append(self._solve("target", lambda y, s: casadi.sumsqr(residuals(y)), lambda value: value, bounds, reference,
                                       progress, since, stroke_limits=True))
        converged = [r for r in results if r.success] or results
        result = min(converged, key=lambda r: r.objective)
        values = self._residual_values(residuals, result.steady_state.state)
        names = ["a", "b", "alpha"][: len(values)]
        reachable = bool(np.max(np.abs(values)) < REACHED)
        limiting = () if reachable else self.limiting(result)
        verdict = "reached" if reachable else "unreachable" if limiting else "not reached"
        return replace(
            result, target=target, reachable=reachable, residuals=dict(zip(names, map(float, values))),
            errors=target.errors(result.ellipse), verdict=verdict, limiting=limiting, proven=reachable, starts=len(results),
            evaluations=self.orbit.dynamics.evaluations - since[1], wall_s=clock.perf_counter() - since[0],
        )

    def solve_convey(self, goal: ConveyingGoal, progress: Optional[ProgressCallback] = None, *, starts: int = CONVEY_STARTS) -> DesignResult:
        """A conveying velocity along the whole deck (:class:`ConveyingGoal`), within every physical
        limit and the throw window.

        IPOPT starts from each of the ``starts`` best designs of the linear model's screen (the
        deck profile of each screened design by the event-driven model; a design outside the
        throw window ranks after every design inside it). The result is confirmed by the
        event-driven model on the optimum's periodic orbit, and says which points' regimes
        changed from its start. Its ``limiting`` names the limits the design presses against:
        bounds, strokes, and the throw window's edges.
        """
        if not (isinstance(starts, int) and starts >= 1):
            raise InvalidParameterError("starts", starts, "an integer >= 1")
        since = (clock.perf_counter(), self.orbit.dynamics.evaluations)
        bounds = self.physical_limits()
        positions = deck_positions(self.machine, goal.points)
        model = ParticleModel(self.machine.material.friction, self.machine.material.restitution)
        velocities = ConveyingVelocities(ConveyingSensitivity(model), goal.points)
        m = self.samples

        def deck(y, p):
            return deck_harmonics_expression(self.machine, y[: 3 * m], p[4], positions)

        def objective(y, s):
            harmonics, _ = deck(y, self.parameters(s))
            return goal.squared_error(velocities(harmonics), positions)

        throw_window = (lambda y, p: deck(y, p)[1], np.full(goal.points, goal.throw_window[0]), np.full(goal.points, goal.throw_window[1]))

        def score(response, design):
            period = PlatformPeriod.from_harmonics(response.equilibrium, response.amplitudes, design[4])
            profile = deck_profile(self.machine, period, goal.points)
            throws = np.array([point.throw_number for point in profile.points])
            return goal.throw_violation(throws) * 1e6 + goal.squared_error(profile.velocities, positions)

        results = []
        for start in self.screen(score, bounds, count=starts):
            reference = self.orbit.solve(start)
            found = self._solve("convey", objective, lambda value: value, bounds, reference, progress, since, stroke_limits=True,
                                extra_constraints=[throw_window])
            results.append((found, reference, velocities.averaged))
        converged = [r for r in results if r[0].success] or results
        result, reference, averaged = min(converged, key=lambda r: r[0].objective)
        profile = deck_profile(self.machine, self._period(result.steady_state), goal.points)
        start_profile = deck_profile(self.machine, self._period(reference), goal.points)
        verdict = goal.verdict(profile)
        limiting = self.limiting(result)
        throws = np.array([point.throw_number for point in profile.points])
        low, high = goal.throw_window
        if throws.min() < low + 1e-6:
            limiting += (f"the throw window's lower edge Γ = {low:g} (--throw-window), at s = {profile.positions[throws.argmin()]:+.3f} m",)
        if throws.max() > high - 1e-6:
            limiting += (f"the throw window's upper edge Γ = {high:g} (--throw-window), at s = {profile.positions[throws.argmax()]:+.3f} m",)
        return replace(
            result, goal=goal, profile=profile, start_profile=start_profile, start_parameters=reference.parameters, verdict=verdict,
            limiting=limiting,
            proven=verdict == "uniform", starts=len(results), averaged_points=averaged,
            evaluations=self.orbit.dynamics.evaluations - since[1], wall_s=clock.perf_counter() - since[0],
        )

    @staticmethod
    def _period(state: PeriodicSteadyState) -> PlatformPeriod:
        """The orbit's samples as one period of the platform's motion."""
        omega = float(state.parameters[4])
        samples = len(state.samples)
        return PlatformPeriod(2.0 * np.pi * np.arange(samples) / (samples * omega), state.samples, omega)

    def limiting(self, result: DesignResult) -> tuple[str, ...]:
        """The physical limits a design presses against: its active bounds (not the phase's,
        which only wrap the circle) and the legs' strokes at their limits."""
        found = []
        for name, side in result.active_bounds.items():
            if name == "phase_offset":
                continue
            value = result.bounds[name][0 if side == "lower" else 1]
            found.append(self._bound_description(name, side, value))
        limits = self.machine.stroke_limits
        for index, leg in enumerate(self.machine.legs):
            strokes = result.steady_state.strokes[:, index]
            if strokes.max() > limits.longest - STROKE_CONTACT:
                found.append(f"{leg.name} at its longest stroke ({limits.longest * 1e3:+.1f} mm, stroke_limits.longest)")
            if strokes.min() < limits.shortest + STROKE_CONTACT:
                found.append(f"{leg.name} at its shortest stroke ({limits.shortest * 1e3:+.1f} mm, stroke_limits.shortest)")
        return tuple(found)

    def _bound_description(self, name: str, side: str, value: float) -> str:
        relation = "≥" if side == "lower" else "≤"
        if name == "force_amplitude" and side == "upper":
            bores = sorted({leg.bore for leg in self.machine.legs if leg.is_actuator})
            return (f"force_amplitude ≤ {value:.1f} N (the {self.machine.pneumatics.supply_pressure / 1e5:g} bar gauge supply "
                    f"on Ø{'/'.join(f'{b * 1e3:g}' for b in bores)} mm actuators: 2 F0 ≤ p_supply A)")
        if name == "stiffness":
            return f"stiffness {relation} {value / 1e3:.1f} N/mm (the supports' charge-pressure range, pneumatics.max_pressure)"
        return f"{name} {relation} {value:.6g}"

    def target_score(self, target: Target) -> Callable[[PeriodicSteadyState], float]:
        """Minus the target problem's objective at a steady state, −inf where a stroke leaves
        its limits: the score a design-of-experiments grid maximises (see ``grid_search``)."""
        limits = self.machine.stroke_limits

        def score(state: PeriodicSteadyState) -> float:
            if limits.shortest <= state.strokes.min() and state.strokes.max() <= limits.longest:
                return -target.squared_error(state.ellipse)
            return -math.inf

        return score

    def screen(self, score: Callable, bounds: dict, count: int = 1) -> np.ndarray:
        """The ``count`` designs p of least ``score(response, p)`` on a coarse grid over ``bounds``,
        by the linear model, among the designs whose linear stroke range stays within the stroke
        limits; shape (count, 5), best first. The grid takes the centres of 12 equal cells of the
        phase offset and of 3 of every other variable, so that IPOPT starts inside the bounds."""
        axes = []
        for name in self.variables:
            cells = SCREEN_PHASES if name == "phase_offset" else 3
            low, high = bounds[name]
            axes.append(low + (high - low) * (np.arange(cells) + 0.5) / cells)
        designs = np.tile(self.nominal, (math.prod(len(a) for a in axes), 1))
        designs[:, self.indices] = np.array(list(itertools.product(*axes)))
        limits = self.machine.stroke_limits
        errors = []
        for design, model in zip(designs, LinearModel.for_designs(self.machine, designs, dynamics=self.orbit.dynamics)):
            response = model.response()
            strokes = np.r_[response.mean_strokes - response.stroke_amplitudes, response.mean_strokes + response.stroke_amplitudes]
            feasible = limits.shortest <= strokes.min() and strokes.max() <= limits.longest
            errors.append(score(response, design) if feasible else math.inf)
        return designs[np.argsort(errors, kind="stable")[:count]]

    @staticmethod
    def _residual_values(residuals, y: np.ndarray) -> np.ndarray:
        symbol = casadi.MX.sym("Y", len(y))
        return np.array(casadi.Function("target_residuals", [symbol], [residuals(symbol)])(y)).ravel()

    def _solve(self, problem, objective, objective_value, bounds, reference, progress, since, *, stroke_limits: bool,
               extra_constraints: Sequence = ()) -> DesignResult:
        """IPOPT from ``reference``; wall time and evaluations count from ``since`` = (clock, evaluations).
        ``extra_constraints`` adds (g(y, p), lower, upper) triples to the collocation (and the strokes)."""
        start, evaluations = since
        n = self.orbit.state_size
        y = casadi.MX.sym("x", n)
        s = casadi.MX.sym("s", len(self.variables))
        p = self.parameters(s)
        constraints = [self.orbit.collocation(y, p)]
        lower, upper = [np.zeros(n)], [np.zeros(n)]
        if stroke_limits:
            limits = self.machine.stroke_limits
            count = self.samples * self.orbit.n_legs
            constraints.append(self.orbit.strokes(y, p))
            lower.append(np.full(count, limits.shortest))
            upper.append(np.full(count, limits.longest))
        for function, low, high in extra_constraints:
            constraints.append(function(y, p))
            lower.append(np.asarray(low, dtype=float))
            upper.append(np.asarray(high, dtype=float))
        nominal = self.nominal[self.indices]
        s_bounds = np.array([bounds[name] for name in self.variables]) / nominal[:, None]
        options = dict(self.solver_options)
        if progress is not None:
            options["iteration_callback"] = _ProgressCallback(self, n, len(self.variables), casadi.vertcat(*constraints).numel(), progress)
        solver = casadi.nlpsol(f"design_{problem}", "ipopt", {"x": casadi.vertcat(y, s), "f": objective(y, s), "g": casadi.vertcat(*constraints)}, options)
        x0 = np.r_[reference.state, reference.parameters[self.indices] / nominal]
        result = solver(
            x0=x0,
            lbx=np.r_[np.full(n, -np.inf), s_bounds[:, 0]],
            ubx=np.r_[np.full(n, np.inf), s_bounds[:, 1]],
            lbg=np.concatenate(lower),
            ubg=np.concatenate(upper),
        )
        stats = solver.stats()
        x = np.array(result["x"]).ravel()
        scaled = x[n:]
        design = {name: float(nominal[i] * scaled[i]) for i, name in enumerate(self.variables)}
        parameters = self.nominal.copy()
        parameters[self.indices] = nominal * scaled
        steady = self.orbit.solve(parameters, guess=x[:n])
        multipliers = np.array(result["lam_x"]).ravel()[n:]
        active = {}
        for i, name in enumerate(self.variables):
            low, high = s_bounds[i]
            if abs(scaled[i] - low) < 1e-7 * max(1.0, abs(low)) or multipliers[i] < -1e-8:
                active[name] = "lower"
            elif abs(scaled[i] - high) < 1e-7 * max(1.0, abs(high)) or multipliers[i] > 1e-8:
                active[name] = "upper"
        iterations = stats.get("iterations", {})
        return DesignResult(
            problem=problem,
            status=stats["return_status"],
            success=bool(stats["success"]),
            design=design,
            objective=float(objective_value(float(result["f"]))),
            ellipse=steady.ellipse,
            active_bounds=active,
            kkt_residual=float(iterations["inf_du"][-1]) if iterations.get("inf_du") else float("nan"),
            constraint_violation=steady.residual,
            iterations=int(stats["iter_count"]),
            evaluations=self.orbit.dynamics.evaluations - evaluations,
            wall_s=clock.perf_counter() - start,
            steady_state=steady,
            bounds=bounds,
        )


class _ProgressCallback(casadi.Callback):
    """Reports each IPOPT iteration, with the figures objective, collocation (its largest
    residual) and design (name → value)."""

    def __init__(self, problem: DesignProblem, n_samples: int, n_design: int, n_constraints: int, report: ProgressCallback):
        casadi.Callback.__init__(self)
        self.problem, self.n, self.m, self.n_g, self.report = problem, n_samples, n_design, n_constraints, report
        self.iteration = 0
        self.construct("design_progress", {})

    def get_n_in(self):
        return casadi.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return casadi.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        name = casadi.nlpsol_out(i)
        sizes = {"x": self.n + self.m, "lam_x": self.n + self.m, "g": self.n_g, "lam_g": self.n_g, "f": 1, "p": 0, "lam_p": 0}
        return casadi.Sparsity.dense(sizes[name], 1)

    def eval(self, arg):
        values = dict(zip([casadi.nlpsol_out(i) for i in range(casadi.nlpsol_n_out())], arg))
        x = np.array(values["x"]).ravel()
        design = {
            name: float(self.problem.nominal[index] * x[self.n + i])
            for i, (name, index) in enumerate(zip(self.problem.variables, self.problem.indices))
        }
        violation = float(np.max(np.abs(np.array(values["g"]).ravel()[: self.n])))
        self.report(Progress(self.iteration, None, "IPOPT iteration", {"objective": float(values["f"]), "collocation": violation,
                                                                         "design": design}))
        self.iteration += 1
        return [0]
