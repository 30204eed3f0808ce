"""The reduced dynamics as CasADi SX expressions, compiled and exact, for planar and spatial machines.

In n coordinates y (the platform's (x, z, γ), or (x, y, z, rotation vector)), from the machine's
closed-form chart q(y), v = Q ẏ, b = Q̇ ẏ (:mod:`pneuvib.model.pose_chart`,
:mod:`pneuvib.model.spatial_pose_chart`), Pinocchio's inverse dynamics as SX
(:mod:`pneuvib.model.symbolic_inverse_dynamics`) and the one leg-force law
(:meth:`~pneuvib.forces.leg_force_law.LegForceLaw.symbolic_forces`):

    r(ÿ) = Qᵀ (RNEA(q, v, Q ÿ + b) − τ),   M_r = ∂r/∂ÿ,   ÿ = −M_r⁻¹ r(0).

Their Jacobians come from CasADi's algorithmic differentiation, they embed in CasADi problems as
SX, and CasADi's integrators and maps run them in C. They cover the linear springs and the ideal
drive; gas springs and the valve-fed chamber drive are refused (their laws are numerical).
"""

from __future__ import annotations

import functools

import casadi

from pneuvib.machine.design_parameters import OMEGA
from pneuvib.model.symbolic_inverse_dynamics import SymbolicInverseDynamics


class CompiledFunctions:
    """The compiled SX Functions of a machine's reduced dynamics, built once per dynamics object
    (mixed into :class:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics` and
    :class:`~pneuvib.dynamics.spatial_reduced_dynamics.SpatialReducedDynamics`, which give what
    :class:`ReducedExpressions` takes)."""

    @functools.cached_property
    def expressions(self) -> "ReducedExpressions":
        """The machine's SX expressions (:class:`ReducedExpressions`), built once for every Function below."""
        return ReducedExpressions(self)

    @functools.cached_property
    def function(self) -> casadi.Function:
        """'machine_dynamics' (x [2n], t, p [5]) → ẋ [2n] (:func:`reduced_dynamics_function`)."""
        return reduced_dynamics_function(self)

    @functools.cached_property
    def inverse_dynamics(self) -> casadi.Function:
        """'reduced_inverse_dynamics' (x [2n], acceleration [n], t, p [5]) → the generalised force
        Qᵀ (RNEA(q, v, Q ÿ + b) − τ) [N, N m] that the motion x, ÿ lacks, zero on a solution
        (:attr:`ReducedExpressions.inverse_residual`): no mass matrix to invert, so far smaller than
        :attr:`function` for collocation."""
        e = self.expressions
        return casadi.Function(
            "reduced_inverse_dynamics",
            [e.state, e.trial, e.time, e.parameters],
            e.driven(e.inverse_residual),
            ["x", "acceleration", "t", "p"],
            ["residual"],
        )

    @functools.cached_property
    def inverse_dynamics_jacobians(self) -> casadi.Function:
        """'reduced_inverse_dynamics_jacobians' (x [2n], acceleration [n], t, p [5]) → (the residual of
        :attr:`inverse_dynamics` [n], its Jacobians by x [n×2n] and by the acceleration [n×n], the
        latter the reduced mass M_r), dense."""
        state, acceleration, time, parameters = (
            casadi.SX.sym(name, *size)
            for name, size in (("x", (2 * self.coordinates, 1)), ("acceleration", (self.coordinates, 1)), ("t", (1, 1)), ("p", (5, 1)))
        )
        residual = self.inverse_dynamics(state, acceleration, time, parameters)
        outputs = [
            casadi.densify(output) for output in (residual, casadi.jacobian(residual, state), casadi.jacobian(residual, acceleration))
        ]
        return casadi.Function(
            "reduced_inverse_dynamics_jacobians",
            [state, acceleration, time, parameters],
            outputs,
            ["x", "acceleration", "t", "p"],
            ["residual", "d_x", "d_acceleration"],
        )

    _PARAMETRIC: dict = {}  # structure → its parametric rest Functions, shared by the machines of that structure

    @functools.cached_property
    def rest(self) -> tuple[casadi.Function, casadi.Function]:
        """'rest_residual' and 'rest_linearisation' of (pose [n], p [5]) (:func:`rest_functions`)."""
        return rest_functions(self)

    @property
    def parametric_rest(self) -> tuple[casadi.Function, casadi.Function]:
        """The rest Functions of (pose [n], p [5], machine [the machine's values]) that every machine
        of this one's ``structure`` shares (:func:`rest_functions` with ``parametric``), built once
        per structure."""
        if self.structure not in CompiledFunctions._PARAMETRIC:
            CompiledFunctions._PARAMETRIC[self.structure] = rest_functions(self, parametric=True)
        return CompiledFunctions._PARAMETRIC[self.structure]


