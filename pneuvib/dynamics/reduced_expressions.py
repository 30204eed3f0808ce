"""The reduced dynamics as CasADi SX expressions, compiled and exact, for planar and spatial machines.

In n coordinates y (the platform's (x, z, γ), or (x, y, z, rotation vector)), from the machine's
closed-form chart q(y), v = Q ẏ, b = Q̇ ẏ (:mod:`pneuvib.model.pose_chart`,
:mod:`pneuvib.model.spatial_pose_chart`), Pinocchio's inverse dynamics as SX
(:mod:`pneuvib.model.symbolic_inverse_dynamics`) and the one leg-force law
(:meth:`~pneuvib.forces.leg_force_law.LegForceLaw.symbolic_forces`):

    r(ÿ) = Qᵀ (RNEA(q, v, Q ÿ + b) − τ),   M_r = ∂r/∂ÿ,   ÿ = −M_r⁻¹ r(0).

With the valve-fed chamber drive the chambers' pressures w (one per actuator [Pa abs]) are states
beside (y, ẏ), with ẇ from the same law. Their Jacobians come from CasADi's algorithmic
differentiation, they embed in CasADi problems as SX, and CasADi's integrators and maps run them
in C, for every spring and drive model.
"""

from __future__ import annotations

import functools
import json

import casadi
import numpy as np

from pneuvib.machine.design_parameters import FORCE_AMPLITUDE, OMEGA, STIFFNESS, nominal_vector
from pneuvib.model.symbolic_inverse_dynamics import SymbolicInverseDynamics


