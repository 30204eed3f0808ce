"""The linear model of many designs of one machine at once: compiled, vectorised, for sweeps.

The same linearisation as :class:`~pneuvib.linear.linear_model.LinearModel`
(see its module for the equations), for n designs p = (F0, Δφ, k, c, ω) that
share the machine's geometry, with no Python object per design: the static
equilibria by batched Newton, each iteration one call of the compiled rest
residual r(y; p) = Qᵀ (RNEA(q, 0, b) − τ) (:func:`~pneuvib.dynamics.reduced_expressions.rest_functions`)
mapped over the designs in C, the first step from the affine rest dynamics at
the reference pose (:meth:`ReducedMachineDynamics.at_reference_pose`); then
one call of the compiled linearisation at the equilibria, whose exact
Jacobians give, at r = 0,

    M = M_r,  K = ∂r/∂y,  C = ∂r/∂ẏ,  F = −(∂r/∂w) e,  e_j = −i e^{−iφ_j},

and (K − ω² M + iω C) Y = F for every design at once (numpy's batched
solves). With the chamber drive the chambers' pressures w join the state:
δẇ = B_y δy + B_ẏ δẏ + B_w δw + Re(g e^{iωt}), and the response solves
(iω I − A) X = (0, M⁻¹ F, g) over X = (δy, δẏ, δw), with A the state matrix
(:meth:`LinearBatch.state_matrices`). The modes are the batched symmetric eigenproblems of L⁻¹ K L⁻ᵀ
(M = L Lᵀ). The base wrench W(y, ẏ, ÿ) through the base joints
linearises to W0 + Re(W1 e^{iωt}), W1 = (W_y + iω W_ẏ − ω² W_ÿ) Y: the
foundation loads of the linear steady state, first order like it.
Every spring and drive model, in the platform's n coordinates (3 planar, 6 spatial).
"""

from __future__ import annotations

import math
import threading
import weakref

import numpy as np

from pneuvib.compiled_function import MappedBuffers, compiled
from pneuvib.dynamics.reduced_expressions import AUXILIARY_OUTPUTS, REST_OUTPUTS
from pneuvib.ellipse.ellipse import principal_axes
from pneuvib.exceptions import ComputationError, InputError

GROWTH_TOLERANCE = 1e-9  # Re λ above this fraction of |λ| (and of 1/s) counts as growing, not round-off
SINGULAR_LOG_RATIO = math.log(1e-12)  # below this, a Newton step is least-squares (a direction the layout leaves free)
SWITCH_STEP = 1e-6  # [m, rad]: below this Newton step, the next evaluation is the full linearisation (quadratic convergence)
COMPILE_AFTER = 2048  # designs of one machine, after which its functions are compiled to machine code (about 0.5 s once, cached)


class _RestFunctions:
    """A machine's compiled rest Functions (``dynamics.rest``), or those its structure's machines
    share (``dynamics.parametric_rest``), mapped over batches and called into numpy buffers;
    compiled to machine code (:func:`compiled`) once they have been asked for ``COMPILE_AFTER`` designs."""

    _OF: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # dynamics → its functions
    _SHARED: dict = {}  # structure → its parametric functions

    @classmethod
    def of(cls, dynamics, *, parametric: bool = False) -> "_RestFunctions":
        if parametric:
            if dynamics.structure not in cls._SHARED:
                cls._SHARED[dynamics.structure] = cls(dynamics.parametric_rest)
            return cls._SHARED[dynamics.structure]
        if dynamics not in cls._OF:
            cls._OF[dynamics] = cls(dynamics.rest)
        return cls._OF[dynamics]

    def __init__(self, functions: tuple):
        self.functions = functions
        self.designs, self.compiled = 0, False
        self._buffers: dict = {}

    def count(self, designs: int) -> None:
        """Count a batch's designs; compile once there have been enough."""
        self.designs += designs
        if not self.compiled and self.designs >= COMPILE_AFTER:
            self.functions = tuple(compiled(function) for function in self.functions)
            self.compiled, self._buffers = True, {}

    def __call__(self, which: int, *arguments: np.ndarray) -> list:
        """Function ``which`` (0: the residual and its pose Jacobian, 1: the linearisation) at each
        row of its arguments: poses (m, n), parameters (m, 5) and, for the parametric functions,
        the machines' values (m, g); its outputs as (m, rows, columns) arrays (views of the buffer,
        valid until the next call)."""
        m = len(arguments[0])
        key = (threading.get_ident(), which, m)  # a buffer per thread: CasADi's buffer is the call's memory
        if key not in self._buffers:
            self._buffers[key] = MappedBuffers(self.functions[which], m)
        buffers = self._buffers[key]
        for array, argument in zip(buffers.inputs, arguments):
            array[:] = argument
        buffers.call()
        return [output[:, :, None] if output.ndim == 2 else output.transpose(0, 2, 1) for output in buffers.outputs]


