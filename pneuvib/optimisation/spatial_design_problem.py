"""Designing a spatial machine's drive and supports on its periodic steady state (CasADi + IPOPT).

The unknowns are the periodic orbit's poses Y at the collocation phases (the six coordinates y =
(x, y, z, rotation vector), world frame z up; :mod:`pneuvib.steady_state.periodic_orbit`)
and the design values varied, each scaled by its nominal value: the drive's F0, the actuators'
phase offset Δφ and the supports' k by default (any of p = (F0, Δφ, k, c, ω)). The collocation's
residual (the generalised force per kilogram that the orbit lacks) is an equality constraint, so
IPOPT moves the design and its orbit together, with the residual's exact Jacobian (CasADi's AD
through the compiled reduced dynamics mapped over the phases). The problem, as the planar paper
problem: maximise the CM's first-harmonic amplitude along a world axis (``xa``, ``ya``, ``za``) or
the CM ellipse's major semi-axis (``a``: the larger singular value of [Re c, −Im c], c the CM's
complex amplitudes) within a box of ±``bounds`` around nominal; and, unlike it, every leg's stroke
within the stroke limits at every phase, and the drive a resonance margin from every natural
frequency (10 % by default: :mod:`pneuvib.optimisation.resonance_margin`). It starts from the
nominal design's periodic orbit; the optimum's orbit is confirmed by Newton's method on its own
(:func:`~pneuvib.steady_state.methods.steady_state_of`). A failed solve returns its last iterate with IPOPT's status.
"""

from __future__ import annotations

import time as clock
from dataclasses import dataclass
from typing import Optional, Sequence

import casadi
import numpy as np

from pneuvib.exceptions import InvalidParameterError
from pneuvib.interruption import interruptible
from pneuvib.machine.design_parameters import NAMES, DesignParameters, with_design
from pneuvib.machine.spatial_machine import SpatialMachine
from pneuvib.optimisation.resonance_margin import RESONANCE_MARGIN, ResonanceMargins, checked_margin
from pneuvib.steady_state.periodic_orbit import IPOPT_OPTIONS
from pneuvib.steady_state.methods import steady_state_of
from pneuvib.steady_state.steady_motion import SteadyState

SPATIAL_OBJECTIVES = ("xa", "ya", "za", "a")
DEFAULT_VARIABLES = ("force_amplitude", "phase_offset", "stiffness")


@dataclass(frozen=True)
class SpatialDesignResult:
    """The outcome of a spatial design problem (also when IPOPT failed: its last iterate).

    Attributes:
        objective_name: What was maximised (``SPATIAL_OBJECTIVES``).
        objective: Its value at the optimum [m].
        nominal_objective: Its value at the nominal design [m].
        parameters: The optimum's p = (F0 [N], Δφ [rad], k [N/m], c [N s/m], ω [rad/s]).
        variables: The design values varied (names of p).
        lower, upper: Their bounds, in p's units.
        active: The bounds the optimum presses on, as "name=lower" or "name=upper".
        strokes_active: Some leg's stroke is at its limit at the optimum.
        steady_state: The optimum's periodic orbit, confirmed by Newton's method on its own.
        status: IPOPT's return status.
        success: IPOPT converged.
        iterations: IPOPT iterations.
        wall_s: Wall time [s].
    """

    objective_name: str
    objective: float
    nominal_objective: float
    parameters: np.ndarray
    variables: tuple
    lower: np.ndarray
    upper: np.ndarray
    active: tuple
    strokes_active: bool
    steady_state: Optional[SteadyState]
    status: str
    success: bool
    iterations: int
    wall_s: float

    def as_dict(self) -> dict:
        """The JSON of ``optimize --json`` on a spatial machine (SI units, radians)."""
        return {
            "problem": "paper",
            "objective_name": self.objective_name,
            "objective": self.objective,
            "nominal_objective": self.nominal_objective,
            "design": dict(zip(NAMES, map(float, self.parameters))),
            "variables": list(self.variables),
            "bounds": {name: [float(lo), float(hi)] for name, lo, hi in zip(self.variables, self.lower, self.upper)},
            "active_bounds": list(self.active),
            "strokes_active": self.strokes_active,
            "steady_state": None if self.steady_state is None else self.steady_state.as_dict(),
            "status": self.status,
            "success": self.success,
            "iterations": self.iterations,
            "wall_s": self.wall_s,
        }


