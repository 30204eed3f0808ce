"""The machine's dynamics in its three independent coordinates, with exact derivatives.

State y = (x, z, γ, ẋ, ż, γ̇): the platform CM's world position in the x–z
plane (z up), its tilt, and their rates. The legs follow from the closures:
q(pose) by Newton's method, tangent map Q = ∂q/∂pose with
δ_legs = −J_legs⁺ J_platform δ_platform, v = Q ṗ. The full closed-chain
dynamics (:mod:`constrained_dynamics_derivatives`) then give the platform's
acceleration. Design parameters p = (F0 [N], Δφ [rad], k [N/m], c [N s/m],
ω [rad/s]); every leg has the spring k unless its ``charge_pressure`` fixes it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneuvib.differentiable.constrained_dynamics_derivatives import ConstrainedDynamicsDerivatives
from pneuvib.exceptions import InvalidParameterError
from pneuvib.machine.parameters import Machine
from pneuvib.model.machine_model import MachineModel
from pneuvib.pneumatics.gas_spring import charged_stiffnesses

PARAMETER_NAMES = ("force_amplitude", "phase_offset", "stiffness", "damping", "angular_frequency")
QUARTER_TURN = np.array([[0.0, -1.0], [1.0, 0.0]])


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
        d_tau: ∂a/∂τ of the full chain, shape (nv, nv).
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
    configuration: np.ndarray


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
        self.derivatives = ConstrainedDynamicsDerivatives(self.machine_model.chain)
        mm = self.machine_model
        self.nv = mm.model.nv
        self.platform = np.arange(mm.platform_v.start, mm.platform_v.stop)
        self.others = np.setdiff1d(np.arange(self.nv), self.platform)
        self.slide_q = np.array([leg.slide_q for leg in mm.legs])
        self.slide_v = np.array([leg.slide_v for leg in mm.legs])
        legs = machine.legs
        self.lag = np.array([1.0 if leg.actuator == "lag" else 0.0 for leg in legs])
        self.driven = np.array([1.0 if leg.is_actuator else 0.0 for leg in legs])
        self.fixed_stiffness = charged_stiffnesses(machine)
        self.evaluations = 0

    def configuration(self, pose: np.ndarray) -> np.ndarray:
        """The assembled configuration at a platform pose."""
        return self.machine_model.configuration_at_pose(*pose)

    def evaluate(self, pose: np.ndarray, rate: np.ndarray, t: float, p: np.ndarray, *, sinusoid: bool = True) -> ReducedDerivatives:
        """Platform accelerations and Jacobians at (pose, rate, t, p).

        With ``sinusoid=False`` the actuators push with their mean force F0 only.
        """
        self.evaluations += 1
        force_amplitude, phase_offset, stiffness, damping, omega = p
        q = self.configuration(pose)
        gamma = pose[2]
        c, s = math.cos(gamma), math.sin(gamma)
        rotation = np.array([[c, -s], [s, c]])
        d_rotation = np.array([[-s, -c], [c, -s]])
        closure = self.derivatives
        # tangent map Q (nv x 3) and velocity
        jacobian = closure.closure_jacobian(q)
        legs = jacobian[:, self.others]  # full column rank: every leg joint follows from the pose
        legs_pinv = np.linalg.solve(legs.T @ legs, legs.T)
        to_platform = np.zeros((3, 3))
        to_platform[:2, :2] = rotation.T
        to_platform[2, 2] = 1.0
        tangent = np.zeros((self.nv, 3))
        tangent[self.platform] = to_platform
        tangent[self.others] = -legs_pinv @ jacobian[:, self.platform] @ to_platform
        v = tangent @ rate
        # leg forces
        strokes, stroke_rates = q[self.slide_q], v[self.slide_v]
        spring = np.where(np.isnan(self.fixed_stiffness), stiffness, self.fixed_stiffness)
        phase = omega * t - phase_offset * self.lag
        wave = np.sin(phase) if sinusoid else np.zeros_like(phase)
        wave_rate = np.cos(phase) if sinusoid else np.zeros_like(phase)
        drive = self.driven * force_amplitude * (wave + 1.0)
        tau = np.zeros(self.nv)
        tau[self.slide_v] = drive - spring * strokes - damping * stroke_rates
        result = closure.evaluate(q, v, tau, jacobian)
        # ∂v/∂pose at fixed rate, from J v = 0
        d_velocity = np.zeros((self.nv, 3))
        d_velocity[self.platform[:2], 2] = d_rotation.T @ rate[:2]
        d_velocity[self.others] = -legs_pinv @ (
            result.closure_velocity_derivative @ tangent + jacobian[:, self.platform] @ d_velocity[self.platform]
        )
        tau_q = np.zeros((self.nv, self.nv))
        tau_q[self.slide_v, self.slide_v] = -spring
        tau_v = np.zeros((self.nv, self.nv))
        tau_v[self.slide_v, self.slide_v] = -damping
        tau_p = np.zeros((self.nv, 5))
        tau_p[self.slide_v, 0] = self.driven * (wave + 1.0)
        tau_p[self.slide_v, 1] = -self.driven * force_amplitude * wave_rate * self.lag
        tau_p[self.slide_v, 2] = -np.where(np.isnan(self.fixed_stiffness), strokes, 0.0)
        tau_p[self.slide_v, 3] = -stroke_rates
        tau_p[self.slide_v, 4] = self.driven * force_amplitude * wave_rate * t
        tau_t = np.zeros(self.nv)
        tau_t[self.slide_v] = self.driven * force_amplitude * wave_rate * omega
        a_q = result.d_q + result.d_tau @ tau_q
        a_v = result.d_v + result.d_tau @ tau_v
        da_pose = a_q @ tangent + a_v @ d_velocity
        da_rate = a_v @ tangent
        da_p = result.d_tau @ tau_p
        da_t = result.d_tau @ tau_t
        # platform accelerations in world axes: ÿ_xz = R (a_l + ω E v_l), γ̈ = a_ω
        a_plat, v_plat = result.acceleration[self.platform], v[self.platform]
        inner = a_plat[:2] + v_plat[2] * QUARTER_TURN @ v_plat[:2]

        def inner_derivative(d_a, d_v):
            return d_a[self.platform[:2]] + np.outer(QUARTER_TURN @ v_plat[:2], d_v[self.platform[2]]) + v_plat[2] * QUARTER_TURN @ d_v[self.platform[:2]]

        acceleration = np.r_[rotation @ inner, a_plat[2]]
        d_pose = np.vstack([rotation @ inner_derivative(da_pose, d_velocity), da_pose[self.platform[2]]])
        d_pose[:2, 2] += d_rotation @ inner
        d_rate = np.vstack([rotation @ inner_derivative(da_rate, tangent), da_rate[self.platform[2]]])
        zeros_v = np.zeros((self.nv, 5))
        d_parameters = np.vstack([rotation @ inner_derivative(da_p, zeros_v), da_p[self.platform[2]]])
        d_time = np.r_[rotation @ da_t[self.platform[:2]], da_t[self.platform[2]]]
        return ReducedDerivatives(
            acceleration=acceleration,
            d_pose=d_pose,
            d_rate=d_rate,
            d_time=d_time,
            d_parameters=d_parameters,
            strokes=strokes,
            d_strokes=tangent[self.slide_v],
            tangent=tangent,
            d_tau=result.d_tau,
            configuration=q,
        )
