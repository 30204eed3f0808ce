"""The periodic orbit of a machine's compiled reduced dynamics, in any number of coordinates.

The same Fourier collocation as :mod:`pneuvib.steady_state.periodic_orbit` (see its notes: the
pose at M = 2H + 1 equally spaced phases θ_j = 2πj/M, rates ω D Y and accelerations ω² D² Y by
the spectral derivative D), written on the compiled SX dynamics
(:class:`~pneuvib.dynamics.reduced_expressions.CompiledFunctions`: a planar machine's three
coordinates or a spatial machine's six, y = (x, y, z, rotation vector)) in inverse-dynamics form:
the residual is the generalised force that the collocated motion lacks,

    G_j = Qᵀ (RNEA(q, v, Q ÿ_j + b) − τ)(y_j, ẏ_j, ÿ_j, θ_j/ω; p) = M_r(y_j) (ÿ_j − ÿ(y_j, ẏ_j, θ_j/ω; p)),

per kilogram of the moving mass, so no mass matrix is inverted. Newton's method solves G = 0 with
its exact Jacobian, assembled by the chain rule from each sample's (one mapped call of
``inverse_dynamics_jacobians``, CasADi's AD):

    ∂G_j/∂Y_k = δ_jk ∂G/∂y + ω D_jk ∂G/∂ẏ + ω² (D²)_jk M_r,

starting from a guess, the linear model's orbit. It covers what the compiled dynamics cover:
linear or gas springs and the ideal drive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pneuvib.machine.design_parameters import OMEGA
from pneuvib.interruption import interruptible
from pneuvib.steady_state.periodic_orbit import (
    DEFAULT_HARMONICS,
    block_diagonal,
    spectral_derivative,
)

TOLERANCE = 1e-9  # [m/s²] largest residual per kilogram, as the planar collocation's
ITERATIONS = 30


@dataclass(frozen=True)
class ReducedOrbit:
    """A periodic orbit at the collocation phases (also when Newton did not converge: its last iterate).

    Attributes:
        theta: The phases θ_j = ω t_j [rad], shape (M,).
        poses: The pose y at each phase, shape (M, n).
        rates: ẏ = ω D Y at each phase, shape (M, n).
        first_harmonics: c with y ≈ ȳ + Re(c e^{iθ}), complex, shape (n,).
        mean: ȳ, shape (n,).
        residual: The largest residual, force per kilogram of the moving mass [m/s²].
        converged: The residual is within the tolerance.
        status: "converged", "not converged" (the iterations ran out) or "not finite".
        iterations: Newton iterations made.
    """

    theta: np.ndarray
    poses: np.ndarray
    rates: np.ndarray
    first_harmonics: np.ndarray
    mean: np.ndarray
    residual: float
    converged: bool
    status: str
    iterations: int


class ReducedPeriodicOrbit:
    """Collocation of a machine's periodic steady state on its compiled reduced dynamics.

    Args:
        dynamics: The machine's reduced dynamics (:class:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics`
            or :class:`~pneuvib.dynamics.spatial_reduced_dynamics.SpatialReducedDynamics`).
        harmonics: H, harmonics kept (M = 2H + 1 collocation points).
        tolerance: Largest residual at convergence [m/s²].
        iterations: Newton iterations allowed.

    Raises:
        InvalidParameterError: The chamber drive (the compiled dynamics' reach).
    """

    def __init__(self, dynamics, *, harmonics: int = DEFAULT_HARMONICS, tolerance: float = TOLERANCE, iterations: int = ITERATIONS):
        self.dynamics = dynamics
        self.coordinates = dynamics.coordinates
        m = self.samples = 2 * harmonics + 1
        self.theta = 2.0 * np.pi * np.arange(m) / m
        self.derivative = spectral_derivative(m)
        self.second_derivative = self.derivative @ self.derivative
        self.tolerance, self.iterations = tolerance, iterations
        self.moving_mass = float(sum(inertia.mass for inertia in dynamics.model.inertias))
        self._jacobians = dynamics.inverse_dynamics_jacobians.map(m)

    def guess_from_harmonics(self, mean: np.ndarray, amplitudes: np.ndarray) -> np.ndarray:
        """y = ȳ + Re(Y e^{iθ}) at the collocation phases, shape (M, n): a linear model's orbit."""
        return np.asarray(mean, dtype=float) + np.real(np.outer(np.exp(1j * self.theta), amplitudes))

    def symbolic_residual(self, poses, parameters):
        """G per kilogram (M n, sample-major) as a CasADi expression of the poses (M n, sample-major)
        and p (5), symbols (MX or SX): for design problems that hold the orbit as a constraint."""
        import casadi

        n, m = self.coordinates, self.samples
        by_sample = casadi.reshape(poses, n, m)  # column j: the pose at θ_j
        omega = parameters[OMEGA]
        rates, accelerations = omega * by_sample @ self.derivative.T, omega**2 * by_sample @ self.second_derivative.T
        forces = self.dynamics.inverse_dynamics.map(m)(
            casadi.vertcat(by_sample, rates), accelerations, casadi.DM(self.theta).T / omega, casadi.repmat(parameters, 1, m)
        )
        return casadi.vec(forces) / self.moving_mass

    def residual_and_jacobian(self, poses: np.ndarray, parameters: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """G (M n, sample-major) per kilogram and ∂G/∂Y (M n, M n) at the poses (M, n) for design p (5,)."""
        n, m = self.coordinates, self.samples
        omega = float(parameters[OMEGA])
        rates, accelerations = omega * self.derivative @ poses, omega**2 * self.second_derivative @ poses
        residual, d_state, d_acceleration = (
            np.asarray(value)
            for value in self._jacobians(
                np.vstack([poses.T, rates.T]), accelerations.T, self.theta[None, :] / omega, np.tile(np.reshape(parameters, (5, 1)), (1, m))
            )
        )
        by_state = d_state.reshape(n, m, 2 * n).transpose(1, 0, 2)  # (M, n, 2n)
        mass = d_acceleration.reshape(n, m, n).transpose(1, 0, 2)
        jacobian = (
            block_diagonal(by_state[:, :, :n])
            + omega * np.einsum("jk,jab->jakb", self.derivative, by_state[:, :, n:]).reshape(m * n, m * n)
            + omega**2 * np.einsum("jk,jab->jakb", self.second_derivative, mass).reshape(m * n, m * n)
        )
        return residual.T.ravel() / self.moving_mass, jacobian / self.moving_mass

    def solve(self, parameters: np.ndarray, guess: np.ndarray) -> ReducedOrbit:
        """The orbit at design p (5,) from ``guess``, the poses at the phases (M, n)."""
        parameters = np.asarray(parameters, dtype=float)
        poses = np.array(guess, dtype=float)
        status, iterations = "not converged", 0
        for iterations in range(self.iterations + 1):
            with interruptible():
                residual, jacobian = self.residual_and_jacobian(poses, parameters)
            largest = float(np.max(np.abs(residual)))
            if not np.isfinite(largest):
                status = "not finite"
                break
            if largest <= self.tolerance:
                status = "converged"
                break
            if iterations == self.iterations:
                break
            poses = poses - np.linalg.solve(jacobian, residual).reshape(poses.shape)
        omega = float(parameters[OMEGA])
        return ReducedOrbit(
            theta=self.theta,
            poses=poses,
            rates=omega * self.derivative @ poses,
            first_harmonics=2.0 * np.mean(poses * np.exp(-1j * self.theta)[:, None], axis=0),
            mean=poses.mean(axis=0),
            residual=largest,
            converged=status == "converged",
            status=status,
            iterations=iterations,
        )
