"""The periodic steady state of any machine by Fourier collocation over one period, solved by Newton's method.

The platform pose over a period is represented by its values Y at M = 2H + 1 equally spaced phases
θ_j = 2πj/M (a trigonometric interpolant of H harmonics, periodic by construction), in the chart's
n coordinates (3 planar, 6 spatial: :mod:`pneuvib.model.mobility`), and so are the chambers'
pressures W when the drive is valve-fed. With D the spectral derivative d/dθ, the rates and
accelerations are ω D Y and ω² D² Y, and the collocation residual is the generalised force that
the collocated motion lacks, per kilogram of the moving mass m (the compiled reduced inverse
dynamics, :attr:`~pneuvib.dynamics.reduced_expressions.CompiledFunctions.inverse_dynamics`: no
mass matrix inverted), with the chambers' air balance beside it:

    G_j = Qᵀ (RNEA(q, v, Q ÿ_j + b) − τ)(Y_j, ω (D Y)_j, W_j, ω² (D² Y)_j, θ_j / ω; p) / m,
    S_j = [ω (D W)_j − ẇ(Y_j, ω (D Y)_j, W_j, θ_j / ω; p)] / (ω p_atm).

Newton's method solves (G, S) = 0 with the exact Jacobian, assembled by the chain rule from each
sample's (CasADi's AD, all samples of all designs in one mapped call):

    ∂G_j/∂Y_k = δ_jk ∂G/∂y + ω D_jk ∂G/∂ẏ + ω² (D²)_jk M_r / m,   ∂G_j/∂W_k = δ_jk ∂G/∂w,

from the linear model's orbit (:class:`~pneuvib.linear.linear_batch.LinearBatch`). No transient is
simulated. Many designs of one machine are solved together (:meth:`PeriodicOrbit.solve_batch`), each
stepping and stopping on its own; one design is a batch of one. The ellipse's sensitivities to p
follow from the implicit function theorem, dx/dp = −(∂(G, S)/∂x)⁻¹ ∂(G, S)/∂p. S is scaled by
ω p_atm so that one tolerance serves both: 1e-9 is 1e-9 m/s² of acceleration per kilogram and
1e-9 p_atm of pressure change per radian. A valve-fed drive's pressures have sharp features where
the valve saturates, so its orbits keep more harmonics by default (``CHAMBER_HARMONICS``), and so
do gas springs (``GAS_HARMONICS``).
"""

from __future__ import annotations

import functools
import time as clock
from dataclasses import dataclass
from typing import Optional

import casadi
import numpy as np

from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.ellipse.ellipse import ELLIPSE_OUTPUTS, Ellipse, principal_axes
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.exceptions import InputError
from pneuvib.interruption import interruptible
from pneuvib.machine.design_parameters import NAMES, OMEGA, nominal_vector
from pneuvib.steady_state.steady_motion import SteadyState

DEFAULT_HARMONICS = 3  # enough for the ideal drive: 6e-12 against the time simulation's converged ellipse
CHAMBER_HARMONICS = 8  # the chamber drive: 2e-5 against the converged time simulation (3 harmonics: 2e-3)
GAS_HARMONICS = 8  # gas springs: the hexapod's CM amplitudes 2.3e-7 off the reduced time simulation (3 harmonics: 2.3e-3)


def default_harmonics(law) -> int:
    """The harmonics a collocation keeps by default for a force law (a :class:`~pneuvib.forces.leg_force_law.LegForceLaw`):
    the chamber drive's and the gas springs' nonlinear laws need more than the ideal drive on linear springs."""
    if law.auxiliary_size:
        return CHAMBER_HARMONICS
    return GAS_HARMONICS if law.gas is not None else DEFAULT_HARMONICS


