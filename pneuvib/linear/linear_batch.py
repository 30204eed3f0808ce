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
solves). The modes are the batched symmetric eigenproblems of L⁻¹ K L⁻ᵀ
(M = L Lᵀ). The base wrench W(y, ẏ, ÿ) through the base joints
linearises to W0 + Re(W1 e^{iωt}), W1 = (W_y + iω W_ẏ − ω² W_ÿ) Y: the
foundation loads of the linear steady state, first order like it.
Covers linear and gas springs and the ideal drive (the compiled force law's reach).
"""

from __future__ import annotations

import math
import threading
import weakref

import numpy as np

from pneuvib.dynamics.compiled_function import compiled
from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.ellipse.ellipse import principal_axes
from pneuvib.exceptions import InvalidParameterError, NumericalFailureError, StaticEquilibriumError

SWITCH_STEP = 1e-6  # [m, rad]: below this Newton step, the next evaluation is the full linearisation (quadratic convergence)
COMPILE_AFTER = 2048  # designs of one machine, after which its functions are compiled to machine code (about 0.5 s once, cached)


class _RestFunctions:
    """A machine's compiled rest Functions (``dynamics.rest``), or those its structure's machines
    share (``dynamics.parametric_rest``), mapped over batches and called into numpy buffers;
    compiled to machine code (:func:`compiled`) once they have been asked for ``COMPILE_AFTER`` designs."""

    _OF: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # dynamics → its functions
    _SHARED: dict = {}  # structure → its parametric functions

    @classmethod
    def of(cls, dynamics: ReducedMachineDynamics, *, parametric: bool = False) -> "_RestFunctions":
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
        row of its arguments: poses (m, 3), parameters (m, 5) and, for the parametric functions,
        the machines' values (m, g); its outputs as (m, rows, columns) arrays (views of the buffer,
        valid until the next call)."""
        m = len(arguments[0])
        key = (threading.get_ident(), which, m)  # a buffer per thread: CasADi's buffer is the call's memory
        if key not in self._buffers:
            function = self.functions[which]
            mapped = function.map(m)
            buffer, call = mapped.buffer()
            inputs = [np.zeros((m, function.numel_in(index))) for index in range(function.n_in())]  # C order (m, k) is CasADi's k × m
            for index, array in enumerate(inputs):
                buffer.set_arg(index, memoryview(array))
            outputs = []
            for index in range(function.n_out()):
                rows, columns = function.size_out(index)
                outputs.append(np.zeros((m, columns, rows)))  # column-major rows × (columns · m)
                buffer.set_res(index, memoryview(outputs[-1]))
            self._buffers[key] = (inputs, outputs, call, buffer)
        inputs, outputs, call, _ = self._buffers[key]
        for array, argument in zip(inputs, arguments):
            array[:] = argument
        call()
        return [output.transpose(0, 2, 1) for output in outputs]


class LinearBatch:
    """Linear models of n designs of one machine, or of n machines of one structure (see the module's notes).

    Args:
        dynamics: The machine's reduced dynamics (linear or gas springs, the ideal drive).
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
        parameters: The designs, shape (n, 5).
        equilibrium: Static equilibria (x0, z0, γ0), shape (n, 3).
        mass, stiffness, damping: M, K, C over (x, z, γ), shape (n, 3, 3).
        drive_force: F, the drive's complex first-harmonic generalised force, shape (n, 3).
        amplitudes: Y, complex amplitudes of (x, z, γ), shape (n, 3).
        mean_strokes: Each leg's stroke at the equilibrium [m], shape (n, legs).
        stroke_amplitudes: |∂s/∂y Y| [m], shape (n, legs).
        frequencies: Undamped natural frequencies [Hz], ascending, NaN where unstable, shape (n, 3).
        stable: Whether each design's equilibrium is stable (no damped mode grows), shape (n,).
        damping_ratios: Modal damping estimates φᵀ C φ / (2 ω_n), shape (n, 3).
        wrench_mean, wrench_amplitudes: W0 and W1 of the base's wrench on the machine (force,
            moment; world axes about the world origin), shapes (n, 6), complex (n, 6).
        evaluations: Compiled evaluations made (about three a design: two Newton steps after the
            first, which needs none, then the linearisation).

    Raises:
        InvalidParameterError: The chamber drive.
        PressureRangeError: A design's k needs a gas spring's charge out of its range.
        StaticEquilibriumError: Some design did not converge.
        NumericalFailureError: A Newton step was not finite.
    """

    def __init__(
        self,
        dynamics: ReducedMachineDynamics,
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
                raise InvalidParameterError(
                    "machines", f"an array of shape {machines.shape}", f"shape ({n}, {size}): a row of machine_values() per design"
                )
            poses, arguments = dynamics.reference_poses(machines), (parameters, machines)
        outputs = [None] * 13
        active, last_step = np.arange(n), np.full(n, np.inf)
        self.evaluations = 0
        for _ in range(iterations):
            full = last_step[active] < SWITCH_STEP  # these designs' next evaluation is the linearisation
            steps = np.zeros((len(active), 3))
            for which, members in ((0, active[~full]), (1, active[full])):
                if not len(members):
                    continue
                values = functions(which, poses[members], *(argument[members] for argument in arguments))
                residual, d_pose = values[0][:, :, 0], values[1]
                steps[np.isin(active, members)] = np.linalg.solve(d_pose, residual[:, :, None])[:, :, 0]
                if which == 1:
                    for index, value in enumerate(values):
                        if outputs[index] is None:
                            outputs[index] = np.empty((n, *value.shape[1:]))
                        outputs[index][members] = value
            if not np.all(np.isfinite(steps)):
                raise NumericalFailureError(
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
            raise StaticEquilibriumError(float(np.max(last_step[active])), iterations)
        self.equilibrium = poses
        self._response(*outputs)

    def _response(
        self,
        residual,
        d_pose,
        d_rate,
        mass,
        d_wave,
        strokes,
        d_strokes,
        wrench,
        wrench_pose,
        wrench_rate,
        wrench_acceleration,
        drive_real,
        drive_imaginary,
    ):
        omega = self.parameters[:, 4]
        self.mass, self.stiffness, self.damping = mass, d_pose, d_rate
        self.drive_force = drive_real[:, :, 0] + 1j * drive_imaginary[:, :, 0]
        dynamic = self.stiffness - omega[:, None, None] ** 2 * mass + 1j * omega[:, None, None] * self.damping
        self.amplitudes = np.linalg.solve(dynamic, self.drive_force[:, :, None])[:, :, 0]
        self.mean_strokes = strokes[:, :, 0]
        self.stroke_amplitudes = np.abs(np.einsum("nlk,nk->nl", d_strokes, self.amplitudes))
        factor = np.linalg.cholesky(0.5 * (mass + mass.transpose(0, 2, 1)))
        inverse = np.linalg.inv(factor)
        symmetric = inverse @ (0.5 * (self.stiffness + self.stiffness.transpose(0, 2, 1))) @ inverse.transpose(0, 2, 1)
        squared, vectors = np.linalg.eigh(symmetric)
        shapes = inverse.transpose(0, 2, 1) @ vectors  # mass-normalised
        with np.errstate(invalid="ignore", divide="ignore"):
            self.frequencies = np.sqrt(squared) / (2.0 * math.pi)
            self.damping_ratios = np.einsum("nji,njk,nki->ni", shapes, self.damping, shapes) / (2.0 * np.sqrt(squared))
        # a mode of negative stiffness grows; with K symmetric (a conservative equilibrium) and C positive semi-definite
        # no other can (Thomson-Tait), so this is Modes.stable's verdict at no cost beyond the undamped modes
        self.stable = np.all(squared > 0.0, axis=1)
        self.wrench_mean = wrench[:, :, 0]
        velocity = 1j * omega[:, None] * self.amplitudes
        acceleration = -(omega[:, None] ** 2) * self.amplitudes
        self.wrench_amplitudes = (
            np.einsum("nij,nj->ni", wrench_pose, self.amplitudes)
            + np.einsum("nij,nj->ni", wrench_rate, velocity)
            + np.einsum("nij,nj->ni", wrench_acceleration, acceleration)
        )

    def __len__(self) -> int:
        return len(self.parameters)

    def ellipses(self) -> dict:
        """The CM ellipses as arrays keyed by the ellipse's names (SI, radians): ``xa``, ``za``,
        ``phase_x``, ``phase_z``, ``a``, ``b``, ``alpha``."""
        x, z = self.amplitudes[:, 0], self.amplitudes[:, 1]
        xa, za, phase_x, phase_z = np.abs(x), np.abs(z), np.angle(x), np.angle(z)
        a, b, alpha = principal_axes(xa, phase_x, za, phase_z)
        return {"xa": xa, "za": za, "phase_x": phase_x, "phase_z": phase_z, "a": a, "b": b, "alpha": alpha}

    def poses(self, samples: int = 16) -> np.ndarray:
        """y = y0 + Re(Y e^{iωt}) at ``samples`` uniform times over each design's period (as
        :meth:`PlatformPeriod.from_harmonics`), shape (n, samples, 3)."""
        phases = np.exp(2j * np.pi * np.arange(samples) / samples)
        return self.equilibrium[:, None, :] + np.real(phases[None, :, None] * self.amplitudes[:, None, :])
