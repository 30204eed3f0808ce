"""The design problems' results: one type per problem, over what every problem's result holds.

:class:`DesignResult` holds what IPOPT found and the periodic orbit at it, for every problem (also
when IPOPT did not converge: its last iterate, with its status). Each problem's own result adds
what that problem asks and answers: :class:`PaperResult` (a quantity maximised in a box),
:class:`TargetResult` (a wanted :class:`Target` ellipse, and whether the limits let it be met),
:class:`ConveyResult` (a conveying goal along the deck) and :class:`ScreenDesignResult` (a screen's
capacity or efficiency). SI units, radians; the JSON adds ``alpha_deg``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Optional

import casadi
import numpy as np

from pneuvib.deck.deck_profile import DeckProfile
from pneuvib.deck.screening import ScreenResult
from pneuvib.ellipse.ellipse import Ellipse
from pneuvib.exceptions import InputError
from pneuvib.machine.design_parameters import NAMES
from pneuvib.optimisation.conveying_goal import ConveyingGoal
from pneuvib.optimisation.screening_goal import DISCHARGE_DEPTH_RATIO, ScreenGoal
from pneuvib.steady_state.periodic_orbit import PeriodicSteadyState
from pneuvib.steady_state.steady_motion import SteadyState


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
                raise InputError(f"target.{key}", value, "a finite length > 0 [m]")
        if not self.a >= self.b:
            raise InputError("target.b", self.b, f"a minor semi-axis <= a = {self.a} m")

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
    """What every design problem's result holds (also when IPOPT did not converge: its last iterate).

    Attributes:
        problem: "paper", "target", "convey" or "screen".
        status: IPOPT's return status.
        success: IPOPT converged.
        design: Design variable name → value (SI): p's entries by name, the machine's own values by
            their dotted keys.
        objective: The objective's value (each problem's result says what it is).
        ellipse: The CM's first-harmonic ellipse at the design, in the world x–z plane (a spatial
            machine's projected on it).
        active_bounds: Design variable name → "lower" or "upper", for bounds that hold.
        kkt_residual: IPOPT's final dual infeasibility (scaled) [-].
        constraint_violation: Largest collocation residual [m/s²].
        iterations: IPOPT iterations.
        evaluations: Reduced-dynamics evaluations, each with its Jacobian, from the starting solve
            (and the problem's screen) to the final orbit.
        wall_s: Wall time [s], likewise.
        steady_state: The periodic orbit at the design.
        motion: That orbit as the one steady-state result (its JSON the ``steady_state`` key: the CM's
            motion in 3-D where it moves in 3-D).
        bounds: Design variable name → (lower, upper).
        overrides: Dotted machine key → value that make the design's machine (p's keys, the
            machine values and their mirrors).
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
    motion: SteadyState
    bounds: dict
    overrides: dict

    @property
    def machine_values(self) -> dict:
        """The design's machine values (dotted keys), without p's entries."""
        return {name: value for name, value in self.design.items() if name not in NAMES}

    def extended(self, kind: type, **values):
        """This result as ``kind``, a problem's own result type, with ``values``: its own fields, and
        any common one replaced."""
        common = {field.name: getattr(self, field.name) for field in dataclasses.fields(DesignResult)}
        return kind(**{**common, **values})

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
            **self._own(),
            "mean_tilt": self.motion.mean_tilt,
            "steady_state": self.motion.as_dict(),
        }
        if self.machine_values:
            data["machine_values"] = self.machine_values
            data["overrides"] = self.overrides
        return {**data, **self._summary()}

    def _own(self) -> dict:
        """A problem's own keys, beside the common ones."""
        return {}

    def _summary(self) -> dict:
        """A problem's own summary, last."""
        return {}


@dataclass(frozen=True)
class PaperResult(DesignResult):
    """The paper problem's result: a quantity maximised within a box around nominal.

    Attributes:
        objective_name: What was maximised (``DesignProblem``'s ``OBJECTIVES``): ``objective`` is its value [m].
        nominal_objective: Its value at the nominal design [m].
    """

    objective_name: str
    nominal_objective: float

    def _own(self) -> dict:
        return {"objective_name": self.objective_name, "nominal_objective": self.nominal_objective}


@dataclass(frozen=True)
class TargetResult(DesignResult):
    """The target problem's result: the design closest to a wanted ellipse, and whether it meets it.

    Attributes:
        target: The target.
        reachable: The target was met (every residual below 1e-6).
        residuals: The objective's terms: relative errors of a and b and sin(α1 − α) [-].
        errors: :meth:`Target.errors`, the angle's in degrees.
        verdict: "reached"; "unreachable", when limits hold the closest design (``limiting``
            names them: relaxing any of them would bring the ellipse closer); or "not reached",
            when the closest design found presses against no limit (a local minimum: the target
            may still be reachable elsewhere).
        limiting: The limits the closest design presses against.
        proven: The verdict is certain. A reached target is (a design meets it); a missed one is
            not (a local search over ``starts`` starts).
        starts: IPOPT starts (the screen's best designs).
        objective_name: The objective the design minimises: "fit" (the squared error:
            ``objective``), or "bore" or "air" once the target was reached.
        air_consumption: The actuators' air consumption at the design [NL/min]
            (:meth:`DesignProblem.air_consumption`).
    """

    target: Target
    reachable: bool
    residuals: dict
    errors: dict
    verdict: str
    limiting: tuple
    proven: bool
    starts: int
    objective_name: str
    air_consumption: float

    def _own(self) -> dict:
        return {
            "target": {"a": self.target.a, "b": self.target.b, "alpha": self.target.alpha},
            "reachable": self.reachable,
            "residuals": self.residuals,
            "errors": self.errors,
            "verdict": self.verdict,
            "limiting": list(self.limiting),
            "proven": self.proven,
            "starts": self.starts,
            "objective_name": self.objective_name,
            "air_consumption": self.air_consumption,
        }