DEFAULT_SOLVER_OPTIONS = {
    "abstol": 1e-9,  # [m/s², per kilogram; p_atm per radian] largest residual at convergence
    "max_iter": 30,  # Newton iterations allowed
}
BATCH_CHUNK = 64  # designs solved together by solve_batch
COMPILE_AFTER = 4096  # samples a machine's collocations evaluate before its Jacobians are compiled to C (seconds once, then cached)
# IPOPT's options for the design problems that embed the collocation as a constraint.
IPOPT_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.hessian_approximation": "limited-memory",
    "ipopt.tol": 1e-9,
    "ipopt.constr_viol_tol": 1e-9,
}


def spectral_derivative(samples: int) -> np.ndarray:
    """d/dθ of the trigonometric interpolant through ``samples`` (odd) equally spaced values."""
    wavenumbers = np.fft.fftfreq(samples, d=1.0 / samples)
    identity = np.eye(samples)
    return np.real(np.fft.ifft(1j * wavenumbers[:, None] * np.fft.fft(identity, axis=0), axis=0))


def block_diagonal(blocks: np.ndarray) -> np.ndarray:
    """The block-diagonal matrix of a stack of m (r, c) blocks, shape (m r, m c); with leading batch
    axes, one such matrix per batch entry."""
    *batch, m, rows, columns = blocks.shape
    result = np.zeros((*batch, m, rows, m, columns))
    result[..., np.arange(m), :, np.arange(m), :] = np.moveaxis(blocks, -3, 0)
    return result.reshape(*batch, m * rows, m * columns)


def ellipse_function(samples: int, coordinates: int = 3, axes: tuple = (0, 1)) -> casadi.Function:
    """CasADi Function 'ellipse': Y (n M, pose samples interleaved) → (xa, za, φx, φz, a, b, α1),
    the CM's first harmonics along world x and z (the coordinates ``axes`` of the n)."""
    y = casadi.MX.sym("Y", coordinates * samples)
    theta = 2.0 * np.pi * np.arange(samples) / samples
    cos, sin = np.cos(theta), np.sin(theta)
    outputs = []
    coefficients = []
    for axis in axes:
        values = y[axis::coordinates]
        real = 2.0 / samples * casadi.dot(casadi.DM(cos), values)  # c = (2/M) Σ y e^{−iθ}
        imaginary = -2.0 / samples * casadi.dot(casadi.DM(sin), values)
        coefficients.append((real, imaginary))
        outputs.append(casadi.sqrt(real**2 + imaginary**2))
    outputs += [casadi.atan2(imag, real) for real, imag in coefficients]
    (rx, ix), (rz, iz) = coefficients
    # r(θ) = C (cos θ, −sin θ) with C = [[rx, ix], [rz, iz]]; axes from the eigenvalues of C Cᵀ
    p, q, r = rx**2 + ix**2, rx * rz + ix * iz, rz**2 + iz**2
    root = casadi.sqrt(((p - r) / 2) ** 2 + q**2)
    outputs += [casadi.sqrt((p + r) / 2 + root), casadi.sqrt(casadi.fmax((p + r) / 2 - root, 0.0)), 0.5 * casadi.atan2(2 * q, p - r)]
    return casadi.Function("ellipse", [y], [casadi.vertcat(*outputs)], ["Y"], ["ellipse"])