class CompiledFunctions:
    """The compiled SX Functions of a machine's reduced dynamics, built once per dynamics object
    (mixed into :class:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics`, which
    gives what :class:`ReducedExpressions` takes), and kept on disk by the machine's values
    (:func:`~pneuvib.dynamics.function_store.stored`), so that a later process reads them back."""

    def _stored(self, name: str, build):
        from pneuvib.dynamics.function_store import stored

        return stored(name, self._store_key, build)

    @functools.cached_property
    def _store_key(self) -> str:
        """What this machine's Functions are built from besides the code: its chart's kind and every value."""
        return json.dumps({"chart": type(self.chart).__name__, "machine": self.machine.to_dict()}, sort_keys=True, default=repr)

    @functools.cached_property
    def expressions(self) -> "ReducedExpressions":
        """The machine's SX expressions (:class:`ReducedExpressions`), built once for every Function below."""
        return ReducedExpressions(self)

    @functools.cached_property
    def function(self) -> casadi.Function:
        """'machine_dynamics' (x [2n + a], t, p [5]) → ẋ [2n + a] (:func:`reduced_dynamics_function`)."""
        return self._stored("machine_dynamics", lambda: reduced_dynamics_function(self))

    @functools.cached_property
    def inverse_dynamics(self) -> casadi.Function:
        """'reduced_inverse_dynamics' (x [2n + a], acceleration [n], t, p [5]) → (the generalised force
        Qᵀ (RNEA(q, v, Q ÿ + b) − τ) [N, N m] that the motion x, ÿ lacks, zero on a solution
        (:attr:`ReducedExpressions.inverse_residual`), and the chambers' ẇ [Pa/s] (a)): no mass
        matrix to invert, so far smaller than :attr:`function` for collocation."""

        def build():
            e = self.expressions
            return casadi.Function(
                "reduced_inverse_dynamics",
                [e.state, e.trial, e.time, e.parameters],
                e.driven(e.inverse_residual, e.auxiliary_rate),
                ["x", "acceleration", "t", "p"],
                ["residual", "auxiliary_rate"],
            )

        return self._stored("reduced_inverse_dynamics", build)

    @functools.cached_property
    def stroke_function(self) -> casadi.Function:
        """'strokes' (pose [n]) → the legs' strokes [m] (the chart's, in closed form)."""
        pose = casadi.SX.sym("pose", self.coordinates)
        q = self.chart.expressions(pose, casadi.SX.zeros(self.coordinates))[0]
        return casadi.Function("strokes", [pose], [casadi.vertcat(*(q[int(i)] for i in self.slide_q))], ["pose"], ["strokes"])

    compiled_jacobians = False  # whether inverse_dynamics_jacobians was handed to compiled() (machine code where it compiles)

    def compile_jacobians(self) -> None:
        """Run :attr:`inverse_dynamics_jacobians` as machine code from now on (:func:`~pneuvib.compiled_function.compiled`)."""
        from pneuvib.compiled_function import compiled

        self.inverse_dynamics_jacobians = compiled(self.inverse_dynamics_jacobians)
        self.compiled_jacobians = True

    @functools.cached_property
    def inverse_dynamics_jacobians(self) -> casadi.Function:
        """'reduced_inverse_dynamics_jacobians' (x [2n + a], acceleration [n], t, p [5]) → (the residual
        of :attr:`inverse_dynamics` [n], its Jacobians by x [n×(2n + a)] and by the acceleration
        [n×n], the latter the reduced mass M_r; the chambers' ẇ [a] and its Jacobian by x
        [a×(2n + a)]), dense."""
        return self._stored("reduced_inverse_dynamics_jacobians", self._inverse_dynamics_jacobians)

    def _inverse_dynamics_jacobians(self) -> casadi.Function:
        state, acceleration, time, parameters = (
            casadi.SX.sym(name, *size)
            for name, size in (
                ("x", (2 * self.coordinates + self.law.auxiliary_size, 1)),
                ("acceleration", (self.coordinates, 1)),
                ("t", (1, 1)),
                ("p", (5, 1)),
            )
        )
        residual, auxiliary_rate = self.inverse_dynamics(state, acceleration, time, parameters)
        outputs = [
            casadi.densify(output)
            for output in (
                residual,
                casadi.jacobian(residual, state),
                casadi.jacobian(residual, acceleration),
                auxiliary_rate,
                casadi.jacobian(auxiliary_rate, state),
            )
        ]
        return casadi.Function(
            "reduced_inverse_dynamics_jacobians",
            [state, acceleration, time, parameters],
            outputs,
            ["x", "acceleration", "t", "p"],
            ["residual", "d_x", "d_acceleration", "auxiliary_rate", "auxiliary_d_x"],
        )

    @property
    def coordinates(self) -> int:
        """n, the platform's coordinates (the chart's)."""
        return len(self.chart.coordinates)

    @property
    def reference_pose(self):
        """The pose at which every stroke is zero (the chart's), shape (n,)."""
        return self.chart.reference_pose

    def at_reference_pose(self, parameters: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The rest residual r and ∂r/∂y at the reference pose (:func:`rest_functions`) for designs p (N, 5).

        Every stroke is zero there, where a gas spring charged for the design's k pushes with 0 and
        stiffens with that k, a leg with its own charge pushes with its fixed preload (0 unless its
        rod_pressure is set) and a chamber at rest pushes with F0, so both are affine in F0 and k
        (and free of Δφ, c and ω at rest): three evaluations give them for any design: Newton's
        first step for many designs at no cost a design. Shapes (N, n), (N, n, n).
        """
        parameters = np.atleast_2d(parameters)
        force, stiffness = parameters[:, FORCE_AMPLITUDE], parameters[:, STIFFNESS]
        return tuple(
            constant + np.multiply.outer(force, per_force) + np.multiply.outer(stiffness, per_stiffness)
            for constant, per_force, per_stiffness in self._reference_basis
        )

    @functools.cached_property
    def _reference_basis(self) -> list:
        """(constant, per N of F0, per N/m of k) of r and ∂r/∂y at rest at the reference pose."""
        basis = np.tile(nominal_vector(self.machine), (3, 1))
        basis[:, FORCE_AMPLITUDE], basis[:, STIFFNESS] = [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]  # p = 0, then F0 = 1 N, then k = 1 N/m
        n = self.coordinates
        residual, d_pose = (np.asarray(v) for v in self.rest[0].map(3)(np.tile(self.reference_pose, (3, 1)).T, basis.T))
        residual, d_pose = residual.T, d_pose.reshape(n, 3, n).transpose(1, 0, 2)
        return [(value[0], value[1] - value[0], value[2] - value[0]) for value in (residual, d_pose)]

    _PARAMETRIC: dict = {}  # (structure, what) → the parametric expressions and Functions the machines of that structure share

    @functools.cached_property
    def rest(self) -> tuple[casadi.Function, casadi.Function]:
        """'rest_residual' and 'rest_linearisation' of (pose [n], p [5]) (:func:`rest_functions`)."""
        return self._stored("rest", lambda: rest_functions(self))

    def _shared(self, what: str, build):
        key = (self.structure, what)
        if key not in CompiledFunctions._PARAMETRIC:
            CompiledFunctions._PARAMETRIC[key] = build()
        return CompiledFunctions._PARAMETRIC[key]

    @property
    def parametric_expressions(self) -> "ReducedExpressions":
        """The SX expressions of this machine's structure with its values as an input
        (:class:`ReducedExpressions` with ``parametric``), built once per structure."""
        return self._shared("expressions", lambda: ReducedExpressions(self, parametric=True))

    @property
    def parametric_rest(self) -> tuple[casadi.Function, casadi.Function]:
        """The rest Functions of (pose [n], p [5], machine [the machine's values]) that every machine
        of this one's ``structure`` shares (:func:`rest_functions` with ``parametric``), built once
        per structure."""
        return self._shared("rest", lambda: rest_functions(self, parametric=True))

    @property
    def parametric_inverse_dynamics(self) -> casadi.Function:
        """:attr:`inverse_dynamics` with the machine's values (:meth:`machine_values`) as a fifth input
        'machine', shared by the machines of this one's structure: exact derivatives by those values."""

        def build():
            e = self.parametric_expressions
            return casadi.Function(
                "reduced_inverse_dynamics_parametric",
                [e.state, e.trial, e.time, e.parameters, e.machine_values],
                e.driven(e.inverse_residual, e.auxiliary_rate),
                ["x", "acceleration", "t", "p", "machine"],
                ["residual", "auxiliary_rate"],
            )

        return self._shared("inverse_dynamics", build)

    @property
    def parametric_stroke_function(self) -> casadi.Function:
        """'strokes_parametric' (x [2n + a], machine) → the legs' strokes [m] at the pose x[:n], for
        the machines of this one's structure."""

        def build():
            e = self.parametric_expressions
            return casadi.Function("strokes_parametric", [e.state, e.machine_values], [e.strokes], ["x", "machine"], ["strokes"])

        return self._shared("strokes", build)


def reduced_dynamics_function(dynamics) -> casadi.Function:
    """'machine_dynamics' (x [2n + a], t, p [5]) → ẋ [2n + a] of any machine's reduced dynamics
    (``dynamics`` as for :class:`ReducedExpressions`): x = (y, ẏ, w), ẋ = (ẏ, ÿ, ẇ)."""
    e = dynamics.expressions
    n = dynamics.coordinates
    return casadi.Function(
        "machine_dynamics",
        [e.state, e.time, e.parameters],
        [casadi.vertcat(e.state[n : 2 * n], *e.driven(e.acceleration, e.auxiliary_rate))],
        ["x", "t", "p"],
        ["xdot"],
    )


class ReducedExpressions:
    """The reduced dynamics' SX expressions in n coordinates, of the symbols ``state`` (2n + a: the
    pose, its rate and the a chambers' pressures of a valve-fed drive),
    ``time``, ``parameters`` (5), ``waves`` (the actuators' drive waves, n_a: :meth:`driven` sets
    them to sin(ωt − φ)) and the trial acceleration ``trial`` (n), on which only the base wrench
    and the inverse residual depend;
    with ``parametric``, also of ``machine_values``: the machine's own numbers (the chart's geometry,
    the tree's placements and inertias, the force law's constants), so that one expression serves
    every machine of a structure (``dynamics.structure``, :meth:`ReducedMachineDynamics.machine_values`;
    planar charts only, whose geometry is an input).

    ``dynamics`` gives the machine's chart (``chart.expressions(pose, rate)`` → q, Q, v, b), its
    ``coordinates`` n (3 planar, 6 spatial), ``slide_q``, ``slide_v``, ``law``, ``model`` and ``nv``:
    :class:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics`.

    Attributes:
        acceleration: ÿ (n,).
        auxiliary_rate: ẇ, the chambers' pressure rates [Pa/s] (a,).
        rest_auxiliary: w at rest under the mean drive (valves shut) [Pa abs] (a,).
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
        n, a = dynamics.coordinates, dynamics.law.auxiliary_size
        self.state, self.time, self.parameters = casadi.SX.sym("x", 2 * n + a), casadi.SX.sym("t"), casadi.SX.sym("p", 5)
        self.waves = casadi.SX.sym("waves", len(dynamics.law.actuators))
        self.trial = casadi.SX.sym("acceleration", n)
        pose, rate, pressures = self.state[:n], self.state[n : 2 * n], self.state[2 * n :]
        inverse_dynamics = SymbolicInverseDynamics(dynamics.model, parametric=parametric)
        chart, constants = None, None
        if parametric:  # the machine's numbers as one input: the chart's geometry, the tree's entries, the law's constants
            sizes = (len(dynamics.chart.geometry), inverse_dynamics.parameters.numel(), len(dynamics.law.constants()))
            chart, constants = casadi.SX.sym("geometry", sizes[0]), casadi.SX.sym("law", sizes[2])
            self.machine_values = casadi.vertcat(chart, inverse_dynamics.parameters, constants)
        q, tangent, velocity, bias = dynamics.chart.expressions(pose, rate, chart) if parametric else dynamics.chart.expressions(pose, rate)
        self.strokes = casadi.vertcat(*(q[i] for i in dynamics.slide_q))
        stroke_rates = casadi.vertcat(*(velocity[i] for i in dynamics.slide_v))
        law = dynamics.law
        forces = law.symbolic_forces(self.strokes, stroke_rates, self.parameters, self.waves, constants, pressures)
        self.auxiliary_rate = law.symbolic_auxiliary_rates(self.strokes, stroke_rates, self.parameters, self.waves, pressures, constants)
        self.rest_auxiliary = law.symbolic_rest_auxiliary(self.parameters, constants)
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
        """``expressions`` under the drive: each actuator's wave set to sin(ωt − φ) (ω = p[OMEGA], φ = ``lags``)."""
        waves = casadi.sin(self.parameters[OMEGA] * self.time - self.lags)
        return casadi.substitute(list(expressions), [self.waves], [waves])


def rest_functions(dynamics, *, parametric: bool = False) -> tuple[casadi.Function, casadi.Function]:
    """Two SX Functions of (pose [n], p [5]) at rest under the mean drive force (ẏ = 0, every drive
    wave 0, the chambers at their rest pressures w0: valves shut), for the linear models' static
    equilibria and linearisations (``dynamics`` as for :class:`ReducedExpressions`); with
    ``parametric``, of (pose, p, machine [the machine's values]) for every machine of the
    dynamics' structure:

    * 'rest_residual' → (r [n], ∂r/∂y [n×n]): Newton's residual and Jacobian;
    * 'rest_linearisation' → (r, ∂r/∂y, ∂r/∂ẏ, M_r, ∂r/∂waves [n×n_a], strokes [legs],
      ∂strokes/∂y [legs×n], the base wrench W [6] at rest and its Jacobians by the pose, the
      rate and the acceleration [6×n each], the real and imaginary parts of the drive's complex
      first-harmonic force F = −(∂r/∂waves) e, e_j = −i e^{−iφ_j} [n each]). At r = 0, K = ∂r/∂y
      and C = ∂r/∂ẏ. With the chamber drive (a chambers) also: w0 [a], ∂r/∂w [n×a], ∂W/∂w [6×a],
      ∂ẇ/∂y, ∂ẇ/∂ẏ [a×n], ∂ẇ/∂w [a×a] and the real and imaginary parts of the drive's first
      harmonic on ẇ, g = (∂ẇ/∂waves) e [a each] (:data:`AUXILIARY_OUTPUTS`).
    """
    e = dynamics.parametric_expressions if parametric else dynamics.expressions
    n, a = dynamics.coordinates, dynamics.law.auxiliary_size
    pose = casadi.SX.sym("pose", n)
    symbols = [e.state, e.waves, e.trial, e.time]
    rest = [
        casadi.vertcat(pose, casadi.SX.zeros(n), e.rest_auxiliary),
        casadi.SX.zeros(e.waves.numel()),
        casadi.SX.zeros(n),
        casadi.SX(0.0),
    ]

    def at_rest(*expressions):
        return casadi.substitute(list(expressions), symbols, rest)

    by_state = casadi.jacobian(e.residual, e.state)
    wrench_by_state = casadi.jacobian(e.base_wrench, e.state)
    by_wave = casadi.jacobian(e.residual, e.waves)
    expressions = [
        e.residual,
        by_state[:, :n],
        by_state[:, n : 2 * n],
        e.reduced_mass,
        by_wave,
        e.strokes,
        casadi.jacobian(e.strokes, e.state)[:, :n],
        e.base_wrench,
        wrench_by_state[:, :n],
        wrench_by_state[:, n : 2 * n],
        casadi.jacobian(e.base_wrench, e.trial),
        by_wave @ casadi.sin(e.lags),
        by_wave @ casadi.cos(e.lags),
    ]  # −(∂r/∂w) e = (∂r/∂w)(sin φ + i cos φ)
    names = list(REST_OUTPUTS)
    if a:
        auxiliary_by_state = casadi.jacobian(e.auxiliary_rate, e.state)
        auxiliary_by_wave = casadi.jacobian(e.auxiliary_rate, e.waves)
        expressions += [
            e.rest_auxiliary,
            by_state[:, 2 * n :],
            wrench_by_state[:, 2 * n :],
            auxiliary_by_state[:, :n],
            auxiliary_by_state[:, n : 2 * n],
            auxiliary_by_state[:, 2 * n :],
            -auxiliary_by_wave @ casadi.sin(e.lags),
            -auxiliary_by_wave @ casadi.cos(e.lags),
        ]  # (∂ẇ/∂waves) e = −(∂ẇ/∂waves)(sin φ + i cos φ)
        names += AUXILIARY_OUTPUTS
    outputs = [casadi.densify(output) for output in at_rest(*expressions)]  # dense, so that batched calls can write into plain arrays
    inputs, input_names = [pose, e.parameters], ["pose", "p"]
    if parametric:
        inputs, input_names = [*inputs, e.machine_values], [*input_names, "machine"]
    newton = casadi.Function("rest_residual", inputs, outputs[:2], input_names, ["residual", "d_pose"])
    linearisation = casadi.Function("rest_linearisation", inputs, outputs, input_names, names)
    return newton, linearisation


REST_OUTPUTS = (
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
)  # the outputs of 'rest_linearisation', in order
AUXILIARY_OUTPUTS = (
    "auxiliary",
    "d_auxiliary",
    "wrench_d_auxiliary",
    "auxiliary_d_pose",
    "auxiliary_d_rate",
    "auxiliary_d_auxiliary",
    "auxiliary_drive_real",
    "auxiliary_drive_imaginary",
)  # and with the chamber drive, after them