def reduced_dynamics_function(dynamics) -> casadi.Function:
    """'machine_dynamics' (x [2n], t, p [5]) → ẋ [2n] of any machine's reduced dynamics (``dynamics``
    as for :class:`ReducedExpressions`)."""
    e = dynamics.expressions
    n = dynamics.coordinates
    return casadi.Function(
        "machine_dynamics",
        [e.state, e.time, e.parameters],
        [casadi.vertcat(e.state[n:], *e.driven(e.acceleration))],
        ["x", "t", "p"],
        ["xdot"],
    )


class ReducedExpressions:
    """The reduced dynamics' SX expressions in n coordinates, of the symbols ``state`` (2n),
    ``time``, ``parameters`` (5), ``waves`` (the actuators' drive waves, n_a: :meth:`driven` sets
    them to sin(ωt − φ)) and the trial acceleration ``trial`` (n), on which only the base wrench
    and the inverse residual depend;
    with ``parametric``, also of ``machine_values``: the machine's own numbers (the chart's geometry,
    the tree's placements and inertias, the force law's constants), so that one expression serves
    every machine of a structure (``dynamics.structure``, :meth:`ReducedMachineDynamics.machine_values`;
    planar charts only, whose geometry is an input).

    ``dynamics`` gives the machine's chart (``chart.expressions(pose, rate)`` → q, Q, v, b), its
    ``coordinates`` n (3 planar, 6 spatial), ``slide_q``, ``slide_v``, ``law``, ``model`` and ``nv``:
    :class:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics`, or :class:`~pneuvib.dynamics.spatial_reduced_dynamics.SpatialReducedDynamics`.

    Attributes:
        acceleration: ÿ (n,).
        residual: r = Qᵀ (RNEA(q, v, b) − τ), so that M_r ÿ + r = 0 (n,).
        inverse_residual: Qᵀ (RNEA(q, v, Q ÿ + b) − τ) at the trial ÿ = ``trial``, zero on the
            motion: the reduced inverse dynamics (n,).
        reduced_mass: M_r = Qᵀ M Q (n, n).
        strokes: The legs' strokes (legs,) [m].
        lags: Each actuator's drive phase φ [rad] (n_a,).
        base_wrench: The wrench the base puts into the machine (force, moment: world axes, about
            the world origin) at the pose, rate and the trial acceleration (6,).
    """

    def __init__(self, dynamics, *, parametric: bool = False):
        self.dynamics = dynamics
        n = dynamics.coordinates
        self.state, self.time, self.parameters = casadi.SX.sym("x", 2 * n), casadi.SX.sym("t"), casadi.SX.sym("p", 5)
        self.waves = casadi.SX.sym("waves", len(dynamics.law.actuators))
        self.trial = casadi.SX.sym("acceleration", n)
        pose, rate = self.state[:n], self.state[n:]
        inverse_dynamics = SymbolicInverseDynamics(dynamics.model, parametric=parametric)
        chart, constants = None, None
        if parametric:  # the machine's numbers as one input: the chart's geometry, the tree's entries, the law's constants
            sizes = (len(dynamics.chart.geometry), inverse_dynamics.parameters.numel(), len(dynamics.law.constants()))
            chart, constants = casadi.SX.sym("geometry", sizes[0]), casadi.SX.sym("law", sizes[2])
            self.machine_values = casadi.vertcat(chart, inverse_dynamics.parameters, constants)
        q, tangent, velocity, bias = dynamics.chart.expressions(pose, rate, chart) if parametric else dynamics.chart.expressions(pose, rate)
        self.strokes = casadi.vertcat(*(q[i] for i in dynamics.slide_q))
        stroke_rates = casadi.vertcat(*(velocity[i] for i in dynamics.slide_v))
        forces = dynamics.law.symbolic_forces(self.strokes, stroke_rates, self.parameters, self.waves, constants)
        self.lags = casadi.vertcat(*dynamics.law.symbolic_lags(self.parameters, constants))
        tau = casadi.SX.zeros(dynamics.nv)
        for leg, slide in enumerate(dynamics.slide_v):
            tau[int(slide)] = forces[leg]
        inverse_dynamics, base_wrench = inverse_dynamics.with_base_wrench(q, velocity, tangent @ self.trial + bias)
        residual = tangent.T @ (inverse_dynamics - tau)  # affine in the trial ÿ
        self.inverse_residual = residual
        self.reduced_mass = casadi.jacobian(residual, self.trial)
        self.residual = casadi.substitute(residual, self.trial, casadi.SX.zeros(n))
        self.acceleration = -casadi.solve(self.reduced_mass, self.residual)
        self.base_wrench = base_wrench

    def driven(self, *expressions) -> list:
        """``expressions`` under the drive: each actuator's wave set to sin(ωt − φ) (ω = p[4], φ = ``lags``)."""
        waves = casadi.sin(self.parameters[OMEGA] * self.time - self.lags)
        return casadi.substitute(list(expressions), [self.waves], [waves])


