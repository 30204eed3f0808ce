"""A design problem's constraints, one object each, composed into its NLP as pink composes its limits.

Each part gives its g at the NLP's unknowns (y: the orbit's samples, then the chambers' pressures;
s: the scaled design variables, :class:`~pneuvib.optimisation.design_problem.DesignProblem`) as a
CasADi expression, with its lower and upper bound, and names what it holds at a result when the
result presses against it (``limiting``). The problem composes the ones its settings call for
(:meth:`~pneuvib.optimisation.design_problem.DesignProblem.constraints`): the collocation (the orbit
itself, an equality), the legs' strokes, the actuators' supply, the springs' reach, the legs'
inclinations and closed lengths, the leg-rate condition number, the resonance margin and the mean
tilt; a problem adds its goal's own (:class:`GoalConstraint`: a target held, a throw window, a
conveying direction).
"""

from __future__ import annotations

import math
from typing import Callable

import casadi
import numpy as np

from pneuvib.exceptions import InputError
from pneuvib.kinematics import inverse_kinematics_of
from pneuvib.machine.design_parameters import NAMES
from pneuvib.optimisation.leg_constraints import closed_length, leg_layout_values, spring_ranges
from pneuvib.pneumatics.actuator_supply import max_force

STROKE_CONTACT = 1e-6  # [m]: a stroke this close to its limit presses against it
MARGIN_CONTACT = 1e-6  # a resonance margin's g this close to 0 presses against it


class DesignConstraint:
    """lower ≤ g(y, s) ≤ upper, one part of a design problem.

    Attributes:
        name: What it holds, e.g. "strokes".
        lower, upper: Its bounds, as long as g.
    """

    name = ""

    def __init__(self, problem):
        self.problem = problem

    def g(self, y, s):
        """Its value at the NLP's unknowns (CasADi expression)."""
        raise NotImplementedError

    def limiting(self, result, designed) -> list[str]:
        """What it holds at ``result`` (a design result, its machine ``designed``), in words; empty
        where the result does not press against it."""
        return []


class Collocation(DesignConstraint):
    """The periodic orbit's collocation residual at zero: the orbit is the design's steady state."""

    name = "collocation"

    def __init__(self, problem):
        super().__init__(problem)
        self.lower = self.upper = np.zeros(problem.orbit.state_size)

    def g(self, y, s):
        return self.problem.collocation(y, s)


class StrokeLimits(DesignConstraint):
    """Every leg's stroke within ``stroke_limits`` at every collocation phase [m]."""

    name = "strokes"

    def __init__(self, problem):
        super().__init__(problem)
        limits, count = problem.machine.stroke_limits, problem.samples * problem.orbit.n_legs
        self.lower, self.upper = np.full(count, limits.shortest), np.full(count, limits.longest)

    def g(self, y, s):
        return self.problem.strokes(y, s)

    def limiting(self, result, designed):
        limits, found = self.problem.machine.stroke_limits, []
        for index, leg in enumerate(self.problem.machine.legs):
            strokes = result.steady_state.strokes[:, index]
            if strokes.max() > limits.longest - STROKE_CONTACT:
                found.append(f"{leg.name} at its longest stroke ({limits.longest * 1e3:+.1f} mm, stroke_limits.longest)")
            if strokes.min() < limits.shortest + STROKE_CONTACT:
                found.append(f"{leg.name} at its shortest stroke ({limits.shortest * 1e3:+.1f} mm, stroke_limits.shortest)")
        return found


class SupplyLimit(DesignConstraint):
    """p_supply A − 2 F0 ≥ 0 for each actuator [N]: the supply carries its drive (when the supply or
    the actuators vary; otherwise F0's bound holds it)."""

    name = "supply"

    def __init__(self, problem):
        super().__init__(problem)
        count = sum(leg.is_actuator for leg in problem.machine.legs)
        self.lower, self.upper = np.zeros(count), np.full(count, np.inf)

    def g(self, y, s):
        return self.problem.supply_margins(s)

    def limiting(self, result, designed):
        found = []
        for leg in designed.legs:
            if leg.is_actuator:
                force = leg.force_amplitude if leg.force_amplitude is not None else designed.drive.force_amplitude
                if 2.0 * force > max_force(designed, leg) * (1.0 - 1e-4):
                    found.append(
                        f"{leg.name}'s supply: 2 F0 = {2 * force:.1f} N = p_supply A at "
                        f"{designed.pneumatics.supply_pressure / 1e5:.3g} bar gauge on Ø{leg.bore * 1e3:.1f} mm"
                    )
        return found


