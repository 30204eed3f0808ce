"""The periodic steady state by Fourier collocation over one period, solved by Newton's method.

The platform pose over a period is represented by its values Y at M = 2H + 1
equally spaced phases θ_j = 2πj/M (a trigonometric interpolant of H
harmonics, periodic by construction), and so are the chambers' pressures W
when the drive is valve-fed. With D the spectral derivative d/dθ, the rates
and accelerations are ω D Y and ω² D² Y, and the collocation residual

    R_j = ω² (D² Y)_j − ÿ(Y_j, ω (D Y)_j, θ_j / ω, W_j; p),
    S_j = [ω (D W)_j − ẇ(Y_j, ω (D Y)_j, θ_j / ω, W_j; p)] / (ω p_atm),

is a square system in (Y, W), solved by ``casadi.rootfinder`` (Newton's
method) with the exact Jacobian of the reduced dynamics
(:mod:`pneuvib.dynamics.reduced_machine_dynamics`, all M samples in one
batched call), starting from the linear model's orbit. No transient is
simulated. The ellipse is a named CasADi Function of Y, and its sensitivities
to p come from CasADi's derivative of the rootfinder (the implicit function
theorem). Many designs of one geometry are solved together by
:meth:`PeriodicOrbit.solve_batch`: Newton's method with the same exact
Jacobian, their samples batched through the reduced dynamics. S is scaled by ω p_atm so that one tolerance serves both: 1e-9 is
1e-9 m/s² of acceleration and 1e-9 p_atm of pressure change per radian. A
valve-fed drive's pressures have sharp features where the valve saturates,
so its orbits keep more harmonics by default (``CHAMBER_HARMONICS``).
"""

from __future__ import annotations

import time as clock
from dataclasses import dataclass
from typing import Optional

import casadi
import numpy as np

from pneuvib.dynamics.jacobian_callback import JacobianCallback
from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.ellipse.ellipse import ELLIPSE_OUTPUTS, Ellipse, principal_axes
from pneuvib.forces.leg_force_law import compiles
from pneuvib.interruption import interruptible
from pneuvib.linear.linear_model import LinearModel, growing_modes
from pneuvib.machine.design_parameters import NAMES, nominal_vector
from pneuvib.machine.parameters import Machine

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
    "abstol": 1e-9,  # [m/s², Pa/s] largest residual, against accelerations of tens of m/s²
    "max_iter": 30,
    "error_on_fail": False,
}
BATCH_CHUNK = 64  # designs solved together by solve_batch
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