def rest_functions(dynamics, *, parametric: bool = False) -> tuple[casadi.Function, casadi.Function]:
    """Two SX Functions of (pose [n], p [5]) at rest under the mean drive force (ẏ = 0, every drive
    wave 0), for the linear models' static equilibria and linearisations (``dynamics`` as for
    :class:`ReducedExpressions`); with ``parametric``, of (pose, p, machine [the machine's values])
    for every machine of the dynamics' structure:

    * 'rest_residual' → (r [n], ∂r/∂y [n×n]): Newton's residual and Jacobian;
    * 'rest_linearisation' → (r, ∂r/∂y, ∂r/∂ẏ, M_r, ∂r/∂waves [n×n_a], strokes [legs],
      ∂strokes/∂y [legs×n], the base wrench W [6] at rest and its Jacobians by the pose, the
      rate and the acceleration [6×n each], the real and imaginary parts of the drive's complex
      first-harmonic force F = −(∂r/∂waves) e, e_j = −i e^{−iφ_j} [n each]). At r = 0, K = ∂r/∂y
      and C = ∂r/∂ẏ.

    Raises:
        InvalidParameterError: The chamber drive (see :meth:`~pneuvib.forces.leg_force_law.LegForceLaw.symbolic_forces`).
    """
    e = ReducedExpressions(dynamics, parametric=True) if parametric else dynamics.expressions
    n = dynamics.coordinates
    pose = casadi.SX.sym("pose", n)
    symbols = [e.state, e.waves, e.trial, e.time]
    rest = [casadi.vertcat(pose, casadi.SX.zeros(n)), casadi.SX.zeros(e.waves.numel()), casadi.SX.zeros(n), casadi.SX(0.0)]

    def at_rest(*expressions):
        return casadi.substitute(list(expressions), symbols, rest)

    by_state = casadi.jacobian(e.residual, e.state)
    wrench_by_state = casadi.jacobian(e.base_wrench, e.state)
    by_wave = casadi.jacobian(e.residual, e.waves)
    outputs = at_rest(
        e.residual,
        by_state[:, :n],
        by_state[:, n:],
        e.reduced_mass,
        by_wave,
        e.strokes,
        casadi.jacobian(e.strokes, e.state)[:, :n],
        e.base_wrench,
        wrench_by_state[:, :n],
        wrench_by_state[:, n:],
        casadi.jacobian(e.base_wrench, e.trial),
        by_wave @ casadi.sin(e.lags),
        by_wave @ casadi.cos(e.lags),
    )  # −(∂r/∂w) e = (∂r/∂w)(sin φ + i cos φ)
    outputs = [casadi.densify(output) for output in outputs]  # dense, so that batched calls can write into plain arrays
    inputs, names = [pose, e.parameters], ["pose", "p"]
    if parametric:
        inputs, names = [*inputs, e.machine_values], [*names, "machine"]
    newton = casadi.Function("rest_residual", inputs, outputs[:2], names, ["residual", "d_pose"])
    linearisation = casadi.Function(
        "rest_linearisation",
        inputs,
        outputs,
        names,
        [
            "residual",
            "d_pose",
            "d_rate",
            "reduced_mass",
            "d_wave",
            "strokes",
            "d_strokes",
            "wrench",
            "wrench_d_pose",
            "wrench_d_rate",
            "wrench_d_acceleration",
            "drive_real",
            "drive_imaginary",
        ],
    )
    return newton, linearisation