class SpringReach(DesignConstraint):
    """k within the stiffness each following spring's charge reaches at its (varied) bore [N/m]."""

    name = "spring_reach"

    def __init__(self, problem):
        super().__init__(problem)
        count = 2 * len(problem.following_legs)
        self.lower, self.upper = np.zeros(count), np.full(count, np.inf)

    def g(self, y, s):
        ranges = self.problem.spring_ranges(self.problem.machine_values(s))
        stiffness = self.problem.parameters(s)[NAMES.index("stiffness")]
        return casadi.vertcat(stiffness - ranges[0::2], ranges[1::2] - stiffness)

    def limiting(self, result, designed):
        legs, stiffness, found = self.problem.following_legs, result.design["stiffness"], []
        for name, (low, high) in zip(legs, spring_ranges(designed, legs).reshape(-1, 2)):
            for edge, word in ((low, "lowest"), (high, "highest")):
                if abs(stiffness - edge) < 1e-6 * edge:
                    found.append(f"{name}'s spring at the {word} stiffness its charge reaches at its bore ({edge / 1e3:.1f} N/mm)")
        return found


class LegLayout(DesignConstraint):
    """Every leg's inclination from the horizontal at the reference pose within the stated range
    [rad], and its spare length beyond its cylinder's closed length ≥ 0 [m] (when the layout varies)."""

    name = "leg_layout"

    def __init__(self, problem):
        super().__init__(problem)
        legs, (low, high) = len(problem.machine.legs), problem.inclination_range
        self.lower = np.r_[np.full(legs, low), np.zeros(legs)]
        self.upper = np.r_[np.full(legs, high), np.full(legs, np.inf)]

    def g(self, y, s):
        return self.problem.layout_constraints(self.problem.machine_values(s))

    def limiting(self, result, designed):
        low, high = self.problem.inclination_range
        inclinations, spare = leg_layout_values(designed)
        found = []
        for leg, angle, length in zip(designed.legs, inclinations, spare):
            for edge in (low, high):
                if abs(angle - edge) < 1e-6:
                    found.append(
                        f"{leg.name}'s inclination at {math.degrees(edge):.1f} deg (the stated range "
                        f"{math.degrees(low):g} to {math.degrees(high):g} deg)"
                    )
            if length < 1e-6:
                found.append(
                    f"{leg.name} at its cylinder's closed length ({closed_length(designed, leg.bore) * 1e3:.0f} mm, "
                    "the stated dead length 0.09 m + 2 × bore plus the stroke)"
                )
        return found


class ConditionNumber(DesignConstraint):
    """The leg-rate Jacobian's condition number at every collocation phase below the stated bound
    (when the layout varies)."""

    name = "condition_number"

    def __init__(self, problem):
        super().__init__(problem)
        self.lower, self.upper = np.zeros(problem.samples), np.full(problem.samples, problem.max_condition)

    def g(self, y, s):
        n = self.problem.orbit.coordinates
        return self.problem.condition_numbers(y[: n * self.problem.samples], self.problem.machine_values(s))

    def limiting(self, result, designed):
        bound = self.problem.max_condition
        if float(inverse_kinematics_of(designed).condition(result.steady_state.samples).max()) > bound * (1.0 - 1e-6):
            return [f"the leg-rate Jacobian's condition number at its bound {bound:g}"]
        return []


class ResonanceMargin(DesignConstraint):
    """(ω / ω_i − 1)² − m² ≥ 0 for every natural frequency ω_i: the drive a margin m from each
    (:mod:`pneuvib.optimisation.resonance_margin`)."""

    name = "resonance_margin"

    def __init__(self, problem):
        super().__init__(problem)
        n = problem.orbit.coordinates
        self.lower, self.upper = np.zeros(n), np.full(n, np.inf)

    def g(self, y, s):
        problem = self.problem
        inputs = [problem.parameters(s)] + ([problem.machine_values(s)] if problem.machine_variables else [])
        return problem.resonance_margins(*inputs)

    def limiting(self, result, designed):
        problem = self.problem
        values = np.array([result.design[name] for name in problem.machine_variables]) if problem.machine_variables else None
        margins = problem.resonance_margins.margins(result.steady_state.parameters, values)[0]
        if np.nanmin(margins) < MARGIN_CONTACT:
            return [f"the resonance margin: the drive {problem.resonance_margin:.0%} from a natural frequency (resonance_margin)"]
        return []


class MeanTilt(DesignConstraint):
    """The platform's mean tilt over the orbit (about −y, positive lifting the +x end) at the stated
    working angle [rad]."""

    name = "tilt"

    def __init__(self, problem):
        super().__init__(problem)
        if problem.orbit.dynamics.chart.tilt_axis[0] is None:
            raise InputError("tilt", problem.tilt, "no working angle on a machine that holds its tilt (ry)")
        self.lower = self.upper = np.zeros(1)

    def g(self, y, s):
        problem = self.problem
        n, m = problem.orbit.coordinates, problem.samples
        axis, sign = problem.orbit.dynamics.chart.tilt_axis
        return sign * casadi.sum1(y[axis : n * m : n]) / m - problem.tilt


class GoalConstraint(DesignConstraint):
    """A problem's own constraint lower ≤ g(y, s) ≤ upper (a target held, a throw window, a
    conveying direction); its problem names what it holds.

    Args:
        name: What it holds.
        function: g(y, s) → CasADi expression.
        lower, upper: Its bounds.
    """

    def __init__(self, name: str, function: Callable, lower, upper):
        self.name, self.function = name, function
        self.lower, self.upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)

    def g(self, y, s):
        return self.function(y, s)
