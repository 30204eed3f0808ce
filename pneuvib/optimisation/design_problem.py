"""Gradient-based design of the drive, the supports and the machine, as one CasADi NLP over the periodic orbit.

The unknowns are the periodic orbit's collocation samples Y (in the chart's coordinates: a planar
or a spatial machine alike) together with the scaled design variables s (each design parameter =
nominal × s); the collocation residual R(Y, p(s)) = 0 is a constraint, so IPOPT optimises the
steady state directly (simultaneous approach) with the exact Jacobians of
:mod:`pneuvib.dynamics.reduced_machine_dynamics`. Each constraint is one part
(:mod:`pneuvib.optimisation.design_constraints`) and each problem has its own result
(:mod:`pneuvib.optimisation.design_result`). Problems:

* ``paper``: maximise the CM's x-amplitude ("Platform_Xposition", objective
  ``xa``; or ``ya``, ``za``) or its ellipse's major semi-axis (``a``) over F0, Δφ and k
  within a box around nominal (±30 % in the paper's section 7) and the legs' strokes.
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
  harmonics to the orbit's samples. Planar machines only (a spatial deck's material moves across it too).
* ``screen``: the screen's capacity or efficiency for its feed (:mod:`screening_goal`), likewise.

In every problem the drive keeps a resonance margin (10 % of each natural frequency by default:
:mod:`pneuvib.optimisation.resonance_margin`), the feasibility report's resonance item held as a
constraint.
"""

from __future__ import annotations

import functools
import itertools
import math
import re
import time as clock
from dataclasses import replace
from typing import Callable, Optional, Sequence

import casadi
import numpy as np

from pneuvib.deck.conveying_sensitivity import ConveyingSensitivity, ConveyingVelocities
from pneuvib.deck.deck_motion import deck_harmonics_expression, deck_positions
from pneuvib.machine.layout import PLANE, world_poses
from pneuvib.model.mobility import layout_of, moves_in_plane
from pneuvib.deck.deck_profile import deck_profile
from pneuvib.deck.particle_model import ParticleModel
from pneuvib.deck.screening import DeckPath, ScreeningModel, ScreenResult
from pneuvib.deck.screening_sensitivity import ScreeningObjective
from pneuvib.ellipse.ellipse import ELLIPSE_OUTPUTS
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.exceptions import InputError
from pneuvib.interruption import interruptible
from pneuvib.linear.linear_model import LinearModel
from pneuvib.machine.design_parameters import FORCE_AMPLITUDE, NAMES, OMEGA, DesignParameters, nominal_vector
from pneuvib.machine.parameters import Machine
from pneuvib.optimisation.conveying_goal import ConveyingGoal, throw_violation
from pneuvib.optimisation.design_result import (
    ConveyResult,
    DesignResult,
    PaperResult,
    ScreenDesignResult,
    Target,
    TargetResult,
)
from pneuvib.optimisation.design_constraints import (
    Collocation,
    ConditionNumber,
    DesignConstraint,
    GoalConstraint,
    LegLayout,
    MeanTilt,
    ResonanceMargin,
    SpringReach,
    StrokeLimits,
    SupplyLimit,
)
from pneuvib.optimisation.screening_goal import ScreenGoal
from pneuvib.optimisation.design_space import (
    PLAUSIBLE_BORES,
    DesignSpace,
    default_machine_bounds,
    machine_value,
    variable_name,
)
from pneuvib.optimisation.leg_constraints import (
    INCLINATION_RANGE,
    MAX_CONDITION,
    ConditionNumbers,
    LegLayoutConstraints,
    SpringRanges,
)
from pneuvib.optimisation.machine_residual import MachineResidual
from pneuvib.optimisation.resonance_margin import RESONANCE_MARGIN, ResonanceMargins, checked_margin
from pneuvib.pneumatics.actuator_supply import max_force_amplitude
from pneuvib.pneumatics.gas_spring import GasSpring
from pneuvib.progress import Progress, ProgressCallback
from pneuvib.steady_state.periodic_orbit import (
    IPOPT_OPTIONS,
    PeriodicOrbit,
    PeriodicSteadyState,
)

DESIGN_VARIABLES = ("force_amplitude", "phase_offset", "stiffness")
SCREEN_PHASES = 12  # phase offsets screened for the target problem: every 30° over (−π, π]
TARGET_STARTS = 4  # IPOPT starts of the target problem: the screen's best designs
CONVEY_STARTS = 2  # IPOPT starts of the convey problem: the screen's best designs
REACHED = 1e-6  # largest residual of a target that counts as met
OBJECTIVES = ("xa", "ya", "za", "a")  # the paper problem's: the CM's amplitude along world x, y or z, or its ellipse's major semi-axis
TARGET_OBJECTIVES = ("fit", "bore", "air")  # least squares; then, once reached, the least bore or air