@dataclass(frozen=True)
class PeriodicSteadyState:
    """A periodic orbit found by collocation (also when Newton did not converge: its last iterate).

    Attributes:
        ellipse: First-harmonic CM ellipse (world x–z plane).
        mean: Centre of oscillation of the CM [m]: (x̄, z̄) planar, (x̄, ȳ, z̄) spatial.
        samples: Pose samples Y over one period, shape (M, n).
        first_harmonics: c with y ≈ ȳ + Re(c e^{iωt}) per coordinate, complex, shape (n,).
        auxiliary: The chambers' pressures W at the samples [Pa abs], shape (M, a).
        state: The collocation's unknowns (Y then W, flattened), a warm start for a neighbour.
        parameters: p = (F0, Δφ, k, c, ω).
        sensitivities: ∂ellipse/∂p in ``ELLIPSE_OUTPUTS`` × ``NAMES`` order, shape (7, 5).
        strokes: Leg strokes at the samples [m], shape (M, n_legs).
        status: "success", "max_iter reached" or "not finite".
        success: Newton converged.
        iterations: Newton iterations.
        residual: Largest collocation residual [m/s² per kilogram; the pressures' scaled, see the module].
        evaluations: Samples at which the reduced dynamics were evaluated (each with its Jacobian), per design.
        wall_s: Wall time [s].
        stable: Whether the static equilibrium the orbit is about is stable, from the linear model
            that gave the start (no damped mode grows); None for an orbit solved from a given guess.
    """

    ellipse: Ellipse
    mean: np.ndarray
    samples: np.ndarray
    first_harmonics: np.ndarray
    auxiliary: np.ndarray
    state: np.ndarray
    parameters: np.ndarray
    sensitivities: np.ndarray
    strokes: np.ndarray
    status: str
    success: bool
    iterations: int
    residual: float
    evaluations: int
    wall_s: float
    stable: Optional[bool] = None

    @property
    def period(self) -> PlatformPeriod:
        """The orbit's samples as one period of the platform's motion, at uniform times from 0."""
        omega = float(self.parameters[OMEGA])
        samples = len(self.samples)
        return PlatformPeriod(2.0 * np.pi * np.arange(samples) / (samples * omega), self.samples, omega)

    def sensitivity(self, output: str, parameter: str) -> float:
        """∂output/∂parameter, by names from ``ELLIPSE_OUTPUTS`` and ``NAMES``."""
        return float(self.sensitivities[ELLIPSE_OUTPUTS.index(output), NAMES.index(parameter)])


