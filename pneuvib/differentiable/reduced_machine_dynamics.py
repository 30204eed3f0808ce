"""The machine's dynamics in its three independent coordinates, with exact derivatives.

State y = (x, z, γ, ẏ): the platform CM's world position in the x–z plane
(z up), its tilt, and their rates. The legs follow from the closed-form chart
q(y) (:mod:`pneuvib.model.pose_chart`), whose tangent map Q = ∂q/∂y spans the
closure Jacobian's null space; with v = Q ẏ and a = Q ÿ + b, projecting
Pinocchio's inverse dynamics onto it eliminates the closure forces:

    Qᵀ M Q ÿ = Qᵀ (τ − RNEA(q, v, b)).

Differentiating Qᵀ (RNEA(q, v, a) − τ) = 0 gives the exact Jacobians, from
``computeRNEADerivatives`` at the solution and the chart's derivatives:

    M_r ∂ÿ/∂ẏ = −Qᵀ [(∂RNEA/∂v − ∂τ/∂v) Q + M ∂b/∂ẏ],
    M_r ∂ÿ/∂y = −(∂Q/∂y)ᵀ λ − Qᵀ [(∂RNEA/∂q − ∂τ/∂q) Q + (∂RNEA/∂v − ∂τ/∂v) ∂v/∂y
                                  + M ((∂Q/∂y) ÿ + ∂b/∂y)],

with λ = RNEA(q, v, a) − τ the closure forces in joint space. Every call is
batched over samples (one Pinocchio pass per sample, the algebra vectorised).
Design parameters p = (F0 [N], Δφ [rad], k [N/m], c [N s/m], ω [rad/s]);
every leg has the spring k unless its ``charge_pressure`` fixes it.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
import pinocchio as pin

from pneuvib.exceptions import InvalidParameterError
from pneuvib.machine.parameters import Machine
from pneuvib.model.machine_model import MachineModel
from pneuvib.model.pose_chart import PoseChart
from pneuvib.pneumatics.gas_spring import charged_stiffnesses

PARAMETER_NAMES = ("force_amplitude", "phase_offset", "stiffness", "damping", "angular_frequency")


def nominal_parameters(machine: Machine) -> np.ndarray:
    """p = (F0, Δφ, k, c, ω) of a machine."""
    drive, supports = machine.drive, machine.supports
    return np.array([drive.force_amplitude, drive.phase_offset, supports.stiffness, supports.damping, drive.angular_frequency])


@dataclass(frozen=True)
class ReducedDerivatives:
    """ÿ = platform accelerations and their Jacobians.

    Attributes:
        acceleration: (ẍ, z̈, γ̈), shape (3,).
        d_pose: ∂/∂(x, z, γ), shape (3, 3).
        d_rate: ∂/∂(ẋ, ż, γ̇), shape (3, 3).
        d_time: ∂/∂t, shape (3,).
        d_parameters: ∂/∂p, shape (3, 5).
        strokes: Leg strokes [m], shape (n_legs,).
        d_strokes: ∂strokes/∂pose, shape (n_legs, 3).
        tangent: ∂q/∂pose in the tangent space, shape (nv, 3).
        d_tau: ∂ÿ/∂τ, platform accelerations per joint force, shape (3, nv).
        reduced_mass: Qᵀ M Q, the platform's apparent inertia [kg, kg m, kg m²], shape (3, 3).
        configuration: The assembled q, shape (nq,).
    """

    acceleration: np.ndarray
    d_pose: np.ndarray
    d_rate: np.ndarray
    d_time: np.ndarray
    d_parameters: np.ndarray
    strokes: np.ndarray
    d_strokes: np.ndarray
    tangent: np.ndarray
    d_tau: np.ndarray
    reduced_mass: np.ndarray
    configuration: np.ndarray

    def sample(self, index: int) -> "ReducedDerivatives":
        """Sample ``index`` of a batch from :meth:`ReducedMachineDynamics.evaluate_samples`."""
        return ReducedDerivatives(**{f.name: getattr(self, f.name)[index] for f in fields(self)})


class ReducedMachineDynamics:
    """Platform accelerations from platform pose, rates, time and design parameters.

    Args:
        machine: The machine; linear springs and the ideal drive (the
            differentiable model does not cover ``supports.model = "gas"`` or
            ``drive.model = "chamber"``).
    """

    def __init__(self, machine: Machine):
        if machine.supports.model != "linear":
            raise InvalidParameterError("supports.model", machine.supports.model, "'linear' for the differentiable model")
        if machine.drive.model != "ideal":
            raise InvalidParameterError("drive.model", machine.drive.model, "'ideal' for the differentiable model")
        self.machine = machine
        self.machine_model = MachineModel(machine)
        self.chart = PoseChart(self.machine_model)
        mm = self.machine_model
        self.model = mm.model
        self.data = mm.model.createData()
        self.nv = mm.model.nv
        self.slide_q = np.array([leg.slide_q for leg in mm.legs])
        self.slide_v = np.array([leg.slide_v for leg in mm.legs])
        legs = machine.legs
        self.lag = np.array([1.0 if leg.actuator == "lag" else 0.0 for leg in legs])
        self.driven = np.array([1.0 if leg.is_actuator else 0.0 for leg in legs])
        self.fixed_stiffness = charged_stiffnesses(machine)  # NaN where the leg has the design's k
        self.free_spring = np.isnan(self.fixed_stiffness)
        self.reference_pose = np.array([0.0, machine.geometry.pivot_height, 0.0])
        self.evaluations = 0
        self._reference_basis = self._rest_at_reference_basis()

    def evaluate(self, pose: np.ndarray, rate: np.ndarray, t: float, p: np.ndarray, *, sinusoid: bool = True) -> ReducedDerivatives:
        """Platform accelerations and Jacobians at (pose, rate, t, p).

        With ``sinusoid=False`` the actuators push with their mean force F0 only.
        """
        return self.evaluate_samples(np.reshape(pose, (1, 3)), np.reshape(rate, (1, 3)), np.array([t]), p, sinusoid=sinusoid).sample(0)

    def at_reference_pose(self, parameters: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ÿ and ∂ÿ/∂y at rest at the reference pose under the mean drive force, for designs p (n, 5).

        Every stroke is zero there, so both are affine in F0 and k (and free of Δφ, c and ω at
        rest): three evaluations, made with the model, give them for any design. Shapes (n, 3), (n, 3, 3).
        """
        parameters = np.atleast_2d(parameters)
        force, stiffness = parameters[:, 0], parameters[:, 2]
        return tuple(
            constant + np.multiply.outer(force, per_force) + np.multiply.outer(stiffness, per_stiffness)
            for constant, per_force, per_stiffness in self._reference_basis
        )

    def _rest_at_reference_basis(self) -> list:
        """(constant, per N of F0, per N/m of k) of ÿ and of ∂ÿ/∂y, at rest at the reference pose."""
        basis = np.zeros((3, 5))
        basis[1, 0] = basis[2, 2] = 1.0  # p = 0, then F0 = 1 N, then k = 1 N/m
        r = self.evaluate_samples(np.tile(self.reference_pose, (3, 1)), np.zeros((3, 3)), np.zeros(3), basis, sinusoid=False)
        return [(value[0], value[1] - value[0], value[2] - value[0]) for value in (r.acceleration, r.d_pose)]

    def evaluate_samples(
        self, poses: np.ndarray, rates: np.ndarray, times: np.ndarray, p: np.ndarray, *, sinusoid: bool = True
    ) -> ReducedDerivatives:
        """:meth:`evaluate` at m samples at once: poses and rates (m, 3), times (m,).

        ``p`` is one design, shape (5,), or one per sample, shape (m, 5).
        Every attribute of the result gains a leading axis of length m.
        """
        m = len(poses)
        self.evaluations += m
        p = np.asarray(p, dtype=float)
        force_amplitude, phase_offset, stiffness, damping, omega = p.T[:, :, None] if p.ndim == 2 else p[:, None, None]
        chart = self.chart.samples(poses, rates)
        tangent, velocity = chart.tangent, chart.velocity
        slides = self.slide_v
        # leg forces on the slides
        strokes, stroke_rates = chart.configuration[:, self.slide_q], velocity[:, slides]
        spring = np.where(self.free_spring, stiffness, self.fixed_stiffness)
        times = np.asarray(times, dtype=float)[:, None]
        phase = omega * times - phase_offset * self.lag
        drive_shape = self.driven * (np.sin(phase) + 1.0) if sinusoid else self.driven  # ∂(drive force)/∂F0
        drive_rate = self.driven * force_amplitude * np.cos(phase) if sinusoid else np.zeros_like(phase)  # ∂/∂(ωt)
        tau = np.zeros((m, self.nv))
        tau[:, slides] = force_amplitude * drive_shape - spring * strokes - damping * stroke_rates
        # projected inverse dynamics
        mass = np.empty((m, self.nv, self.nv))
        bias_force = np.empty((m, self.nv))
        for j in range(m):
            mass[j] = pin.crba(self.model, self.data, chart.configuration[j])
            bias_force[j] = pin.rnea(self.model, self.data, chart.configuration[j], velocity[j], chart.bias[j])
        tangent_t = tangent.transpose(0, 2, 1)
        reduced_mass = tangent_t @ mass @ tangent
        inverse = np.linalg.inv(reduced_mass)
        to_reduced = inverse @ tangent_t  # ∂ÿ/∂τ, (m, 3, nv)
        acceleration = np.einsum("mij,mj->mi", to_reduced, tau - bias_force)
        joint_acceleration = np.einsum("mjk,mk->mj", tangent, acceleration)
        closure_force = bias_force + np.einsum("mjk,mk->mj", mass, joint_acceleration) - tau
        d_q = np.empty((m, self.nv, self.nv))
        d_v = np.empty((m, self.nv, self.nv))
        for j in range(m):
            d_q[j], d_v[j], _ = pin.computeRNEADerivatives(
                self.model, self.data, chart.configuration[j], velocity[j], joint_acceleration[j] + chart.bias[j]
            )
        d_q[:, slides, slides] += spring  # − ∂τ/∂q
        d_v[:, slides, slides] += damping  # − ∂τ/∂v
        d_tangent = chart.tangent_derivative
        d_pose = -inverse @ (
            np.einsum("mjik,mj->mik", d_tangent, closure_force)
            + tangent_t
            @ (
                d_q @ tangent
                + d_v @ chart.velocity_derivative
                + mass @ (np.einsum("mjik,mi->mjk", d_tangent, acceleration) + chart.bias_pose)
            )
        )
        d_rate = -to_reduced @ (d_v @ tangent + mass @ chart.bias_rate)
        slide_derivatives = np.empty((m, len(slides), 6))  # slide forces by (F0, Δφ, k, c, ω) and by t
        slide_derivatives[..., 0] = drive_shape
        slide_derivatives[..., 1] = -drive_rate * self.lag
        slide_derivatives[..., 2] = -strokes * self.free_spring
        slide_derivatives[..., 3] = -stroke_rates
        slide_derivatives[..., 4] = drive_rate * times
        slide_derivatives[..., 5] = drive_rate * omega
        platform_derivatives = to_reduced[:, :, slides] @ slide_derivatives
        return ReducedDerivatives(
            acceleration=acceleration,
            d_pose=d_pose,
            d_rate=d_rate,
            d_time=platform_derivatives[:, :, 5],
            d_parameters=platform_derivatives[:, :, :5],
            strokes=strokes,
            d_strokes=tangent[:, slides],
            tangent=tangent,
            d_tau=to_reduced,
            reduced_mass=reduced_mass,
            configuration=chart.configuration,
        )