class SpatialDesignProblem:
    """The paper problem on a spatial machine (see the module's notes).

    Args:
        machine: The spatial machine (linear or gas springs, the ideal drive).
        variables: Names of p to vary (``NAMES``); default F0, Δφ and k.
        bounds: The box's relative half-width around nominal, in (0, 1).
        resonance_margin: The drive at least this fraction of each natural frequency away from it
            (:mod:`pneuvib.optimisation.resonance_margin`); 0 leaves it free.
        solver_options: Passed straight to ``casadi.nlpsol(..., "ipopt", ...)`` on top of the defaults.

    Raises:
        InvalidParameterError: An unknown variable, bounds outside (0, 1), or a machine the compiled
            dynamics do not take.
    """

    def __init__(
        self,
        machine: SpatialMachine,
        *,
        variables: Sequence[str] = DEFAULT_VARIABLES,
        bounds: float = 0.3,
        resonance_margin: float = RESONANCE_MARGIN,
        solver_options: Optional[dict] = None,
    ):
        from pneuvib.linear.linear_model import LinearModel
        from pneuvib.steady_state.periodic_orbit import DEFAULT_HARMONICS, PeriodicOrbit

        unknown = [name for name in variables if name not in NAMES]
        if unknown or not variables:
            raise InvalidParameterError("variables", unknown[0] if unknown else list(variables), "some of " + ", ".join(NAMES))
        if not 0.0 < bounds < 1.0:
            raise InvalidParameterError("bounds", bounds, "a relative half-width in (0, 1), e.g. 0.3 for ±30 %")
        self.machine, self.variables, self.bounds = machine, tuple(variables), float(bounds)
        self.linear = LinearModel(machine)
        self.collocation = PeriodicOrbit(machine, harmonics=DEFAULT_HARMONICS, dynamics=self.linear.dynamics)
        self.nominal = self.linear.parameters
        self.indices = [NAMES.index(name) for name in self.variables]
        for name, index in zip(self.variables, self.indices):
            if self.nominal[index] == 0.0:
                raise InvalidParameterError("variables", name, "a design value whose nominal is not 0 (the box is relative to it)")
        self.solver_options = {**IPOPT_OPTIONS, "ipopt.bound_relax_factor": 0.0, **(solver_options or {})}
        margin = checked_margin(resonance_margin)
        self.resonance_margins = ResonanceMargins(self.linear.dynamics, margin) if margin > 0.0 else None
        m, n = self.collocation.samples, self.collocation.coordinates
        poses, scaled = casadi.MX.sym("Y", m * n), casadi.MX.sym("s", len(self.indices))
        design = casadi.MX(casadi.DM(self.nominal))
        for k, index in enumerate(self.indices):
            design[index] = self.nominal[index] * scaled[k]
        p = casadi.MX.sym("p", 5)
        self.residual = casadi.Function(
            "spatial_collocation", [poses, p], [self.collocation.collocation(poses, p)], ["Y", "p"], ["residual"]
        )
        self.strokes = casadi.Function("spatial_strokes", [poses], [self._strokes(poses)], ["Y"], ["strokes"])
        self.amplitudes = casadi.Function("cm_amplitudes", [poses], [self._objectives(poses)], ["Y"], ["xa_ya_za_a"])
        self._poses, self._unknowns, self._design = poses, casadi.vertcat(poses, scaled), design

    def _strokes(self, poses):
        """Every leg's stroke at every phase [m], phase-major (MX)."""
        return self.collocation.strokes(poses)

    def _objectives(self, poses):
        """(|c_x|, |c_y|, |c_z|, a) of the CM's first harmonics c = (2/M) Σ y_j e^{−iθ_j} (MX)."""
        m, n, theta = self.collocation.samples, self.collocation.coordinates, self.collocation.theta
        cm = casadi.reshape(poses, n, m)[:3, :]
        real, imaginary = 2.0 / m * cm @ np.cos(theta), -2.0 / m * cm @ np.sin(theta)
        xyz = casadi.sqrt(real**2 + imaginary**2)
        gram = casadi.horzcat(real, -imaginary).T @ casadi.horzcat(real, -imaginary)  # MᵀM of M = [Re c, −Im c]
        trace, determinant = gram[0, 0] + gram[1, 1], gram[0, 0] * gram[1, 1] - gram[0, 1] ** 2
        major = casadi.sqrt(0.5 * (trace + casadi.sqrt(trace**2 - 4.0 * determinant)))
        return casadi.vertcat(xyz, major)

    def solve(self, objective: str = "xa") -> SpatialDesignResult:
        """Maximise ``objective`` (one of ``SPATIAL_OBJECTIVES``) within the box and the strokes.

        Raises:
            InvalidParameterError: An unknown objective.
            PeriodicOrbitError: The nominal design's orbit is not found (to start from).
        """
        if objective not in SPATIAL_OBJECTIVES:
            raise InvalidParameterError("objective", objective, "one of " + ", ".join(SPATIAL_OBJECTIVES))
        start = clock.perf_counter()
        which = SPATIAL_OBJECTIVES.index(objective)
        orbit = self.collocation.solve(self.nominal, sensitivities=False)
        if not orbit.success:
            from pneuvib.exceptions import PeriodicOrbitError

            raise PeriodicOrbitError(orbit.iterations, orbit.residual, orbit.status)
        nominal_value = float(self.amplitudes(orbit.samples.ravel())[which])
        poses = self._poses
        limits = self.machine.stroke_limits
        count = self.collocation.samples * len(self.machine.legs)
        margins = [] if self.resonance_margins is None else [self.resonance_margins(self._design)]
        problem = {
            "x": self._unknowns,
            "f": -self.amplitudes(poses)[which] / nominal_value,
            "g": casadi.vertcat(self.residual(poses, self._design), self.strokes(poses), *margins),
        }
        solver = casadi.nlpsol("spatial_design", "ipopt", problem, self.solver_options)
        size = orbit.samples.size
        lower_x = np.r_[np.full(size, -np.inf), np.full(len(self.indices), 1.0 - self.bounds)]
        upper_x = np.r_[np.full(size, np.inf), np.full(len(self.indices), 1.0 + self.bounds)]
        residuals = self.collocation.samples * self.collocation.coordinates
        modes = len(margins) * self.collocation.coordinates
        lower_g = np.r_[np.zeros(residuals), np.full(count, limits.shortest), np.zeros(modes)]
        upper_g = np.r_[np.zeros(residuals), np.full(count, limits.longest), np.full(modes, np.inf)]
        with interruptible():  # an interrupt that IPOPT's callback caught is raised here
            solution = solver(
                x0=np.r_[orbit.samples.ravel(), np.ones(len(self.indices))], lbx=lower_x, ubx=upper_x, lbg=lower_g, ubg=upper_g
            )
        stats = solver.stats()
        unknowns = np.asarray(solution["x"]).ravel()
        scaled = unknowns[size:]
        parameters = self.nominal.copy()
        parameters[self.indices] = self.nominal[self.indices] * scaled
        nominal_values = self.nominal[self.indices]
        lower, upper = np.sort([nominal_values * (1 - self.bounds), nominal_values * (1 + self.bounds)], axis=0)
        active = tuple(
            [
                f"{name}={side}"
                for name, value in zip(self.variables, scaled)
                for side, bound in (("lower", 1 - self.bounds), ("upper", 1 + self.bounds))
                if abs(value - bound) < 1e-6
            ]
        )
        strokes = np.asarray(self.strokes(unknowns[:size])).ravel()
        strokes_active = bool(np.any(strokes > limits.longest - 1e-7) or np.any(strokes < limits.shortest + 1e-7))
        success = bool(stats["success"])
        steady = steady_state_of(with_design(self.machine, DesignParameters.from_vector(parameters)), "periodic") if success else None
        return SpatialDesignResult(
            objective_name=objective,
            objective=float(self.amplitudes(unknowns[:size])[which]),
            nominal_objective=nominal_value,
            parameters=parameters,
            variables=self.variables,
            lower=lower,
            upper=upper,
            active=active,
            strokes_active=strokes_active,
            steady_state=steady,
            status=str(stats["return_status"]),
            success=success,
            iterations=int(stats.get("iter_count", 0)),
            wall_s=clock.perf_counter() - start,
        )
