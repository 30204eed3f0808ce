"""Small vibrations of a spatial machine about its static equilibrium, in the platform's six coordinates.

The legs follow the platform pose y = (x, y, z [m], r_x, r_y, r_z [rad]: the CM's world position,
z up, and the rotation vector of its attitude) in closed form (:mod:`pneuvib.model.spatial_pose_chart`).
At rest under gravity and the mean drive, the compiled reduced dynamics
(:class:`~pneuvib.dynamics.spatial_reduced_dynamics.SpatialReducedDynamics`) give the residual
r(y) = Qᵀ (RNEA(q, 0, b) − τ) and its exact Jacobians; the static equilibrium solves r = 0 by
Newton's method with least-squares steps (a singular layout leaves a direction free, and keeps it
at its reference value), and there M = M_r, K = ∂r/∂y (the springs and their geometric stiffness
under load), C = ∂r/∂ẏ, and the drive's first harmonic F = −(∂r/∂w) e, e_j = −i e^{−iφ_j}. The
steady state is y = y0 + Re(Y e^{iωt}) with (K − ω² M + iω C) Y = F.
"""

from __future__ import annotations

import time as clock

import numpy as np

from pneuvib.dynamics.spatial_reduced_dynamics import SpatialReducedDynamics
from pneuvib.exceptions import StaticEquilibriumError
from pneuvib.machine.design_parameters import OMEGA, nominal_vector
from pneuvib.machine.spatial_machine import SpatialMachine

COORDINATES = ("x", "y", "z", "rx", "ry", "rz")
TOLERANCE = 1e-9  # [N, N m] largest generalised force at the static equilibrium, per unit of the weight
ITERATIONS = 30  # Newton steps allowed


class SpatialLinearModel:
    """The linearised dynamics of a spatial machine about its static pose (nominal design).

    Args:
        machine: The spatial machine (linear or gas springs, the ideal drive).
        dynamics: Its reduced dynamics, if already built.

    Attributes:
        equilibrium: The static pose (x, y, z, r_x, r_y, r_z), shape (6,).
        mass, stiffness, damping: The reduced matrices in those coordinates, shape (6, 6).
        drive_force: F, the drive's complex first-harmonic generalised force, shape (6,).
        strokes, d_strokes: The legs' strokes at the equilibrium [m] and ∂strokes/∂y, shapes (legs,), (legs, 6).
    """

    def __init__(self, machine: SpatialMachine, *, dynamics: SpatialReducedDynamics = None):
        start = clock.perf_counter()
        self.machine = machine
        self.dynamics = dynamics or SpatialReducedDynamics(machine)
        self.machine_model = self.dynamics.machine_model
        self.model = self.machine_model.model
        self.design = nominal_vector(machine)
        self.reference = self.dynamics.reference_pose
        self.weight = float(sum(inertia.mass for inertia in self.model.inertias) * np.linalg.norm(self.model.gravity.linear))
        self.equilibrium = self._static_pose()
        rest = self.dynamics.rest[1]
        values = {rest.name_out(i): np.asarray(value) for i, value in enumerate(rest(self.equilibrium, self.design))}
        self.stiffness, self.damping, self.d_strokes = values["d_pose"], values["d_rate"], values["d_strokes"]
        self.mass = 0.5 * (values["reduced_mass"] + values["reduced_mass"].T)
        self.strokes = values["strokes"][:, 0]
        self.drive_force = values["drive_real"][:, 0] + 1j * values["drive_imaginary"][:, 0]
        self.wall_s = clock.perf_counter() - start

    def configuration(self, pose: np.ndarray) -> np.ndarray:
        """q at the platform pose, every leg's joints in closed form (closures exact), shape (nq,)."""
        return self.dynamics.chart.states(np.reshape(pose, (1, 6)), np.zeros((1, 6)))[0][0]

    def generalised_force(self, pose: np.ndarray) -> np.ndarray:
        """Qᵀ (τ − g) at rest at ``pose`` under the mean drive: the net force on the six coordinates."""
        return -np.asarray(self.dynamics.rest[0](pose, self.design)[0]).ravel()

    def _static_pose(self) -> np.ndarray:
        pose = self.reference.copy()
        step = np.zeros(6)
        for _ in range(ITERATIONS):
            residual, jacobian = (np.asarray(value) for value in self.dynamics.rest[0](pose, self.design))
            if np.max(np.abs(residual)) < TOLERANCE * self.weight:
                return pose
            step = np.linalg.lstsq(jacobian, residual[:, 0], rcond=1e-10)[0]
            pose = pose - step
        raise StaticEquilibriumError(float(np.max(np.abs(step))), ITERATIONS)

    def amplitudes(self) -> np.ndarray:
        """Y, the complex first-harmonic amplitudes of the six coordinates, shape (6,)."""
        omega = self.design[OMEGA]
        return np.linalg.solve(self.stiffness - omega**2 * self.mass + 1j * omega * self.damping, self.drive_force)

    def state_matrix(self) -> np.ndarray:
        """The linearised state equation's matrix A over (δy, δẏ), shape (12, 12): δÿ = −M⁻¹ (K δy + C δẏ)."""
        inverse = np.linalg.inv(self.mass)
        return np.block([[np.zeros((6, 6)), np.eye(6)], [-inverse @ self.stiffness, -inverse @ self.damping]])

    def modes(self):
        """The :class:`~pneuvib.linear.linear_model.Modes` over (x, y, z, rx, ry, rz): the undamped
        modes (φᵀ M φ = 1, largest entry positive; a negative ω² gives NaN, a direction the layout
        leaves free 0), the modal damping estimates φᵀ C φ / (2ω), the damped modes from the state
        matrix's eigenvalues, and the regime."""
        from pneuvib.linear.linear_model import modal_analysis

        return modal_analysis(self.mass, self.stiffness, self.damping, self.state_matrix(), self.design[OMEGA])
