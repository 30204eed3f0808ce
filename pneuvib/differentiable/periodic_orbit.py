"""The periodic steady state as a CasADi NLP: Fourier collocation over one period, solved by IPOPT.

The platform pose over a period is represented by its values Y at M = 2H + 1
equally spaced phases θ_j = 2πj/M (a trigonometric interpolant of H
harmonics, periodic by construction). With D the spectral derivative
d/dθ, the rates and accelerations are ω D Y and ω² D² Y, and the
collocation residual

    R_j(Y, p) = ω² (D² Y)_j − ÿ(Y_j, ω (D Y)_j, θ_j / ω; p) = 0

is a square system in Y, solved as an NLP by IPOPT with the exact Jacobian
of the reduced dynamics (:mod:`reduced_machine_dynamics`, all M samples in one
batched call), starting from the linear model's orbit. No transient is
simulated. The ellipse is a named CasADi Function of Y, and its sensitivities
to p follow from the implicit function theorem, dY/dp = −R_Y⁻¹ R_p.
"""

from __future__ import annotations

import time as clock
from dataclasses import dataclass
from typing import Optional

import casadi
import numpy as np

from pneuvib.differentiable.casadi_callbacks import JacobianCallback
from pneuvib.differentiable.reduced_machine_dynamics import PARAMETER_NAMES, ReducedMachineDynamics, nominal_parameters
from pneuvib.machine.parameters import Machine
from pneuvib.steady_state.ellipse import Ellipse

ELLIPSE_OUTPUTS = ("xa", "za", "phase_x", "phase_z", "a", "b", "alpha")
DEFAULT_SOLVER_OPTIONS = {
    "ipopt.print_level": 0,
    "ipopt.sb": "yes",
    "print_time": False,
    "ipopt.hessian_approximation": "limited-memory",
    "ipopt.tol": 1e-9,
    "ipopt.constr_viol_tol": 1e-9,  # [m/s²], against accelerations of tens of m/s²
}


def spectral_derivative(samples: int) -> np.ndarray:
    """d/dθ of the trigonometric interpolant through ``samples`` (odd) equally spaced values."""
    wavenumbers = np.fft.fftfreq(samples, d=1.0 / samples)
    identity = np.eye(samples)
    return np.real(np.fft.ifft(1j * wavenumbers[:, None] * np.fft.fft(identity, axis=0), axis=0))


def block_diagonal(blocks: np.ndarray) -> np.ndarray:
    """The block-diagonal matrix of a stack of m (r, c) blocks, shape (m r, m c)."""
    m, rows, columns = blocks.shape
    result = np.zeros((m, rows, m, columns))
    result[np.arange(m), :, np.arange(m), :] = blocks
    return result.reshape(m * rows, m * columns)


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
    """A periodic orbit found by collocation.

    Attributes:
        ellipse: First-harmonic CM ellipse (world x–z plane).
        mean: Centre of oscillation (x̄, z̄) [m], shape (2,).
        samples: Pose samples Y over one period, shape (M, 3).
        parameters: p = (F0, Δφ, k, c, ω).
        sensitivities: ∂(xa, za, φx, φz, a, b, α1)/∂p, shape (7, 5).
        strokes: Leg strokes at the samples [m], shape (M, n_legs).
        status: IPOPT's return status.
        success: IPOPT converged.
        iterations: IPOPT iterations.
        residual: Largest collocation residual [m/s²].
        evaluations: Reduced-dynamics evaluations (each with its Jacobian).
        wall_s: Wall time [s].
    """

    ellipse: Ellipse
    mean: np.ndarray
    samples: np.ndarray
    parameters: np.ndarray
    sensitivities: np.ndarray
    strokes: np.ndarray
    status: str
    success: bool
    iterations: int
    residual: float
    evaluations: int
    wall_s: float

    def sensitivity(self, output: str, parameter: str) -> float:
        """∂output/∂parameter, by names from ELLIPSE_OUTPUTS and PARAMETER_NAMES."""
        return float(self.sensitivities[ELLIPSE_OUTPUTS.index(output), PARAMETER_NAMES.index(parameter)])