class DesignProblem:
    """Builds and solves the design NLPs of one machine.

    Args:
        machine: The machine (nominal design = its values).
        variables: What to vary: p's entries by name (``design_parameters.NAMES``) or by their
            machine keys (``drive.force_amplitude``, …), and the machine's own values by their
            dotted keys (:data:`~pneuvib.optimisation.design_space.MACHINE_VARIABLES`).
        bounds: Relative half-width of the paper problem's box around nominal, e.g. 0.3 for ±30 %.
        limits: name → (lower, upper) [SI], replacing a variable's default bounds in every problem.
        mirror: Tie each varied pivot to its mirror leg (the leg mirrored about x = 0 takes −value).
        inclination_range: Legs' inclination from the horizontal at the reference pose [rad], kept
            when the layout varies (pivots, pivot height, bores).
        max_condition: Largest condition number of the leg-rate Jacobian along the orbit, likewise.
        tilt: The platform's mean tilt in operation [rad], held in every problem (a working angle set
            by the supports' charges: vary ``legs.<name>.charge_pressure`` of supports whose
            ``rod_pressure`` is set); None leaves it free. The deck then works at this tilt plus
            ``deck.inclination``.
        harmonics: Harmonics of the periodic orbit.
        resonance_margin: In every problem, the drive at least this fraction of each natural
            frequency away from it (:mod:`pneuvib.optimisation.resonance_margin`); 0 leaves it free.
        solver_options: Passed straight to IPOPT through ``casadi.nlpsol``.

    Raises:
        InputError: An unknown variable, bounds out of range, or bounds that exclude a
            machine value's nominal, leave a plate or let a leg reach zero length.
    """

    def __init__(
        self,
        machine: Machine,
        *,
        variables: Sequence[str] = DESIGN_VARIABLES,
        bounds: float = 0.3,
        limits: Optional[dict] = None,
        mirror: bool = False,
        inclination_range: tuple[float, float] = INCLINATION_RANGE,
        max_condition: float = MAX_CONDITION,
        tilt: Optional[float] = None,
        harmonics: Optional[int] = None,
        resonance_margin: float = RESONANCE_MARGIN,
        solver_options: Optional[dict] = None,
    ):
        if not 0.0 < bounds < 1.0:
            raise InputError("bounds", bounds, "a relative half-width in (0, 1), e.g. 0.3 for ±30 %")
        names = [variable_name(v) for v in variables]
        if len(set(names)) != len(names):
            raise InputError("variables", ",".join(variables), "each variable once")
        self.machine = machine
        self.orbit = PeriodicOrbit(machine, harmonics=harmonics)
        self.variables = tuple(n for n in names if n in NAMES)
        self.indices = [NAMES.index(v) for v in self.variables]
        self.space = DesignSpace(machine, [n for n in names if n not in NAMES], mirror=mirror)
        self.machine_variables = self.space.names
        self.nominal = nominal_vector(machine)
        self.relative_bounds = bounds
        self.limits = {variable_name(k): tuple(map(float, v)) for k, v in (limits or {}).items()}
        for name, (low, high) in self.limits.items():
            if name not in names:
                raise InputError(f"limits.{name}", f"{low:g}:{high:g}", "a variable that varies: " + ", ".join(names))
            if not low < high:
                raise InputError(f"limits.{name}", f"{low:g}:{high:g}", "LO:HI with LO < HI")
        self.inclination_range = tuple(inclination_range)
        self.max_condition = float(max_condition)
        if tilt is not None and not (math.isfinite(tilt) and abs(tilt) < math.pi / 4):
            raise InputError("tilt", tilt, "a working angle within ±45 deg [rad]")
        self.tilt = tilt
        self.machine_residual = MachineResidual(self.orbit, self.space) if self.machine_variables else None
        self.resonance_margin = margin = checked_margin(resonance_margin)
        self.resonance_margins = (
            ResonanceMargins(self.orbit.dynamics, margin, self.machine_residual.values if self.machine_variables else None)
            if margin > 0.0
            else None
        )
        self.layout_varies = any(
            re.search(r"\.(bore|base_x|platform_x|base_y|platform_y|pivot_height)$", n) for n in self.machine_variables
        )
        self.supply_varies = any(re.search(r"(supply_pressure|\.bore|\.force_amplitude)$", n) for n in self.machine_variables)
        # legs whose spring follows k and whose bore varies: k must stay within their reach
        self.following_legs = (
            tuple(
                leg.name
                for leg in machine.legs
                if leg.stiffness is None and leg.charge_pressure is None and f"legs.{leg.name}.bore" in self.machine_variables
            )
            if "stiffness" in self.variables
            else ()
        )
        # CasADi holds its callbacks by reference: they live as long as the problem
        self.spring_ranges = SpringRanges(self.space, self.following_legs) if self.following_legs else None
        self.layout_constraints = LegLayoutConstraints(self.space) if self.layout_varies else None
        self.condition_numbers = ConditionNumbers(self.space, self.orbit.samples, self.orbit.coordinates) if self.layout_varies else None
        # bounds honoured exactly (IPOPT relaxes them by 1e-8 by default): a design never exceeds its supply limit
        # with machine values, whose map to the dynamics' numbers is differenced (about 1e-9 relative), 1e-8
        tolerance = 1e-8 if self.machine_variables else 1e-10
        self.solver_options = {**IPOPT_OPTIONS, "ipopt.tol": tolerance, "ipopt.bound_relax_factor": 0.0, **(solver_options or {})}
        self.samples = self.orbit.samples
        self.space.check_bounds(self.physical_limits())
        self.space.check_bounds(self.box())

    @property
    def all_variables(self) -> tuple[str, ...]:
        """Every variable: p's first, then the machine values."""
        return self.variables + self.machine_variables

    def parameters(self, scaled) -> casadi.MX:
        """p(s): the nominal parameters with the design variables scaled by s (its first entries)."""
        p = casadi.MX(casadi.DM(self.nominal))
        for position, index in enumerate(self.indices):
            p[index] = self.nominal[index] * scaled[position]
        return p

    def machine_values(self, scaled):
        """g(s): the machine values from the scaled variables (s's last entries)."""
        offset = len(self.variables)
        return casadi.vertcat(*(scale * scaled[offset + i] for i, scale in enumerate(self.space.scales)))

    def box(self, extra: Optional[dict] = None) -> dict:
        """Physical bounds per design variable: nominal ± the relative half-width (machine values
        within their plausible limits, ``default_machine_bounds``), tightened by ``extra``; ``limits``
        replace them."""
        result = {}
        for name, index in zip(self.variables, self.indices):
            low, high = sorted(self.nominal[index] * np.array([1 - self.relative_bounds, 1 + self.relative_bounds]))
            if extra and name in extra:
                low, high = max(low, extra[name][0]), min(high, extra[name][1])
            result[name] = (float(low), float(high))
        for variable in self.space.variables:
            low, high = sorted(variable.nominal + variable.scale * np.array([-self.relative_bounds, self.relative_bounds]))
            plausible = default_machine_bounds(self.machine, variable.name)
            result[variable.name] = (float(max(low, plausible[0])), float(min(high, plausible[1])))
        return {**result, **self.limits}

    def physical_limits(self) -> dict:
        """The target problem's bounds: the supply (0 <= F0 <= F_max/2; when the supply or the
        actuators vary, a constraint instead, and F0 up to what the cylinders' rating can push),
        any phase, and the stiffness range the supports' pressure range allows (for a leg whose
        bore varies, over all its bores, its reach at its bore a constraint); c and ω within
        ±50 % if designed; machine values within their plausible limits (``default_machine_bounds``);
        ``limits`` replace them."""
        lowest = self.machine.pneumatics.atmospheric_pressure  # a charge every spring takes: its range is the same
        supports = []
        for leg in self.machine.legs:
            if leg.name in self.following_legs:  # its reach at its bore is a constraint; here, over all its bores
                small, large = self.limits.get(f"legs.{leg.name}.bore", default_machine_bounds(self.machine, f"legs.{leg.name}.bore"))
                supports.append(
                    (
                        GasSpring.of_leg(self.machine, replace(leg, bore=small), charge_pressure=lowest).stiffness_range()[0],
                        GasSpring.of_leg(self.machine, replace(leg, bore=large), charge_pressure=lowest).stiffness_range()[1],
                    )
                )
            else:
                supports.append(GasSpring.of_leg(self.machine, leg).stiffness_range())
        if self.supply_varies:
            largest = max(PLAUSIBLE_BORES[1], *(leg.bore for leg in self.machine.legs if leg.is_actuator))
            force = (0.0, self.machine.pneumatics.max_pressure * math.pi * largest**2 / 8.0)
        else:
            force = (0.0, max_force_amplitude(self.machine))
        limits = {
            "force_amplitude": force,
            "phase_offset": (-math.pi, math.pi),
            "stiffness": (max(k[0] for k in supports), min(k[1] for k in supports)),
        }
        for name in ("damping", "angular_frequency"):
            value = self.nominal[NAMES.index(name)]
            limits[name] = (0.5 * value, 1.5 * value)
        result = {name: tuple(map(float, limits[name])) for name in self.variables}
        result.update({name: tuple(map(float, default_machine_bounds(self.machine, name))) for name in self.machine_variables})
        return {**result, **self.limits}

    @functools.cached_property
    def amplitudes(self) -> casadi.Function:
        """CasADi Function 'cm_amplitudes': the orbit's unknowns x → the paper objectives in
        :data:`OBJECTIVES` order [m]: the CM's first-harmonic amplitude |c| along world x, y and z
        (0 along an axis the chart holds), and the major semi-axis of its ellipse in space, the
        larger singular value of [Re c, −Im c] (c = (2/M) Σ y_j e^{−iθ_j} over the CM's axes)."""
        orbit = self.orbit
        n, m = orbit.coordinates, orbit.samples
        x = casadi.MX.sym("x", orbit.state_size)
        poses = casadi.reshape(x[: n * m], n, m)
        axes = [axis for axis in orbit.dynamics.chart.cm_axes if axis is not None]
        cm = casadi.vertcat(*(poses[axis, :] for axis in axes))
        real, imaginary = 2.0 / m * cm @ np.cos(orbit.theta), -2.0 / m * cm @ np.sin(orbit.theta)
        amplitude = casadi.sqrt(real**2 + imaginary**2)
        gram = casadi.horzcat(real, -imaginary).T @ casadi.horzcat(real, -imaginary)
        trace, determinant = gram[0, 0] + gram[1, 1], gram[0, 0] * gram[1, 1] - gram[0, 1] ** 2
        major = casadi.sqrt(0.5 * (trace + casadi.sqrt(trace**2 - 4.0 * determinant)))
        per_axis = [casadi.MX(0.0) if axis is None else amplitude[axes.index(axis)] for axis in orbit.dynamics.chart.cm_axes]
        return casadi.Function("cm_amplitudes", [x], [casadi.vertcat(*per_axis, major)], ["x"], ["xa_ya_za_a"])

    def _objective_index(self, objective: str) -> int:
        """Where ``objective`` is among :data:`OBJECTIVES`.

        Raises:
            InputError: Not one of them, or ``ya`` on a machine whose CM does not move in y.
        """
        allowed = [name for name, axis in zip(OBJECTIVES, (*self.orbit.dynamics.chart.cm_axes, 0)) if axis is not None]
        if objective not in allowed:
            raise InputError("objective", objective, "one of " + ", ".join(allowed))
        return OBJECTIVES.index(objective)

    def paper_score(self, objective: str) -> Callable[[PeriodicSteadyState], float]:
        """The paper objective at a steady state [m], −inf where a stroke leaves its limits: the
        score a design-of-experiments grid maximises (see ``grid_search``)."""
        index, limits = self._objective_index(objective), self.machine.stroke_limits

        def score(state: PeriodicSteadyState) -> float:
            if limits.shortest <= state.strokes.min() and state.strokes.max() <= limits.longest:
                return float(self.amplitudes(state.state)[index])
            return -math.inf

        return score

    def solve_paper(self, objective: str = "xa", progress: Optional[ProgressCallback] = None) -> PaperResult:
        """Maximise ``objective`` (:data:`OBJECTIVES`: the CM's amplitude along world x, y or z, or
        its ellipse's major semi-axis) within the box and the legs' strokes."""
        index = self._objective_index(objective)
        since = (clock.perf_counter(), self.orbit.dynamics.evaluations)
        reference = self.orbit.solve()
        scale = float(self.amplitudes(reference.state)[index])  # the objective is scaled to 1 at nominal
        result = self._solve(
            "paper",
            lambda y, s: -self.amplitudes(y)[index] / scale,
            lambda value: -value * scale,
            self.box(),
            reference,
            progress,
            since,
            physical=False,
        )
        return result.extended(PaperResult, objective_name=objective, nominal_objective=scale)

    def solve_target(
        self, target: Target, progress: Optional[ProgressCallback] = None, *, starts: int = TARGET_STARTS, objective: str = "fit"
    ) -> TargetResult:
        """Least squares between the ellipse and ``target``, within every physical limit.

        The problem is multimodal in the phase offset (the ellipse's
        inclination turns with it), so IPOPT starts from each of the
        ``starts`` best designs of a coarse screen of the limits by the linear
        model (see :meth:`screen`) and the closest result is kept. Its verdict
        names the limits that stop it, if any (see :class:`TargetResult`).

        With ``objective`` "bore" or "air", a reached target is then held as an equality while
        IPOPT minimises the actuators' bores (Σ A / A_nominal over the actuators whose bore varies)
        or their air consumption (:meth:`air_consumption`); a missed one keeps the closest design.
        """
        if not (isinstance(starts, int) and starts >= 1):
            raise InputError("starts", starts, "an integer >= 1")
        if objective not in TARGET_OBJECTIVES:
            raise InputError("objective", objective, "one of " + ", ".join(TARGET_OBJECTIVES))
        bores = [
            f"legs.{leg.name}.bore" for leg in self.machine.legs if leg.is_actuator and f"legs.{leg.name}.bore" in self.machine_variables
        ]
        if objective == "bore" and not bores:
            raise InputError("objective", objective, "an actuator's bore among the variables (legs.<name>.bore)")
        since = (clock.perf_counter(), self.orbit.dynamics.evaluations)
        bounds = self.physical_limits()

        def residuals(y):
            e = self.orbit.ellipse(y)
            return casadi.vertcat(*target.residuals(*(e[ELLIPSE_OUTPUTS.index(name)] for name in ("a", "b", "alpha"))))

        results = []
        for start in self.screen(lambda response, design: target.squared_error(response.ellipse), bounds, count=starts):
            reference = self.orbit.solve(start)
            results.append(
                self._solve(
                    "target",
                    lambda y, s: casadi.sumsqr(residuals(y)),
                    lambda value: value,
                    bounds,
                    reference,
                    progress,
                    since,
                    physical=True,
                )
            )
        converged = [r for r in results if r.success] or results
        result = min(converged, key=lambda r: r.objective)
        values = self._residual_values(residuals, result.steady_state.state)
        reachable = bool(np.max(np.abs(values)) < REACHED)
        applied = "fit"
        if reachable and objective != "fit":
            if objective == "bore":

                def cost(y, s):
                    return sum((self._value(key, s) / machine_value(self.machine, key)) ** 2 for key in bores)
            else:
                nominal_air = self._air_at(result)

                def cost(y, s):
                    return self.air_consumption(y, s) / nominal_air

            count = len(values)
            held = GoalConstraint("target", lambda y, s: residuals(y), np.zeros(count), np.zeros(count))
            minimised = self._solve(
                "target",
                cost,
                lambda value: value,
                bounds,
                result.steady_state,
                progress,
                since,
                physical=True,
                goal_constraints=[held],
                start_values=[result.design[name] for name in self.machine_variables],
            )
            check = self._residual_values(residuals, minimised.steady_state.state)
            if minimised.success and np.max(np.abs(check)) < REACHED:
                result, values, applied = minimised, check, objective
        names = ["a", "b", "alpha"][: len(values)]
        limiting = () if reachable else self.limiting(result)
        verdict = "reached" if reachable else "unreachable" if limiting else "not reached"
        return result.extended(
            TargetResult,
            target=target,
            reachable=reachable,
            residuals=dict(zip(names, map(float, values))),
            errors=target.errors(result.ellipse),
            verdict=verdict,
            limiting=limiting,
            proven=reachable,
            starts=len(results),
            evaluations=self.orbit.dynamics.evaluations - since[1],
            wall_s=clock.perf_counter() - since[0],
            objective_name=applied,
            air_consumption=self._air_at(result),
        )

    def _air_at(self, result: DesignResult) -> float:
        """:meth:`air_consumption` at a result's design [NL/min]."""
        y = casadi.MX.sym("y", self.orbit.state_size)
        s = casadi.MX.sym("s", len(self.all_variables))
        scales = np.r_[self.nominal[self.indices], self.space.scales]
        scaled = np.array([result.design[name] for name in self.all_variables]) / scales
        return float(casadi.Function("air_consumption", [y, s], [self.air_consumption(y, s)])(result.steady_state.state, scaled))

    def solve_convey(
        self, goal: ConveyingGoal, progress: Optional[ProgressCallback] = None, *, starts: int = CONVEY_STARTS
    ) -> ConveyResult:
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
            raise InputError("starts", starts, "an integer >= 1")
        self._check_deck_in_plane("convey")
        since = (clock.perf_counter(), self.orbit.dynamics.evaluations)
        bounds = self.physical_limits()
        positions = deck_positions(self.machine, goal.points)
        model = ParticleModel(self.machine.material.friction, self.machine.material.restitution)
        velocities = ConveyingVelocities(ConveyingSensitivity(model, goal.placements), goal.points)

        def deck(y, p):
            return deck_harmonics_expression(self.machine, self._plane_poses(y), p[OMEGA], positions)

        def objective(y, s):
            harmonics, _ = deck(y, self.parameters(s))
            return goal.squared_error(velocities(harmonics), positions)

        throw_window = GoalConstraint(
            "throw_window",
            lambda y, s: deck(y, self.parameters(s))[1],
            np.full(goal.points, goal.throw_window[0]),
            np.full(goal.points, goal.throw_window[1]),
        )

        def score(response, design):
            period = PlatformPeriod.from_harmonics(response.equilibrium, response.amplitudes, design[OMEGA])
            profile = deck_profile(self.machine, period, goal.points, goal.placements)
            throws = np.array([point.throw_number for point in profile.points])
            return goal.throw_violation(throws) * 1e6 + goal.squared_error(profile.velocities, positions)

        results = []
        for start in self.screen(score, bounds, count=starts):
            reference = self.orbit.solve(start)
            found = self._solve(
                "convey",
                objective,
                lambda value: value,
                bounds,
                reference,
                progress,
                since,
                physical=True,
                goal_constraints=[throw_window],
            )
            results.append((found, reference))
        converged = [r for r in results if r[0].success] or results
        result, reference = min(converged, key=lambda r: r[0].objective)
        profile = deck_profile(self.machine, result.steady_state.period, goal.points, goal.placements)
        start_profile = deck_profile(self.machine, reference.period, goal.points, goal.placements)
        verdict = goal.verdict(profile)
        limiting = self.limiting(result)
        throws = np.array([point.throw_number for point in profile.points])
        low, high = goal.throw_window
        if throws.min() < low + 1e-6:
            limiting += (
                f"the throw window's lower edge Γ = {low:g} (the throw window), at s = {profile.positions[throws.argmin()]:+.3f} m",
            )
        if throws.max() > high - 1e-6:
            limiting += (
                f"the throw window's upper edge Γ = {high:g} (the throw window), at s = {profile.positions[throws.argmax()]:+.3f} m",
            )
        return result.extended(
            ConveyResult,
            goal=goal,
            profile=profile,
            start_profile=start_profile,
            start_parameters=reference.parameters,
            verdict=verdict,
            limiting=limiting,
            proven=verdict == "uniform",
            starts=len(results),
            averaged_points=sum(c.cycle is None for c in profile.conveying),
            evaluations=self.orbit.dynamics.evaluations - since[1],
            wall_s=clock.perf_counter() - since[0],
        )

    def _plane_poses(self, y):
        """The orbit's M pose samples in y (the chart's n coordinates, interleaved) as (x, z, γ)
        interleaved, shape (3 M, 1): what :func:`deck_harmonics_expression` takes (the layout's world map)."""
        m, n = self.samples, self.orbit.dynamics.coordinates
        world = world_poses(layout_of(self.machine).world_map, casadi.reshape(y[: n * m], n, m))  # 6 × M
        return casadi.reshape(casadi.mtimes(casadi.DM(PLANE), world), 3 * m, 1)

    def _check_deck_in_plane(self, problem: str) -> None:
        """The convey and screen problems march the material along the deck's centre line in the x–z plane.

        Raises:
            InputError: A machine whose platform moves out of the x–z plane (a spatial one
                that holds not y, rx and rz), whose material moves across the deck as well.
        """
        if not moves_in_plane(self.machine):
            raise InputError(
                "problem",
                problem,
                "paper or target on a machine whose platform moves out of the x-z plane (a spatial one that does not hold "
                "y, rx and rz): the design problems on the deck take the material's motion along its centre line in that plane",
            )

    def solve_screen(
        self, goal: ScreenGoal, progress: Optional[ProgressCallback] = None, *, starts: int = CONVEY_STARTS
    ) -> ScreenDesignResult:
        """The screen's capacity, or its efficiency at the feed's rate (:class:`ScreenGoal`), over the
        design within every physical limit, the throw window and a flow that crosses the deck.

        The objective is the kinetic screening model on the placement ensemble's velocities and
        landings, with exact derivatives (:mod:`pneuvib.deck.screening_sensitivity`) chained
        through the deck-point harmonics to the orbit's samples and the design. Every deck point
        conveys the way the start does at ``goal.min_velocity`` or more. IPOPT starts from each of
        the ``starts`` best designs of the linear model's screen; the result is confirmed by the
        event-driven and screening models on the optimum's periodic orbit.

        Raises:
            InputError: No ``[feed]`` or ``[screen]`` on the machine, or ``starts`` below 1.
        """
        if not (isinstance(starts, int) and starts >= 1):
            raise InputError("starts", starts, "an integer >= 1")
        self._check_deck_in_plane("screen")
        screening = ScreeningModel(self.machine, stratification=goal.stratification)
        since = (clock.perf_counter(), self.orbit.dynamics.evaluations)
        bounds = self.physical_limits()
        positions = deck_positions(self.machine, goal.points)
        sensitivity = ConveyingSensitivity(
            ParticleModel(self.machine.material.friction, self.machine.material.restitution), goal.placements
        )
        figure = ScreeningObjective(sensitivity, screening, positions, goal.objective, goal.target_recovery)
        velocities = ConveyingVelocities(sensitivity, goal.points)

        def deck(y, p):
            return deck_harmonics_expression(self.machine, self._plane_poses(y), p[OMEGA], positions)

        def screened(period):
            profile = deck_profile(self.machine, period, goal.points, goal.placements)
            return profile, screening.screen_profile(profile, target_recovery=goal.target_recovery)

        def value(result: ScreenResult) -> float:
            return (result.capacity if goal.objective == "capacity" else result.efficiency) if result.crosses else 0.0

        def score(response, design):
            period = PlatformPeriod.from_harmonics(response.equilibrium, response.amplitudes, design[OMEGA])
            profile, result = screened(period)
            throws = np.array([point.throw_number for point in profile.points])
            slowest = float(np.min(np.abs(profile.velocities)))
            crossing = 0.0 if result.crosses else 1.0 + max(0.0, goal.min_velocity - slowest)
            return (throw_violation(throws, goal.throw_window) + crossing) * 1e6 - value(result)

        results = []
        for start in self.screen(score, bounds, count=starts):
            reference = self.orbit.solve(start)
            start_profile, start_result = screened(reference.period)
            direction = 1.0 if start_profile.mean_conveying_velocity >= 0.0 else -1.0
            scale = max(value(start_result), 1e-6)
            depth = (
                []
                if goal.max_discharge_depth is None
                else [
                    GoalConstraint(
                        "discharge_depth",
                        lambda y, s: figure(deck(y, self.parameters(s))[0])[1] / goal.max_discharge_depth,
                        np.zeros(1),
                        np.ones(1),
                    )
                ]
            )
            found = self._solve(
                "screen",
                lambda y, s: -figure(deck(y, self.parameters(s))[0])[0] / scale,
                lambda objective: -objective * scale,
                bounds,
                reference,
                progress,
                since,
                physical=True,
                goal_constraints=[
                    GoalConstraint(
                        "throw_window",
                        lambda y, s: deck(y, self.parameters(s))[1],
                        np.full(goal.points, goal.throw_window[0]),
                        np.full(goal.points, goal.throw_window[1]),
                    ),
                    GoalConstraint(
                        "conveying_direction",
                        lambda y, s, direction=direction: direction * velocities(deck(y, self.parameters(s))[0]),
                        np.full(goal.points, goal.min_velocity),
                        np.full(goal.points, np.inf),
                    ),
                    *depth,
                ],
            )
            results.append((found, reference, start_profile, start_result))
        converged = [r for r in results if r[0].success] or results
        result, reference, start_profile, start_result = max(converged, key=lambda r: r[0].objective)
        profile, confirmed = screened(result.steady_state.period)
        verdict = "one-way" if confirmed.crosses else "split"
        limiting = self.limiting(result)
        throws = np.array([point.throw_number for point in profile.points])
        low, high = goal.throw_window
        if throws.min() < low + 1e-6:
            limiting += (f"the throw window's lower edge Γ = {low:g}, at s = {profile.positions[throws.argmin()]:+.3f} m",)
        if throws.max() > high - 1e-6:
            limiting += (f"the throw window's upper edge Γ = {high:g}, at s = {profile.positions[throws.argmax()]:+.3f} m",)
        depth_rate = value(confirmed) if goal.objective == "capacity" else self.machine.feed.mass_flow
        discharge_depth = screening.discharge_depth(DeckPath.of_profile(profile), depth_rate) if confirmed.crosses else None
        if discharge_depth is not None and goal.max_discharge_depth is not None and discharge_depth > goal.max_discharge_depth * (1 - 1e-3):
            limiting += (f"the bed at the discharge end at its deepest allowed, {goal.max_discharge_depth * 1e3:.0f} mm",)
        slowest = int(np.argmin(np.abs(profile.velocities)))
        if abs(profile.velocities[slowest]) < goal.min_velocity * (1.0 + 1e-4):
            limiting += (f"the slowest conveying allowed, {goal.min_velocity * 1e3:g} mm/s, at s = {profile.positions[slowest]:+.3f} m",)
        return result.extended(
            ScreenDesignResult,
            objective=value(confirmed),
            goal=goal,
            profile=profile,
            start_profile=start_profile,
            start_parameters=reference.parameters,
            verdict=verdict,
            limiting=limiting,
            starts=len(results),
            averaged_points=sum(c.cycle is None for c in profile.conveying),
            screening=confirmed,
            start_screening=start_result,
            discharge_depth=discharge_depth,
            evaluations=self.orbit.dynamics.evaluations - since[1],
            wall_s=clock.perf_counter() - since[0],
        )

    def constraints(self, *, physical: bool) -> list[DesignConstraint]:
        """The problem's parts (:mod:`~pneuvib.optimisation.design_constraints`), the collocation first:
        the legs' strokes; with ``physical`` (the target, convey and screen problems: the paper's is
        a box) the actuators' supply when it or the actuators vary, and the following springs' reach
        when their bores vary; the leg layout and condition number when the layout varies; the
        resonance margin unless it is 0; the mean tilt when it is held."""
        parts = [Collocation(self), StrokeLimits(self)]
        if physical and self.supply_varies:
            parts.append(SupplyLimit(self))
        if physical and self.following_legs:
            parts.append(SpringReach(self))
        if self.layout_varies:
            parts += [LegLayout(self), ConditionNumber(self)]
        if self.resonance_margins is not None:
            parts.append(ResonanceMargin(self))
        if self.tilt is not None:
            parts.append(MeanTilt(self))
        return parts

    def limiting(self, result: DesignResult) -> tuple[str, ...]:
        """The physical limits a design presses against: its active bounds (not the phase's,
        which only wrap the circle), then each constraint's (:meth:`constraints`)."""
        found = []
        for name, side in result.active_bounds.items():
            if name == "phase_offset":
                continue
            value = result.bounds[name][0 if side == "lower" else 1]
            found.append(self._bound_description(name, side, value))
        designed = self.machine.with_overrides(result.overrides) if result.overrides else self.machine
        for part in self.constraints(physical=True):
            found += part.limiting(result, designed)
        return tuple(found)

    def _bound_description(self, name: str, side: str, value: float) -> str:
        relation = "≥" if side == "lower" else "≤"
        if name == "force_amplitude" and side == "upper":
            bores = sorted({leg.bore for leg in self.machine.legs if leg.is_actuator})
            return (
                f"force_amplitude ≤ {value:.1f} N (the {self.machine.pneumatics.supply_pressure / 1e5:g} bar gauge supply "
                f"on Ø{'/'.join(f'{b * 1e3:g}' for b in bores)} mm actuators: 2 F0 ≤ p_supply A)"
            )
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
        limits, those that keep the resonance margin first; shape (count, 5), best first. The grid takes the centres of 12 equal cells of the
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
        keeps = np.ones(len(designs), dtype=bool)
        if self.resonance_margins is not None:  # starts that keep the margin first: IPOPT seldom crosses a resonance to reach one
            keeps = np.all(self.resonance_margins.margins(designs) >= 0.0, axis=1)
        return designs[np.lexsort((np.array(errors), ~keeps))[:count]]

    @staticmethod
    def _residual_values(residuals, y: np.ndarray) -> np.ndarray:
        symbol = casadi.MX.sym("Y", len(y))
        return np.array(casadi.Function("target_residuals", [symbol], [residuals(symbol)])(y)).ravel()

    def collocation(self, y, scaled):
        """The collocation residual at the NLP's unknowns (CasADi expression)."""
        p = self.parameters(scaled)
        if self.machine_residual is None:
            return self.orbit.collocation(y, p)
        return self.machine_residual(y, p, self.machine_values(scaled))[: self.orbit.state_size]

    def strokes(self, y, scaled):
        """Leg strokes at the samples, sample-major, at the NLP's unknowns (CasADi expression) [m]."""
        p = self.parameters(scaled)
        if self.machine_residual is None:
            return self.orbit.strokes(y)
        return self.machine_residual(y, p, self.machine_values(scaled))[self.orbit.state_size :]

    def _value(self, name: str, scaled):
        """A machine value at the NLP's unknowns: the variable if it varies, else the machine's."""
        if name in self.machine_variables:
            return self.machine_values(scaled)[self.machine_variables.index(name)]
        return machine_value(self.machine, name)

    def supply_margins(self, scaled):
        """p_supply A − 2 F0 of each actuator [N] (CasADi expression): ≥ 0 where the supply carries its drive."""
        p = self.parameters(scaled)
        supply = self._value("pneumatics.supply_pressure", scaled)
        margins = []
        for leg in self.machine.legs:
            if not leg.is_actuator:
                continue
            bore = self._value(f"legs.{leg.name}.bore", scaled)
            key = f"legs.{leg.name}.force_amplitude"
            force = self._value(key, scaled) if (key in self.machine_variables or leg.force_amplitude is not None) else p[FORCE_AMPLITUDE]
            margins.append(supply * math.pi * bore**2 / 4.0 - 2.0 * force)
        return casadi.vertcat(*margins)

    def air_consumption(self, y, scaled):
        """The actuators' compressed-air consumption [normal litres per minute] (CasADi expression).

        STATED MODEL: each cycle the cap chamber fills its swept volume A × 2 s_a (s_a the stroke's
        first-harmonic amplitude) at the supply pressure, p_supply + p_atm absolute, vented to the
        atmosphere; in normal litres Q = f Σ A 2 s_a (p_supply + p_atm) / p_atm × 60 000. The rod
        side's and the dead volumes' air are left out.
        """
        p = self.parameters(scaled)
        strokes = self.strokes(y, scaled)
        m, n_legs = self.samples, len(self.machine.legs)
        cos, sin = np.cos(self.orbit.theta), np.sin(self.orbit.theta)
        atmosphere = self.machine.pneumatics.atmospheric_pressure
        supply = self._value("pneumatics.supply_pressure", scaled)
        total = 0
        for index, leg in enumerate(self.machine.legs):
            if not leg.is_actuator:
                continue
            samples = strokes[index::n_legs]
            amplitude = 2.0 / m * casadi.sqrt(casadi.dot(casadi.DM(cos), samples) ** 2 + casadi.dot(casadi.DM(sin), samples) ** 2)
            area = math.pi * self._value(f"legs.{leg.name}.bore", scaled) ** 2 / 4.0
            total = total + area * 2.0 * amplitude
        return p[OMEGA] / (2.0 * math.pi) * total * (supply + atmosphere) / atmosphere * 60000.0

    def _solve(
        self,
        problem,
        objective,
        objective_value,
        bounds,
        reference,
        progress,
        since,
        *,
        physical: bool,
        goal_constraints: Sequence[GoalConstraint] = (),
        start_values: Optional[np.ndarray] = None,
    ) -> DesignResult:
        """IPOPT from ``reference`` (and the machine values ``start_values``, default nominal); wall
        time and evaluations count from ``since`` = (clock, evaluations). The constraints are
        :meth:`constraints` (``physical`` as there), then the problem's ``goal_constraints``."""
        start, evaluations = since
        self.space.check_bounds(bounds)  # and the machine values' differences keep within them
        n = self.orbit.state_size
        names = self.all_variables
        y = casadi.MX.sym("x", n)
        s = casadi.MX.sym("s", len(names))
        parts = [*self.constraints(physical=physical), *goal_constraints]
        constraints = [part.g(y, s) for part in parts]
        lower, upper = [part.lower for part in parts], [part.upper for part in parts]
        scales = np.r_[self.nominal[self.indices], self.space.scales]
        s_bounds = np.sort(np.array([bounds[name] for name in names]) / scales[:, None], axis=1)
        options = dict(self.solver_options)
        if progress is not None:
            options["iteration_callback"] = _ProgressCallback(self, n, len(names), casadi.vertcat(*constraints).numel(), progress, scales)
        solver = casadi.nlpsol(
            f"design_{problem}", "ipopt", {"x": casadi.vertcat(y, s), "f": objective(y, s), "g": casadi.vertcat(*constraints)}, options
        )
        values = self.space.nominal if start_values is None else np.asarray(start_values, dtype=float)
        x0 = np.r_[reference.state, np.r_[reference.parameters[self.indices], values] / scales]
        with interruptible():  # an interrupt that IPOPT's callback caught is raised here, never reported as a result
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
        design = {name: float(scales[i] * scaled[i]) for i, name in enumerate(names)}
        parameters = self.nominal.copy()
        parameters[self.indices] = scales[: len(self.variables)] * scaled[: len(self.variables)]
        found_values = scales[len(self.variables) :] * scaled[len(self.variables) :]
        orbit = (
            self.orbit
            if not self.machine_variables
            else PeriodicOrbit(self.space.machine_at(found_values), harmonics=(self.samples - 1) // 2)
        )
        steady = orbit.solve(parameters, guess=x[:n])
        multipliers = np.array(result["lam_x"]).ravel()[n:]
        active = {}
        for i, name in enumerate(names):
            low, high = s_bounds[i]
            sides = ("lower", "upper") if scales[i] > 0 else ("upper", "lower")  # s = value / scale
            if abs(scaled[i] - low) < 1e-7 * max(1.0, abs(low)) or multipliers[i] < -1e-8:
                active[name] = sides[0]
            elif abs(scaled[i] - high) < 1e-7 * max(1.0, abs(high)) or multipliers[i] > 1e-8:
                active[name] = sides[1]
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
            motion=orbit.steady_state(steady),
            bounds=bounds,
            overrides={**DesignParameters.from_vector(parameters).to_overrides(), **self.space.overrides(found_values)},
        )


class _ProgressCallback(casadi.Callback):
    """Reports each IPOPT iteration, with the figures objective, collocation (its largest
    residual) and design (name → value)."""

    def __init__(
        self, problem: DesignProblem, n_samples: int, n_design: int, n_constraints: int, report: ProgressCallback, scales: np.ndarray
    ):
        casadi.Callback.__init__(self)
        self.problem, self.n, self.m, self.n_g, self.report = problem, n_samples, n_design, n_constraints, report
        self.scales = scales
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
        design = {name: float(self.scales[i] * x[self.n + i]) for i, name in enumerate(self.problem.all_variables)}
        violation = float(np.max(np.abs(np.array(values["g"]).ravel()[: self.n])))
        self.report(
            Progress(self.iteration, None, "IPOPT iteration", {"objective": float(values["f"]), "collocation": violation, "design": design})
        )
        self.iteration += 1
        return [0]