def ellipse_function(samples: int) -> casadi.Function:
    """CasADi Function 'ellipse': Y (3 M, pose samples interleaved) → (xa, za, φx, φz, a, b, α1)."""
    y = casadi.MX.sym("Y", 3 * samples)
    theta = 2.0 * np.pi * np.arange(samples) / samples
    cos, sin = np.cos(theta), np.sin(theta)
    outputs = []
    coefficients = []
    for axis in (0, 1):
        values = y[axis::3]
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
        mean: Centre of oscillation (x̄, z̄) [m], shape (2,).
        samples: Pose samples Y over one period, shape (M, 3).
        auxiliary: The chambers' pressures W at the samples [Pa abs], shape (M, a).
        state: The collocation's unknowns (Y then W, flattened), a warm start for a neighbour.
        parameters: p = (F0, Δφ, k, c, ω).
        sensitivities: ∂ellipse/∂p in ``ELLIPSE_OUTPUTS`` × ``NAMES`` order, shape (7, 5).
        strokes: Leg strokes at the samples [m], shape (M, n_legs).
        status: The rootfinder's return status.
        success: Newton converged.
        iterations: Newton iterations.
        residual: Largest collocation residual [m/s²; the pressures' scaled, see the module].
        evaluations: Reduced-dynamics evaluations (each with its Jacobian).
        wall_s: Wall time [s].
        stable: Whether the static equilibrium the orbit is about is stable, from the linear model
            that gave the start (no damped mode grows); None for an orbit solved from a given guess.
    """

    ellipse: Ellipse
    mean: np.ndarray
    samples: np.ndarray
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

    def sensitivity(self, output: str, parameter: str) -> float:
        """∂output/∂parameter, by names from ``ELLIPSE_OUTPUTS`` and ``NAMES``."""
        return float(self.sensitivities[ELLIPSE_OUTPUTS.index(output), NAMES.index(parameter)])


class PeriodicOrbit:
    """Collocation of the periodic steady state, as named CasADi Functions.

    Args:
        machine: The machine (any spring and drive model).
        harmonics: H, harmonics kept (M = 2H + 1 collocation points); None takes
            ``DEFAULT_HARMONICS``, or ``CHAMBER_HARMONICS`` for a valve-fed drive and ``GAS_HARMONICS`` for
            gas springs (:func:`default_harmonics`).
        solver_options: Options passed straight to ``casadi.rootfinder(..., "newton", ...)``,
            on top of :data:`DEFAULT_SOLVER_OPTIONS`.
    """

    def __init__(self, machine: Machine, *, harmonics: Optional[int] = None, solver_options: Optional[dict] = None):
        self.machine = machine
        self.dynamics = ReducedMachineDynamics(machine)
        if harmonics is None:
            harmonics = default_harmonics(self.dynamics.law)
        self.samples = 2 * harmonics + 1
        self.auxiliary_size = self.dynamics.auxiliary_size
        self.state_size = (3 + self.auxiliary_size) * self.samples
        self.theta = 2.0 * np.pi * np.arange(self.samples) / self.samples
        self.derivative = spectral_derivative(self.samples)
        self.second_derivative = self.derivative @ self.derivative
        self.n_legs = len(machine.legs)
        self.pressure_scale = machine.pneumatics.atmospheric_pressure  # [Pa]
        self.residual = JacobianCallback(
            "collocation_residual_and_strokes",
            [self.state_size, 5],
            self.state_size + self.samples * self.n_legs,
            self.residual_and_jacobians,
        )
        self.ellipse_of_poses = ellipse_function(self.samples)
        x, p = casadi.MX.sym("x", self.state_size), casadi.MX.sym("p", 5)
        self.ellipse = casadi.Function("ellipse", [x], [self.ellipse_of_poses(x[: 3 * self.samples])], ["x"], ["ellipse"])
        self.solver_options = {**DEFAULT_SOLVER_OPTIONS, **(solver_options or {})}
        residual = casadi.Function("collocation", [x, p], [self.collocation(x, p)], ["x", "p"], ["residual"])
        self.solver = casadi.rootfinder("periodic_orbit", "newton", residual, self.solver_options)
        guess = casadi.MX.sym("guess", self.state_size)
        solution = self.solver(guess, p)
        self._sensitivity = casadi.Function("ellipse_sensitivity", [guess, p], [casadi.jacobian(self.ellipse(solution), p)])

    def collocation(self, x, p):
        """The collocation residual (R, S) at the unknowns x = (Y, W) (CasADi expression)."""
        return self.residual(x, p)[: self.state_size]

    def strokes(self, x, p):
        """Leg strokes at the samples, sample-major (CasADi expression) [m]."""
        return self.residual(x, p)[self.state_size :]

    def residual_value(self, x: np.ndarray, p: np.ndarray, dynamics: ReducedMachineDynamics) -> np.ndarray:
        """[R; S; strokes] alone, with another machine's ``dynamics`` (the same legs and chambers):
        the design problems' differences in the machine's own values."""
        return self.residual_and_jacobians(x, p, dynamics, jacobians=False)

    def residual_and_jacobians(
        self, x: np.ndarray, p: np.ndarray, dynamics: Optional[ReducedMachineDynamics] = None, *, jacobians: bool = True
    ):
        """[R; S; strokes] with their Jacobians [∂/∂x, ∂/∂p]."""
        found = self.batch_residual(np.reshape(x, (1, -1)), np.reshape(p, (1, -1)), dynamics, jacobians=jacobians)
        return found[0] if not jacobians else (found[0][0], [found[1][0][0], found[1][1][0]])

    def batch_residual(self, x: np.ndarray, p: np.ndarray, dynamics: Optional[ReducedMachineDynamics] = None, *, jacobians: bool = True):
        """[R; S; strokes] of K designs at once, x (K, state_size) and p (K, 5): shape (K, outputs), and
        with ``jacobians`` their Jacobians [∂/∂x (K, outputs, state_size), ∂/∂p (K, outputs, 5)]; the
        reduced dynamics evaluated at all K M samples in one batched call."""
        m, n_legs, a = self.samples, self.n_legs, self.auxiliary_size
        k = len(x)
        omega = p[:, 4]
        poses = x[:, : 3 * m].reshape(k, m, 3)
        pressures = x[:, 3 * m :].reshape(k, m, a)
        phase_rates = np.einsum("jl,Klc->Kjc", self.derivative, poses)  # d/dθ
        phase_accelerations = np.einsum("jl,Klc->Kjc", self.second_derivative, poses)  # d²/dθ²
        pressure_rates = np.einsum("jl,Klc->Kjc", self.derivative, pressures)
        times = self.theta[None, :] / omega[:, None]
        r = (dynamics or self.dynamics).evaluate_samples(
            poses.reshape(k * m, 3),
            (omega[:, None, None] * phase_rates).reshape(k * m, 3),
            times.ravel(),
            np.repeat(p, m, axis=0),
            pressures.reshape(k * m, a) if a else None,
        )

        def per_design(values):  # (K M, ...) → (K, M, ...)
            return values.reshape(k, m, *values.shape[1:])

        w2 = (omega**2)[:, None, None]
        residual = w2 * phase_accelerations - per_design(r.acceleration)
        auxiliary_residual = omega[:, None, None] * pressure_rates - per_design(r.auxiliary_rate)
        scale = 1.0 / (omega * self.pressure_scale)
        value = np.concatenate(
            [
                residual.reshape(k, 3 * m),
                (scale[:, None, None] * auxiliary_residual).reshape(k, a * m),
                per_design(r.strokes).reshape(k, m * n_legs),
            ],
            axis=1,
        )
        if not jacobians:
            return value
        d_rate, d_pose = per_design(r.d_rate), per_design(r.d_pose)
        w1 = omega[:, None, None]
        # ∂R_j/∂Y_k = ω² D²_jk I − ω D_jk ∂ÿ_j/∂ẏ − δ_jk ∂ÿ_j/∂y;  ∂R_j/∂W_k = −δ_jk ∂ÿ_j/∂w
        d_y = w2 * np.kron(self.second_derivative, np.eye(3))[None]
        d_y = d_y - w1 * np.einsum("jl,Kjab->Kjalb", self.derivative, d_rate).reshape(k, 3 * m, 3 * m)
        d_y = d_y - block_diagonal(d_pose)
        d_w = -block_diagonal(per_design(r.d_auxiliary))
        # ∂S_j/∂Y_k = −ω D_jk ∂ẇ_j/∂ẏ − δ_jk ∂ẇ_j/∂y;  ∂S_j/∂W_k = ω D_jk I − δ_jk ∂ẇ_j/∂w
        auxiliary_d_rate = per_design(r.auxiliary_d_rate)
        s_scale = scale[:, None, None]
        s_y = s_scale * (
            -w1 * np.einsum("jl,Kjab->Kjalb", self.derivative, auxiliary_d_rate).reshape(k, a * m, 3 * m)
            - block_diagonal(per_design(r.auxiliary_d_pose))
        )
        s_w = s_scale * (w1 * np.kron(self.derivative, np.eye(a))[None] - block_diagonal(per_design(r.auxiliary_d_auxiliary)))
        theta_term = (self.theta[None, :] / omega[:, None] ** 2)[:, :, None]
        d_p = -per_design(r.d_parameters)
        d_p[..., 4] += 2.0 * w1 * phase_accelerations - np.einsum("Kjab,Kjb->Kja", d_rate, phase_rates) + per_design(r.d_time) * theta_term
        s_p = -per_design(r.auxiliary_d_parameters)
        s_p[..., 4] += (
            pressure_rates - np.einsum("Kjab,Kjb->Kja", auxiliary_d_rate, phase_rates) + per_design(r.auxiliary_d_time) * theta_term
        )
        s_p = s_scale[..., None] * s_p
        s_p[..., 4] -= auxiliary_residual * (scale / omega)[:, None, None]  # the scale's own ∂/∂ω
        strokes_x = np.concatenate([block_diagonal(per_design(r.d_strokes)), np.zeros((k, m * n_legs, a * m))], axis=2)
        d_value_x = np.concatenate([np.concatenate([d_y, d_w], axis=2), np.concatenate([s_y, s_w], axis=2), strokes_x], axis=1)
        d_value_p = np.concatenate([d_p.reshape(k, 3 * m, 5), s_p.reshape(k, a * m, 5), np.zeros((k, m * n_legs, 5))], axis=1)
        return value, [d_value_x, d_value_p]

    def initial_guess(self, parameters: np.ndarray) -> np.ndarray:
        """The linear model's orbit at the collocation phases: y0 + Re(Y e^{iθ}) and w0 + Re(W e^{iθ})."""
        return self._linear_orbit(LinearModel(self.machine, parameters, dynamics=self.dynamics))

    def _linear_orbit(self, model: LinearModel) -> np.ndarray:
        """:meth:`initial_guess` from the design's linear model."""
        response = model.response()
        phases = np.exp(1j * self.theta)
        orbit = response.equilibrium + np.real(np.outer(phases, response.amplitudes))
        pressures = response.auxiliary_mean + np.real(np.outer(phases, response.auxiliary_amplitudes))
        return np.r_[orbit.ravel(), pressures.ravel()]

    def solve(
        self, parameters: Optional[np.ndarray] = None, guess: Optional[np.ndarray] = None, *, sensitivities: bool = True
    ) -> PeriodicSteadyState:
        """The periodic orbit at p (default: the machine's nominal parameters).

        A failed solve still returns the last iterate, with its status. ``sensitivities=False``
        leaves the ellipse's sensitivities out (NaN), for batches that do not need them.
        """
        p = nominal_vector(self.machine) if parameters is None else np.asarray(parameters, dtype=float)
        start_evaluations = self.dynamics.evaluations
        start = clock.perf_counter()
        stable = None
        if guess is None:
            model = LinearModel(self.machine, p, dynamics=self.dynamics)
            x0, stable = self._linear_orbit(model), not growing_modes(model.damped_modes())
        else:
            x0 = np.asarray(guess, dtype=float).ravel()
        with interruptible():
            x = np.array(self.solver(x0, p)).ravel()
        stats = self.solver.stats()
        success = bool(stats.get("success", False))
        derivatives = np.array(self._sensitivity(x, p)) if success and sensitivities else np.full((len(ELLIPSE_OUTPUTS), 5), np.nan)
        value, _ = self.residual.value_and_jacobians(x, p)
        n, m = self.state_size, self.samples
        poses = x[: 3 * m].reshape(m, 3)
        return PeriodicSteadyState(
            ellipse=Ellipse.from_vector(np.array(self.ellipse(x)).ravel()),
            mean=poses[:, :2].mean(axis=0),
            samples=poses,
            auxiliary=x[3 * m :].reshape(m, self.auxiliary_size),
            state=x,
            parameters=p,
            sensitivities=derivatives,
            strokes=value[n:].reshape(m, self.n_legs),
            status=str(stats.get("return_status", "")),
            success=success,
            iterations=int(stats.get("iter_count", stats.get("n_iter", -1))),
            residual=float(np.max(np.abs(value[:n]))),
            evaluations=self.dynamics.evaluations - start_evaluations,
            wall_s=clock.perf_counter() - start,
            stable=stable,
        )

    def solve_batch(self, designs: np.ndarray, *, sensitivities: bool = False, chunk: int = BATCH_CHUNK) -> list[PeriodicSteadyState]:
        """The orbits of many designs p of this geometry (rows of ``designs``), in order.

        Newton's method with the exact Jacobian on ``chunk`` designs at once: their M samples go
        through the reduced dynamics in one batched call per iteration, and each design steps
        (and stops, at the same ``abstol`` as :meth:`solve`) on its own, from the linear model's
        orbit (the designs' linear models solved together). A design that does not converge
        keeps its last iterate and status, as :meth:`solve` does.
        """
        designs = np.atleast_2d(np.asarray(designs, dtype=float))
        results: list[PeriodicSteadyState] = []
        for begin in range(0, len(designs), chunk):
            results += self._solve_chunk(designs[begin : begin + chunk], sensitivities)
        return results

    def _linear_guesses(self, designs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each design's linear orbit at the collocation phases, y0 + Re(Y e^{iθ}) and w0 + Re(W e^{iθ})
        (the unknowns x, one row per design), and whether its equilibrium is stable: from one compiled
        :class:`~pneuvib.linear.linear_batch.LinearBatch` where the compiled dynamics reach (linear or
        gas springs, the ideal drive), else from the designs' linear models solved together."""
        if compiles(self.machine):
            from pneuvib.linear.linear_batch import LinearBatch

            batch = LinearBatch(self.dynamics, designs)
            phases = np.exp(1j * self.theta)
            x = (batch.equilibrium[:, None, :] + np.real(phases[None, :, None] * batch.amplitudes[:, None, :])).reshape(len(designs), -1)
            return x, batch.stable
        models = LinearModel.for_designs(self.machine, designs, dynamics=self.dynamics)
        return np.array([self._linear_orbit(model) for model in models]), np.array([not growing_modes(m.damped_modes()) for m in models])

    def _solve_chunk(self, designs: np.ndarray, sensitivities: bool) -> list[PeriodicSteadyState]:
        start, start_evaluations = clock.perf_counter(), self.dynamics.evaluations
        n, m = self.state_size, self.samples
        tolerance, limit = self.solver_options["abstol"], self.solver_options["max_iter"]
        x, stable = self._linear_guesses(designs)
        iterations = np.zeros(len(designs), dtype=int)
        active = np.arange(len(designs))
        values = np.zeros((len(designs), n + m * self.n_legs))
        while len(active):
            with interruptible():
                value, (d_x, _) = self.batch_residual(x[active], designs[active])
            values[active] = value
            residual = value[:, :n]
            converged = np.max(np.abs(residual), axis=1) <= tolerance
            stepping = ~converged & (iterations[active] < limit) & np.all(np.isfinite(residual), axis=1)
            chosen = active[stepping]
            if len(chosen):
                x[chosen] -= np.linalg.solve(d_x[stepping][:, :n, :], residual[stepping][..., None])[..., 0]
                iterations[chosen] += 1
            active = chosen
        wall = (clock.perf_counter() - start) / len(designs)
        evaluations = (self.dynamics.evaluations - start_evaluations) // len(designs)
        poses = x[:, : 3 * m].reshape(-1, m, 3)
        harmonics = (
            2.0 / m * np.einsum("j,kjc->kc", np.exp(-1j * self.theta), poses[:, :, :2])
        )  # c = (2/M) Σ y e^{−iθ}, as the ellipse Function's
        amplitudes, angles = np.abs(harmonics), np.angle(harmonics)
        axes = principal_axes(amplitudes[:, 0], angles[:, 0], amplitudes[:, 1], angles[:, 1])
        results = []
        for i, p in enumerate(designs):
            residual = float(np.max(np.abs(values[i, :n])))
            success = residual <= tolerance
            derivatives = np.array(self._sensitivity(x[i], p)) if success and sensitivities else np.full((len(ELLIPSE_OUTPUTS), 5), np.nan)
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
                    mean=poses[i, :, :2].mean(axis=0),
                    samples=poses[i],
                    auxiliary=x[i, 3 * m :].reshape(m, self.auxiliary_size),
                    state=x[i].copy(),
                    parameters=p.copy(),
                    sensitivities=derivatives,
                    strokes=values[i, n:].reshape(m, self.n_legs),
                    status="success" if success else "max_iter reached",
                    success=success,
                    iterations=int(iterations[i]),
                    residual=residual,
                    evaluations=evaluations,
                    wall_s=wall,
                    stable=bool(stable[i]),
                )
            )
        return results