@dataclass(frozen=True)
class ConveyResult(DesignResult):
    """The convey problem's result: a conveying velocity along the whole deck.

    Attributes:
        goal: The conveying goal: ``objective`` is its squared error.
        profile: The deck profile at the design, by the event-driven model.
        start_profile: The deck profile at the start IPOPT's best result came from (its periodic
            orbit), to say which points' regimes changed.
        start_parameters: That start's design p = (F0, Δφ, k, c, ω) (its machine values the machine's own).
        verdict: "uniform" (every point within ±10 % of the target), "one-way" or "split".
        limiting: The limits the design presses against: bounds, strokes, the throw window's edges.
        proven: The verdict is certain (a uniform deck is).
        starts: IPOPT starts (the screen's best designs).
        averaged_points: Deck points whose motion at the design is chaotic (averaged, no
            derivative: 0 in the gradient), by the confirming event-driven model.
    """

    goal: ConveyingGoal
    profile: DeckProfile
    start_profile: DeckProfile
    start_parameters: np.ndarray
    verdict: str
    limiting: tuple
    proven: bool
    starts: int
    averaged_points: int

    def _summary(self) -> dict:
        return {"conveying": self.conveying_summary()}

    def conveying_summary(self) -> dict:
        """The goal, the verdict and the deck's velocities (SI) at the design."""
        goal, profile = self.goal, self.profile
        throws = np.array([point.throw_number for point in profile.points])
        changed = [
            float(point.position)
            for point, now, before in zip(profile.points, profile.conveying, self.start_profile.conveying)
            if now.regime != before.regime
        ]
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
            "start_design": _start_design(self),
            "start_squared_error": float(goal.squared_error(self.start_profile.velocities, self.start_profile.positions)),
            "averaged_points": self.averaged_points,
            "limiting": list(self.limiting),
        }


@dataclass(frozen=True)
class ScreenDesignResult(DesignResult):
    """The screen problem's result: the screen's capacity or efficiency for its feed.

    Attributes:
        goal: The screen goal: ``objective`` is its capacity [kg/s] or efficiency [-] at the design
            by the confirming models.
        profile: The deck profile at the design, by the event-driven model.
        start_profile: The deck profile at the best result's start.
        start_parameters: That start's design p = (F0, Δφ, k, c, ω).
        verdict: "one-way" (the flow crosses the deck) or "split".
        limiting: The limits the design presses against.
        starts: IPOPT starts (the screen's best designs).
        averaged_points: Deck points whose motion at the design is chaotic, by the confirming model.
        screening: The feed screened at the design, by the confirming models.
        start_screening: The feed screened at the best result's start.
        discharge_depth: The bed's depth at the discharge end at the objective's feed rate (the
            capacity, or the feed's rate) [m]; None where the flow does not cross.
    """

    goal: ScreenGoal
    profile: DeckProfile
    start_profile: DeckProfile
    start_parameters: np.ndarray
    verdict: str
    limiting: tuple
    starts: int
    averaged_points: int
    screening: ScreenResult
    start_screening: ScreenResult
    discharge_depth: Optional[float]

    def _summary(self) -> dict:
        return {"screening": self.screening_summary()}

    def screening_summary(self) -> dict:
        """The goal, the verdict and the figures at the design and at its start (SI)."""
        goal = self.goal

        def figures(result: ScreenResult) -> dict:
            return {
                "crosses": result.crosses,
                "capacity": result.capacity,
                "efficiency": result.efficiency,
                "undersize_recovery": result.undersize_recovery,
                "d50": result.d50,
                "holdup": result.holdup,
                "reason": result.reason,
            }

        return {
            "objective": goal.objective,
            "target_recovery": goal.target_recovery,
            "throw_window": list(goal.throw_window),
            "points": goal.points,
            "placements": goal.placements,
            "min_velocity": goal.min_velocity,
            "feed_rate": self.screening.feed_rate,
            "verdict": self.verdict,
            "design": figures(self.screening),
            "start": figures(self.start_screening),
            "start_design": _start_design(self),
            "velocity_range": [float(self.profile.velocities.min()), float(self.profile.velocities.max())],
            "discharge_depth": self.discharge_depth,
            "max_discharge_depth": goal.max_discharge_depth,
            "discharge_depth_rule": DISCHARGE_DEPTH_RATIO * self.screening.aperture,
            "averaged_points": self.averaged_points,
            "limiting": list(self.limiting),
        }


def _start_design(result) -> dict:
    """The best result's start, p's varied entries by name."""
    return {name: float(result.start_parameters[NAMES.index(name)]) for name in result.design if name in NAMES}