class PeriodicOrbit:
    """Collocation of the periodic steady state, as named CasADi Functions.

    Args:
        machine: The machine (linear springs, ideal drive).
        harmonics: H, harmonics kept (M = 2H + 1 collocation points).
        solver_options: Options passed straight to ``casadi.nlpsol(..., "ipopt", ...)``,
            on top of :data:`DEFAULT_SOLVER_OPTIONS`.
    """

    def __init__(self, machine: Machine, *, harmonics: int = 3, solver_options: Optional[dict] = None):
        self.machine = machine
        self.dynamics = ReducedMachineDynamics(machine)
        self.samples = 2 * harmonics + 1
        self.theta = 2.0 * np.pi * np.arange(self.samples) / self.samples
        self.derivative = spectral_derivative(self.samples)
        self.second_derivative = self.derivative @ self.derivative
        self.n_legs = len(machine.legs)
        self.residual = JacobianCallback(
            "collocation_residual_and_strokes", [3 * self.samples, 5], 3 * self.samples + self.samples * self.n_legs, self._residual
        )
        self.ellipse = ellipse_function(self.samples)
        symbol = casadi.MX.sym("Y", 3 * self.samples)
        self._ellipse_jacobian = casadi.Function("ellipse_jacobian", [symbol], [casadi.jacobian(self.ellipse(symbol), symbol)])
        self.solver_options = {**DEFAULT_SOLVER_OPTIONS, **(solver_options or {})}
        y = casadi.MX.sym("Y", 3 * self.samples)
        p = casadi.MX.sym("p", 5)
        self.solver = casadi.nlpsol(
            "periodic_orbit", "ipopt", {"x": y, "p": p, "f": 0, "g": self.collocation(y, p)}, self.solver_options
        )

    def collocation(self, y, p):
        """The collocation residual R(Y, p) (CasADi expression)."""
        return self.residual(y, p)[: 3 * self.samples]

    def strokes(self, y, p):
        """Leg strokes at the samples, sample-major (CasADi expression) [m]."""
        return self.residual(y, p)[3 * self.samples :]

    def _residual(self, y: np.ndarray, p: np.ndarray):
        """[R(Y, p); strokes(Y)] with their Jacobians [∂/∂Y, ∂/∂p]."""
        m, n_legs = self.samples, self.n_legs
        omega = p[4]
        poses = y.reshape(m, 3)
        phase_rates, phase_accelerations = self.derivative @ poses, self.second_derivative @ poses  # d/dθ, d²/dθ²
        r = self.dynamics.evaluate_samples(poses, omega * phase_rates, self.theta / omega, p)
        residual = omega**2 * phase_accelerations - r.acceleration
        # ∂R_j/∂Y_k = ω² D²_jk I − ω D_jk ∂ÿ_j/∂ẏ − δ_jk ∂ÿ_j/∂y
        d_y = np.kron(omega**2 * self.second_derivative, np.eye(3))
        d_y -= omega * np.einsum("jk,jab->jakb", self.derivative, r.d_rate).reshape(3 * m, 3 * m)
        d_y -= block_diagonal(r.d_pose)
        d_p = -r.d_parameters
        d_p[:, :, 4] += (
            2.0 * omega * phase_accelerations
            - np.einsum("jab,jb->ja", r.d_rate, phase_rates)
            + r.d_time * (self.theta / omega**2)[:, None]
        )
        value = np.r_[residual.ravel(), r.strokes.ravel()]
        d_value_y = np.vstack([d_y, block_diagonal(r.d_strokes)])
        d_value_p = np.vstack([d_p.reshape(3 * m, 5), np.zeros((m * n_legs, 5))])
        return value, [d_value_y, d_value_p]

    def initial_guess(self, parameters: np.ndarray) -> np.ndarray:
        """The linear model's orbit y0 + Re(Y e^{iθ}) at the collocation phases."""
        from pneuvib.linear.linear_model import LinearModel  # the linear model is built on this package's dynamics

        response = LinearModel(self.machine, parameters, dynamics=self.dynamics).response()
        orbit = response.equilibrium + np.real(np.outer(np.exp(1j * self.theta), response.amplitudes))
        return orbit.ravel()

    def solve(self, parameters: Optional[np.ndarray] = None, guess: Optional[np.ndarray] = None) -> PeriodicSteadyState:
        """The periodic orbit at p (default: the machine's nominal parameters).

        A failed solve still returns the last iterate, with its status.
        """
        p = nominal_parameters(self.machine) if parameters is None else np.asarray(parameters, dtype=float)
        start_evaluations = self.dynamics.evaluations
        start = clock.perf_counter()
        x0 = self.initial_guess(p) if guess is None else np.asarray(guess, dtype=float).ravel()
        result = self.solver(x0=x0, p=p, lbg=0.0, ubg=0.0)
        stats = self.solver.stats()
        y = np.array(result["x"]).ravel()
        value, (d_all_y, d_all_p) = self.residual.value_and_jacobians(y, p)
        n = 3 * self.samples
        residual, strokes = value[:n], value[n:].reshape(self.samples, self.n_legs)
        sensitivity_y = -np.linalg.solve(d_all_y[:n], d_all_p[:n])
        ellipse_jacobian = self.ellipse_jacobian(y)
        values = np.array(self.ellipse(y)).ravel()
        poses = y.reshape(self.samples, 3)
        return PeriodicSteadyState(
            ellipse=Ellipse(*values),
            mean=poses[:, :2].mean(axis=0),
            samples=poses,
            parameters=p,
            sensitivities=ellipse_jacobian @ sensitivity_y,
            strokes=strokes,
            status=stats["return_status"],
            success=bool(stats["success"]),
            iterations=int(stats["iter_count"]),
            residual=float(np.max(np.abs(residual))),
            evaluations=self.dynamics.evaluations - start_evaluations,
            wall_s=clock.perf_counter() - start,
        )

    def ellipse_jacobian(self, y: np.ndarray) -> np.ndarray:
        """∂ellipse/∂Y at y, shape (7, 3 M)."""
        return np.array(self._ellipse_jacobian(y))