class LinearBatch:
    """Linear models of n designs of one machine, or of n machines of one structure (see the module's notes).

    Args:
        dynamics: The machine's reduced dynamics (any spring and drive model, n coordinates).
        parameters: One design p = (F0, Δφ, k, c, ω) per row, shape (n, 5).
        machines: Each design's machine values (:meth:`ReducedMachineDynamics.machine_values` of
            machines of ``dynamics``' structure: another geometry, masses, bores or the legs' own
            values), shape (n, g); None: every design is ``dynamics``' machine. Given, the designs
            share one compiled Function (``dynamics.parametric_rest``) and Newton starts from each
            machine's reference pose.
        tolerance: Largest Newton step at convergence [m, rad]: the linearisation is made at a pose
            that close to the equilibrium (Newton's steps fall quadratically, so 1e-11 costs a
            cheap residual evaluation more than 1e-8, and leaves the linear model exact to round-off).
        iterations: Newton iterations allowed.

    Attributes:
        parameters: The designs, shape (N, 5).
        equilibrium: Static equilibria y0 (the platform's coordinates: (x0, z0, γ0) planar), shape (N, n).
        mass, stiffness, damping: M, K, C over those coordinates, shape (N, n, n).
        drive_force: F, the drive's complex first-harmonic generalised force, shape (N, n).
        amplitudes: Y, complex amplitudes of the coordinates, shape (N, n).
        mean_strokes: Each leg's stroke at the equilibrium [m], shape (N, legs).
        d_strokes: ∂strokes/∂y at the equilibrium, shape (N, legs, n).
        stroke_amplitudes: |∂s/∂y Y| [m], shape (N, legs).
        auxiliary_mean, auxiliary_amplitudes: The chambers' pressures at rest [Pa abs] and their
            complex first harmonics [Pa], shape (N, a) (a = 0 without the chamber drive).
        coupling: The chamber rows of the linearisation (``AUXILIARY_OUTPUTS`` by name, each (N, ...));
            empty without the chamber drive.
        frequencies: Undamped natural frequencies [Hz], ascending, NaN where unstable, shape (N, n).
        shapes: The undamped mode shapes, mass-normalised, one column per mode, shape (N, n, n).
        stable: Whether each design's equilibrium is stable (no damped mode grows), shape (N,).
        damping_ratios: Modal damping estimates φᵀ C φ / (2 ω_n), shape (N, n).
        wrench_mean, wrench_amplitudes: W0 and W1 of the base's wrench on the machine (force,
            moment; world axes about the world origin), shapes (n, 6), complex (n, 6).
        evaluations: Compiled evaluations made (about three a design: two Newton steps after the
            first, which needs none, then the linearisation).

    Raises:
        HardwareLimitError: A design's k needs a gas spring's charge out of its range.
        ComputationError: Some design did not converge (problem "static equilibrium"); or a Newton step was not finite.
    """

    def __init__(
        self,
        dynamics,
        parameters: np.ndarray,
        *,
        machines: np.ndarray = None,
        tolerance: float = 1e-11,
        iterations: int = 30,
    ):
        self.dynamics = dynamics
        self.parameters = parameters = np.atleast_2d(np.asarray(parameters, dtype=float))
        n = len(parameters)
        if dynamics.law.gas is not None and machines is None:
            dynamics.law.charge_pressures(parameters, n)  # the compiled gas law checks no range: each design's k must be chargeable
        functions = _RestFunctions.of(dynamics, parametric=machines is not None)
        functions.count(n)
        if machines is None:
            acceleration, jacobian = dynamics.at_reference_pose(parameters)
            poses = dynamics.reference_pose - np.linalg.solve(jacobian, acceleration[:, :, None])[:, :, 0]
            arguments = (parameters,)
        else:
            machines = np.asarray(machines, dtype=float)
            size = dynamics.parametric_rest[0].numel_in(2)
            if machines.shape != (n, size):
                raise InputError(
                    "machines", f"an array of shape {machines.shape}", f"shape ({n}, {size}): a row of machine_values() per design"
                )
            poses, arguments = dynamics.reference_poses(machines), (parameters, machines)
        names = [*REST_OUTPUTS, *(AUXILIARY_OUTPUTS if dynamics.law.auxiliary_size else ())]
        outputs = [None] * len(names)
        coordinates = dynamics.coordinates
        active, last_step = np.arange(n), np.full(n, np.inf)
        self.evaluations = 0
        for _ in range(iterations):
            full = last_step[active] < SWITCH_STEP  # these designs' next evaluation is the linearisation
            steps = np.zeros((len(active), coordinates))
            for which, members in ((0, active[~full]), (1, active[full])):
                if not len(members):
                    continue
                values = functions(which, poses[members], *(argument[members] for argument in arguments))
                residual, d_pose = values[0][:, :, 0], values[1]
                steps[np.isin(active, members)] = newton_steps(d_pose, residual)
                if which == 1:
                    for index, value in enumerate(values):
                        if outputs[index] is None:
                            outputs[index] = np.empty((n, *value.shape[1:]))
                        outputs[index][members] = value
            if not np.all(np.isfinite(steps)):
                raise ComputationError.numerical(
                    "the static equilibrium",
                    "a non-finite Newton step",
                    "the machine's masses, stiffnesses or forces may be out of any physical range",
                )
            largest = np.max(np.abs(steps), axis=1)
            converged = full & (largest < tolerance)  # the linearisation at this pose is within the tolerance of the equilibrium's
            poses[active] -= steps
            last_step[active] = largest
            self.evaluations += len(active)
            active = active[~converged]
            if not len(active):
                break
        else:
            raise ComputationError.no_convergence("static equilibrium", iterations, float(np.max(last_step[active])))
        self.equilibrium = poses
        self._state_matrices = None  # built when first asked for
        self._response(dict(zip(names, outputs)))

    def _response(self, values: dict):
        omega = self.parameters[:, 4]
        mass = values["reduced_mass"]
        self.mass, self.stiffness, self.damping = mass, values["d_pose"], values["d_rate"]
        self.drive_force = values["drive_real"][:, :, 0] + 1j * values["drive_imaginary"][:, :, 0]
        self.coupling = {name: values[name] for name in AUXILIARY_OUTPUTS if name in values}
        n, count = mass.shape[1], len(mass)
        if self.coupling:
            self.auxiliary_mean = self.coupling["auxiliary"][:, :, 0]
            forcing = self.coupling["auxiliary_drive_real"][:, :, 0] + 1j * self.coupling["auxiliary_drive_imaginary"][:, :, 0]
            right = np.concatenate([np.zeros((count, n)), np.linalg.solve(mass, self.drive_force[:, :, None])[:, :, 0], forcing], axis=1)
            state = self.state_matrices()
            size = state.shape[1]
            solution = np.linalg.solve(1j * omega[:, None, None] * np.eye(size) - state, right[:, :, None])[:, :, 0]
            self.amplitudes, self.auxiliary_amplitudes = solution[:, :n], solution[:, 2 * n :]
        else:
            self.auxiliary_mean, self.auxiliary_amplitudes = np.zeros((count, 0)), np.zeros((count, 0), dtype=complex)
            dynamic = self.stiffness - omega[:, None, None] ** 2 * mass + 1j * omega[:, None, None] * self.damping
            self.amplitudes = np.linalg.solve(dynamic, self.drive_force[:, :, None])[:, :, 0]
        self.mean_strokes = values["strokes"][:, :, 0]
        self.d_strokes = values["d_strokes"]
        self.stroke_amplitudes = np.abs(np.einsum("nlk,nk->nl", self.d_strokes, self.amplitudes))
        factor = np.linalg.cholesky(0.5 * (mass + mass.transpose(0, 2, 1)))
        inverse = np.linalg.inv(factor)
        symmetric = inverse @ (0.5 * (self.stiffness + self.stiffness.transpose(0, 2, 1))) @ inverse.transpose(0, 2, 1)
        squared, vectors = np.linalg.eigh(symmetric)
        shapes = inverse.transpose(0, 2, 1) @ vectors  # mass-normalised
        self.shapes = shapes * np.sign(
            np.take_along_axis(shapes, np.argmax(np.abs(shapes), axis=1)[:, None, :], axis=1)
        )  # largest entry positive
        with np.errstate(invalid="ignore", divide="ignore"):
            self.frequencies = np.sqrt(squared) / (2.0 * math.pi)
            self.damping_ratios = np.einsum("nji,njk,nki->ni", shapes, self.damping, shapes) / (2.0 * np.sqrt(squared))
        # a mode of negative stiffness grows; with K symmetric (a conservative equilibrium) and C positive semi-definite
        # no other can (Thomson-Tait), so this is Modes.stable's verdict at no cost beyond the undamped modes
        self.stable = np.all(squared > 0.0, axis=1)
        if self.coupling:  # the chambers' valves feed energy in: the state matrix's eigenvalues decide
            eigenvalues = np.linalg.eigvals(self.state_matrices())
            self.stable = np.all(eigenvalues.real <= GROWTH_TOLERANCE * np.maximum(1.0, np.abs(eigenvalues)), axis=1)
        self.wrench_mean = values["wrench"][:, :, 0]
        velocity = 1j * omega[:, None] * self.amplitudes
        acceleration = -(omega[:, None] ** 2) * self.amplitudes
        self.wrench_amplitudes = (
            np.einsum("nij,nj->ni", values["wrench_d_pose"], self.amplitudes)
            + np.einsum("nij,nj->ni", values["wrench_d_rate"], velocity)
            + np.einsum("nij,nj->ni", values["wrench_d_acceleration"], acceleration)
        )
        if self.coupling:
            self.wrench_amplitudes += np.einsum("nij,nj->ni", self.coupling["wrench_d_auxiliary"], self.auxiliary_amplitudes)

    def state_matrices(self) -> np.ndarray:
        """Each design's linearised state matrix A over (δy, δẏ[, δw]), shape (N, 2n + a, 2n + a):
        δÿ = −M⁻¹ (K δy + C δẏ + R_w δw), δẇ = B_y δy + B_ẏ δẏ + B_w δw."""
        if self._state_matrices is not None:
            return self._state_matrices
        count, n = self.mass.shape[:2]
        a = self.auxiliary_mean.shape[1]
        rows = [np.concatenate([self.stiffness, self.damping, *([self.coupling["d_auxiliary"]] if a else [])], axis=2)]
        middle = -np.linalg.solve(self.mass, rows[0])
        top = np.concatenate([np.zeros((count, n, n)), np.broadcast_to(np.eye(n), (count, n, n)), np.zeros((count, n, a))], axis=2)
        blocks = [top, middle]
        if a:
            c = self.coupling
            blocks.append(np.concatenate([c["auxiliary_d_pose"], c["auxiliary_d_rate"], c["auxiliary_d_auxiliary"]], axis=2))
        self._state_matrices = np.concatenate(blocks, axis=1)
        return self._state_matrices

    def __len__(self) -> int:
        return len(self.parameters)

    def ellipses(self) -> dict:
        """The CM ellipses as arrays keyed by the ellipse's names (SI, radians): ``xa``, ``za``,
        ``phase_x``, ``phase_z``, ``a``, ``b``, ``alpha``."""
        x, z = self.amplitudes[:, self.dynamics.chart.cm_axes[0]], self.amplitudes[:, self.dynamics.chart.cm_axes[2]]
        xa, za, phase_x, phase_z = np.abs(x), np.abs(z), np.angle(x), np.angle(z)
        a, b, alpha = principal_axes(xa, phase_x, za, phase_z)
        return {"xa": xa, "za": za, "phase_x": phase_x, "phase_z": phase_z, "a": a, "b": b, "alpha": alpha}

    def poses(self, samples: int = 16) -> np.ndarray:
        """y = y0 + Re(Y e^{iωt}) at ``samples`` uniform times over each design's period (as
        :meth:`PlatformPeriod.from_harmonics`), shape (N, samples, n)."""
        phases = np.exp(2j * np.pi * np.arange(samples) / samples)
        return self.equilibrium[:, None, :] + np.real(phases[None, :, None] * self.amplitudes[:, None, :])


def newton_steps(jacobians: np.ndarray, residuals: np.ndarray) -> np.ndarray:
    """Each row's Newton step J⁻¹ r, shapes (m, n, n) and (m, n) → (m, n); a singular J (a layout
    that leaves a direction free) takes the least-squares step, which leaves that direction be."""
    try:
        steps = np.linalg.solve(jacobians, residuals[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        steps = np.full(residuals.shape, np.nan)
    finite = np.all(np.isfinite(jacobians), axis=(1, 2)) & np.all(np.isfinite(residuals), axis=1)
    if not np.all(finite):
        return steps  # not finite: the caller says so
    # near singular where |det J| is a tiny part of Hadamard's bound, the product of its rows' norms (an LU, not an SVD)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_ratio = np.linalg.slogdet(jacobians)[1] - np.sum(np.log(np.linalg.norm(jacobians, axis=2)), axis=1)
    bad = ~np.all(np.isfinite(steps), axis=1) | (log_ratio < SINGULAR_LOG_RATIO)
    for k in np.flatnonzero(bad):
        steps[k] = np.linalg.lstsq(jacobians[k], residuals[k], rcond=1e-10)[0]
    return steps