class PeriodicOrbit:
    """Collocation of a machine's periodic steady state (see the module's notes).

    Args:
        machine: The machine, planar or spatial, with any spring and drive model.
        harmonics: H, harmonics kept (M = 2H + 1 collocation points); None takes
            ``DEFAULT_HARMONICS``, or ``CHAMBER_HARMONICS`` for a valve-fed drive and ``GAS_HARMONICS`` for
            gas springs (:func:`default_harmonics`).
        solver_options: Newton's ``abstol`` (largest residual at convergence) and ``max_iter``
            (iterations allowed), on top of :data:`DEFAULT_SOLVER_OPTIONS`.
        dynamics: The machine's reduced dynamics, if already built.
    """

    def __init__(self, machine, *, harmonics: Optional[int] = None, solver_options: Optional[dict] = None, dynamics=None):
        self.machine = machine
        self.dynamics = ReducedMachineDynamics.of(machine) if dynamics is None else dynamics
        if harmonics is None:
            harmonics = default_harmonics(self.dynamics.law)
        self.coordinates = n = self.dynamics.coordinates
        self.samples = m = 2 * harmonics + 1
        self.auxiliary_size = a = self.dynamics.auxiliary_size
        self.state_size = (n + a) * m
        self.theta = 2.0 * np.pi * np.arange(m) / m
        self.derivative = spectral_derivative(m)
        self.second_derivative = self.derivative @ self.derivative
        self.n_legs = len(machine.legs)
        self.pressure_scale = machine.pneumatics.atmospheric_pressure  # [Pa]
        self.moving_mass = self.dynamics.moving_mass
        cm_axes = self.dynamics.chart.cm_axes
        self.cm_axes = [axis for axis in cm_axes if axis is not None]  # the CM's world position among the coordinates
        self.ellipse_of_poses = ellipse_function(m, n, (cm_axes[0], cm_axes[2]))
        x = casadi.MX.sym("x", self.state_size)
        self.ellipse = casadi.Function("ellipse", [x], [self.ellipse_of_poses(x[: n * m])], ["x"], ["ellipse"])
        self.solver_options = {**DEFAULT_SOLVER_OPTIONS, **(solver_options or {})}
        unknown = set(self.solver_options) - set(DEFAULT_SOLVER_OPTIONS)
        if unknown:
            raise InputError("solver_options", sorted(unknown), f"among {sorted(DEFAULT_SOLVER_OPTIONS)}")
        self._mapped: dict = {}

    # -- the residual ------------------------------------------------------------------------------

    def collocation(self, x, p, machine=None):
        """The collocation residual (G, S) at the unknowns x = (Y, W) and design p, as a CasADi
        expression of symbols (MX or SX): for design problems that hold the orbit as a constraint;
        with ``machine`` (the machine's values, :meth:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics.machine_values`,
        numbers or a symbol) through the parametric Functions of the machine's structure, so that
        its derivatives by those values are exact too."""
        n, m, a = self.coordinates, self.samples, self.auxiliary_size
        poses = casadi.reshape(x[: n * m], n, m)  # column j: the pose at θ_j
        pressures = casadi.reshape(x[n * m :], a, m)
        omega = p[OMEGA]
        rates, accelerations = omega * poses @ self.derivative.T, omega**2 * poses @ self.second_derivative.T
        arguments = [casadi.vertcat(poses, rates, pressures), accelerations, casadi.DM(self.theta).T / omega, casadi.repmat(p, 1, m)]
        if machine is None:
            forces, auxiliary_rates = self.dynamics.inverse_dynamics.map(m)(*arguments)
        else:
            forces, auxiliary_rates = self.dynamics.parametric_inverse_dynamics.map(m)(*arguments, casadi.repmat(machine, 1, m))
        residual = casadi.vec(forces) / self.moving_mass
        if not a:
            return residual
        balance = (omega * pressures @ self.derivative.T - auxiliary_rates) / (omega * self.pressure_scale)
        return casadi.vertcat(residual, casadi.vec(balance))

    def strokes(self, x, machine=None):
        """Leg strokes at the samples, sample-major, as a CasADi expression of the unknowns [m]
        (``machine`` as for :meth:`collocation`)."""
        n, m = self.coordinates, self.samples
        poses = casadi.reshape(x[: n * m], n, m)
        if machine is None:
            return casadi.vec(self.dynamics.stroke_function.map(m)(poses))
        states = casadi.vertcat(poses, casadi.MX.zeros(n + self.auxiliary_size, m))
        return casadi.vec(self.dynamics.parametric_stroke_function.map(m)(states, casadi.repmat(machine, 1, m)))

    def _jacobians(self, count: int) -> casadi.Function:
        """'reduced_inverse_dynamics_jacobians' mapped over ``count`` samples: compiled to machine code
        (:func:`~pneuvib.compiled_function.compiled`, once, cached on disk) once the
        machine's collocations have evaluated ``COMPILE_AFTER`` samples."""
        dynamics = self.dynamics
        if not dynamics.compiled_jacobians and dynamics.evaluations >= COMPILE_AFTER:
            dynamics.compile_jacobians()
            self._mapped = {}
        if count not in self._mapped:
            self._mapped[count] = dynamics.inverse_dynamics_jacobians.map(count)
        return self._mapped[count]

    def batch_residual(self, x: np.ndarray, p: np.ndarray, *, jacobians: bool = True):
        """(G, S) of K designs at once, x (K, state_size) and p (K, 5): shape (K, state_size), and
        with ``jacobians`` its Jacobian by x, shape (K, state_size, state_size); the reduced
        dynamics evaluated at all K M samples in one mapped call."""
        n, m, a = self.coordinates, self.samples, self.auxiliary_size
        k = len(x)
        omega = p[:, OMEGA]
        poses = x[:, : n * m].reshape(k, m, n)
        pressures = x[:, n * m :].reshape(k, m, a)
        rates = omega[:, None, None] * np.einsum("jl,Klc->Kjc", self.derivative, poses)
        accelerations = (omega**2)[:, None, None] * np.einsum("jl,Klc->Kjc", self.second_derivative, poses)
        times = self.theta[None, :] / omega[:, None]
        states = np.concatenate([poses, rates, pressures], axis=2).reshape(k * m, 2 * n + a)
        self.dynamics.evaluations += k * m
        residual, d_state, mass, auxiliary_rate, auxiliary_d_state = (
            np.asarray(value)
            for value in self._jacobians(k * m)(
                states.T, accelerations.reshape(k * m, n).T, times.reshape(1, -1), np.repeat(p, m, axis=0).T
            )
        )
        scale = 1.0 / (omega * self.pressure_scale)  # (K,)
        forces = residual.T.reshape(k, m, n) / self.moving_mass
        pressure_rates = omega[:, None, None] * np.einsum("jl,Klc->Kjc", self.derivative, pressures)
        balance = scale[:, None, None] * (pressure_rates - auxiliary_rate.T.reshape(k, m, a))
        value = np.concatenate([forces.reshape(k, n * m), balance.reshape(k, a * m)], axis=1)
        if not jacobians:
            return value
        size = 2 * n + a
        by_state = d_state.reshape(n, k, m, size).transpose(1, 2, 0, 3) / self.moving_mass  # (K, M, n, 2n + a)
        by_acceleration = mass.reshape(n, k, m, n).transpose(1, 2, 0, 3) / self.moving_mass
        w1, w2 = omega[:, None, None, None, None], (omega**2)[:, None, None, None, None]
        g_y = (
            block_diagonal(by_state[..., :n])
            + (w1 * np.einsum("jl,Kjab->Kjalb", self.derivative, by_state[..., n : 2 * n])).reshape(k, n * m, n * m)
            + (w2 * np.einsum("jl,Kjab->Kjalb", self.second_derivative, by_acceleration)).reshape(k, n * m, n * m)
        )
        if not a:
            return value, g_y
        g_w = block_diagonal(by_state[..., 2 * n :])
        h = auxiliary_d_state.reshape(a, k, m, size).transpose(1, 2, 0, 3)  # ∂ẇ/∂(y, ẏ, w), (K, M, a, 2n + a)
        s_scale = scale[:, None, None]
        s_y = -s_scale * (
            block_diagonal(h[..., :n]) + (w1 * np.einsum("jl,Kjab->Kjalb", self.derivative, h[..., n : 2 * n])).reshape(k, a * m, n * m)
        )
        s_w = s_scale * (omega[:, None, None] * np.kron(self.derivative, np.eye(a))[None] - block_diagonal(h[..., 2 * n :]))
        return value, np.concatenate([np.concatenate([g_y, g_w], axis=2), np.concatenate([s_y, s_w], axis=2)], axis=1)

    def residual_and_jacobian(self, x: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(G, S) and its Jacobian by x at one design: shapes (state_size,), (state_size, state_size)."""
        value, jacobian = self.batch_residual(np.reshape(x, (1, -1)), np.reshape(p, (1, -1)))
        return value[0], jacobian[0]

    @functools.cached_property
    def _parameter_jacobian(self) -> casadi.Function:
        """'collocation_d_p' (x, p) → ∂(G, S)/∂p, for the sensitivities."""
        x, p = casadi.MX.sym("x", self.state_size), casadi.MX.sym("p", 5)
        return casadi.Function("collocation_d_p", [x, p], [casadi.jacobian(self.collocation(x, p), p)])

    @functools.cached_property
    def _ellipse_jacobian(self) -> casadi.Function:
        x = casadi.MX.sym("x", self.state_size)
        return casadi.Function("ellipse_d_x", [x], [casadi.jacobian(self.ellipse(x), x)])

    def sensitivities(self, x: np.ndarray, p: np.ndarray, jacobian: Optional[np.ndarray] = None) -> np.ndarray:
        """∂ellipse/∂p at a converged orbit x, by the implicit function theorem, shape (7, 5)
        (``ELLIPSE_OUTPUTS`` × ``NAMES``); ``jacobian``: ∂(G, S)/∂x there, if already known."""
        if jacobian is None:
            _, jacobian = self.residual_and_jacobian(x, p)
        d_state = -np.linalg.solve(jacobian, np.asarray(self._parameter_jacobian(x, p)))
        return np.asarray(self._ellipse_jacobian(x)) @ d_state

    # -- solving --------------------------------------------------------------------------------

    def initial_guess(self, parameters: np.ndarray) -> np.ndarray:
        """The linear model's orbit at the collocation phases: y0 + Re(Y e^{iθ}) and w0 + Re(W e^{iθ})."""
        return self._linear_guesses(np.atleast_2d(np.asarray(parameters, dtype=float)))[0][0]

    def _linear_guesses(self, designs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each design's linear orbit at the collocation phases (the unknowns x, one row per design)
        and whether its equilibrium is stable, from one :class:`~pneuvib.linear.linear_batch.LinearBatch`."""
        from pneuvib.linear.linear_batch import LinearBatch

        batch = LinearBatch(self.dynamics, designs)
        phases = np.exp(1j * self.theta)
        k = len(designs)
        poses = batch.equilibrium[:, None, :] + np.real(phases[None, :, None] * batch.amplitudes[:, None, :])
        pressures = batch.auxiliary_mean[:, None, :] + np.real(phases[None, :, None] * batch.auxiliary_amplitudes[:, None, :])
        return np.concatenate([poses.reshape(k, -1), pressures.reshape(k, -1)], axis=1), batch.stable

    def solve(
        self,
        parameters: Optional[np.ndarray] = None,
        guess: Optional[np.ndarray] = None,
        *,
        sensitivities: bool = True,
        external: Optional[np.ndarray] = None,
    ) -> PeriodicSteadyState:
        """The periodic orbit at p (default: the machine's nominal parameters), from the linear
        model's orbit or from ``guess`` (the unknowns x of a neighbour's :attr:`PeriodicSteadyState.state`).

        ``external`` adds generalised forces on the platform's coordinates at the samples (a load
        the machine carries, such as its bed of material, in the chart's coordinates: force [N] on
        a position, moment [N m] on an angle), shape (samples, coordinates), at the phases θ_j.
        A failed solve still returns the last iterate, with its status. ``sensitivities=False``
        leaves the ellipse's sensitivities out (NaN); with ``external`` they are the orbit's at
        that load held fixed.

        Raises:
            InputError: ``external`` not of shape (samples, coordinates) or not finite.
        """
        p = nominal_vector(self.machine) if parameters is None else np.asarray(parameters, dtype=float)
        guess = None if guess is None else np.asarray(guess, dtype=float).reshape(1, -1)
        if external is not None:
            external = np.asarray(external, dtype=float)
            if external.shape != (self.samples, self.coordinates) or not np.all(np.isfinite(external)):
                raise InputError(
                    "external", f"shape {external.shape}", f"finite generalised forces of shape ({self.samples}, {self.coordinates})"
                )
        return self._solve_chunk(p[None, :], sensitivities, guess, external)[0]

    def solve_batch(self, designs: np.ndarray, *, sensitivities: bool = False, chunk: int = BATCH_CHUNK) -> list[PeriodicSteadyState]:
        """The orbits of many designs p of this machine (rows of ``designs``), in order.

        Newton's method with the exact Jacobian on ``chunk`` designs at once: their M samples go
        through the reduced dynamics in one mapped call per iteration, and each design steps
        (and stops, at the same ``abstol`` as :meth:`solve`) on its own, from the linear model's
        orbit (the designs' linear models solved together). A design that does not converge
        keeps its last iterate and status, as :meth:`solve` does.
        """
        designs = np.atleast_2d(np.asarray(designs, dtype=float))
        results: list[PeriodicSteadyState] = []
        for begin in range(0, len(designs), chunk):
            results += self._solve_chunk(designs[begin : begin + chunk], sensitivities)
        return results

    def steady_state(self, state: PeriodicSteadyState) -> SteadyState:
        """An orbit as the one steady-state result (:class:`~pneuvib.steady_state.steady_motion.SteadyState`)."""
        chart = self.dynamics.chart
        return SteadyState(
            method="periodic",
            period=state.period,
            cm_axes=chart.cm_axes,
            tilt_axis=chart.tilt_axis,
            turn_axes=chart.turn_axes,
            details={"collocation_residual": state.residual, "newton_iterations": state.iterations},
        )

    def _solve_chunk(
        self, designs: np.ndarray, sensitivities: bool, guess: Optional[np.ndarray] = None, external: Optional[np.ndarray] = None
    ) -> list[PeriodicSteadyState]:
        start, start_evaluations = clock.perf_counter(), self.dynamics.evaluations
        n, m, a = self.coordinates, self.samples, self.auxiliary_size
        tolerance, limit = self.solver_options["abstol"], self.solver_options["max_iter"]
        if guess is None:
            x, stable = self._linear_guesses(designs)
        else:
            x, stable = guess.copy(), [None] * len(designs)
        iterations = np.zeros(len(designs), dtype=int)
        values = np.zeros((len(designs), self.state_size))
        jacobians = np.zeros((len(designs), self.state_size, self.state_size))
        active = np.arange(len(designs))
        while len(active):
            with interruptible():
                value, d_x = self.batch_residual(x[active], designs[active])
            if external is not None:  # the load on the platform: applied, it needs that much less of the legs
                value[:, : n * m] -= external.reshape(n * m) / self.moving_mass
            values[active], jacobians[active] = value, d_x
            converged = np.max(np.abs(value), axis=1) <= tolerance
            stepping = ~converged & (iterations[active] < limit) & np.all(np.isfinite(value), axis=1)
            chosen = active[stepping]
            if len(chosen):
                x[chosen] -= np.linalg.solve(d_x[stepping], value[stepping][..., None])[..., 0]
                iterations[chosen] += 1
            active = chosen
        wall = (clock.perf_counter() - start) / len(designs)
        evaluations = (self.dynamics.evaluations - start_evaluations) // len(designs)
        poses = x[:, : n * m].reshape(-1, m, n)
        harmonics = 2.0 / m * np.einsum("j,kjc->kc", np.exp(-1j * self.theta), poses)  # c = (2/M) Σ y e^{−iθ}
        x_axis, z_axis = self.dynamics.chart.cm_axes[0], self.dynamics.chart.cm_axes[2]
        amplitudes, angles = np.abs(harmonics[:, [x_axis, z_axis]]), np.angle(harmonics[:, [x_axis, z_axis]])
        axes = principal_axes(amplitudes[:, 0], angles[:, 0], amplitudes[:, 1], angles[:, 1])
        q = self.dynamics.chart.states(poses.reshape(-1, n), np.zeros((len(designs) * m, n)))[0]
        strokes = q[:, np.asarray(self.dynamics.slide_q, dtype=int)].reshape(len(designs), m, self.n_legs)
        results = []
        for i, p in enumerate(designs):
            residual = float(np.max(np.abs(values[i])))
            finite = bool(np.all(np.isfinite(values[i])))
            success = finite and residual <= tolerance
            derivatives = (
                self.sensitivities(x[i], p, jacobians[i]) if success and sensitivities else np.full((len(ELLIPSE_OUTPUTS), 5), np.nan)
            )
            ellipse = Ellipse(
                xa=float(amplitudes[i, 0]),
                za=float(amplitudes[i, 1]),
                phase_x=float(angles[i, 0]),
                phase_z=float(angles[i, 1]),
                a=float(axes[0][i]),
                b=float(axes[1][i]),
                alpha=float(axes[2][i]),
            )
            results.append(
                PeriodicSteadyState(
                    ellipse=ellipse,
                    mean=poses[i][:, self.cm_axes].mean(axis=0),
                    samples=poses[i],
                    first_harmonics=harmonics[i],
                    auxiliary=x[i, n * m :].reshape(m, a),
                    state=x[i].copy(),
                    parameters=p.copy(),
                    sensitivities=derivatives,
                    strokes=strokes[i],
                    status="success" if success else ("not finite" if not finite else "max_iter reached"),
                    success=success,
                    iterations=int(iterations[i]),
                    residual=residual,
                    evaluations=evaluations,
                    wall_s=wall,
                    stable=None if stable[i] is None else bool(stable[i]),
                )
            )
        return results
