"""An independent 6-DOF model of a spatial machine, written by hand for the tests.

A rigid platform (a uniform plate) on six massless spring-damper legs between fixed base pivots
(world frame, z up) and platform pivots (platform frame, origin at the CM). Each leg pushes along
its own line with F = −k (L − L0) − c L̇ + F0 (sin(ωt − φ) + 1) on the actuators. Newton–Euler in
the world frame: m r̈ = Σ F_i u_i + m g, I ω̇ + ω × I ω = Σ (R P_i) × F_i u_i with I = R I_body Rᵀ;
the attitude as a unit quaternion. It uses nothing of pneuvib's computation: only the machine's
numbers.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

GRAVITY = 9.81  # [m/s²]


def _quaternion_matrix(q):
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _rotation(vector):
    angle = np.linalg.norm(vector)
    if angle == 0.0:
        return np.eye(3)
    k = vector / angle
    skew = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew


class SpatialPlatformModel:
    """Rigid platform on massless legs (see the module's notes)."""

    def __init__(self, machine):
        p = machine.platform
        self.mass = p.mass
        self.inertia = p.mass / 12.0 * np.diag([p.width**2 + p.thickness**2, p.length**2 + p.thickness**2, p.length**2 + p.width**2])
        self.height = machine.geometry.pivot_height
        self.base = np.array([leg.base for leg in machine.legs], dtype=float)
        self.pivot = np.array([leg.platform for leg in machine.legs], dtype=float)
        self.rest_length = np.linalg.norm(self.pivot + [0.0, 0.0, self.height] - self.base, axis=1)
        self.stiffness, self.damping = machine.supports.stiffness, machine.supports.damping
        self.omega = 2.0 * math.pi * machine.drive.frequency
        self.amplitude = np.array([machine.drive.force_amplitude if leg.actuator else 0.0 for leg in machine.legs])
        self.lag = np.array([machine.drive.phase_offset if leg.actuator == "lag" else 0.0 for leg in machine.legs])

    def wrench(self, position, rotation, velocity, omega, t, sinusoid=True):
        """Net force and moment about the CM (world axes) on the platform."""
        arms = self.pivot @ rotation.T
        d = position + arms - self.base
        length = np.linalg.norm(d, axis=1)
        unit = d / length[:, None]
        rate = np.einsum("ij,ij->i", unit, velocity + np.cross(omega, arms))
        wave = np.sin(self.omega * t - self.lag) if sinusoid else 0.0
        force = -self.stiffness * (length - self.rest_length) - self.damping * rate + self.amplitude * (wave + 1.0)
        forces = force[:, None] * unit
        return forces.sum(axis=0) + [0.0, 0.0, -self.mass * GRAVITY], np.cross(arms, forces).sum(axis=0)

    def rates(self, t, state):
        position, quaternion, velocity, omega = state[:3], state[3:7], state[7:10], state[10:13]
        quaternion = quaternion / np.linalg.norm(quaternion)
        rotation = _quaternion_matrix(quaternion)
        force, moment = self.wrench(position, rotation, velocity, omega, t)
        inertia = rotation @ self.inertia @ rotation.T
        w, x, y, z = quaternion
        # q̇ = ½ (0, ω) ⊗ q for the world-frame ω: (−ω·v, w ω + ω × v) with v = (x, y, z)
        quaternion_rate = 0.5 * np.array(
            [
                -x * omega[0] - y * omega[1] - z * omega[2],
                w * omega[0] + omega[1] * z - omega[2] * y,
                w * omega[1] + omega[2] * x - omega[0] * z,
                w * omega[2] + omega[0] * y - omega[1] * x,
            ]
        )
        return np.r_[velocity, quaternion_rate, force / self.mass, np.linalg.solve(inertia, moment - np.cross(omega, inertia @ omega))]

    def steady_harmonics(self, periods: int = 40, samples: int = 64) -> np.ndarray:
        """Complex first harmonics c of the CM's x, y, z, x ≈ x̄ + Re(c e^{iωt}), over the last of
        ``periods`` periods from rest at the reference pose."""
        period = 2.0 * math.pi / self.omega
        start = np.r_[0.0, 0.0, self.height, 1.0, 0.0, 0.0, 0.0, np.zeros(6)]
        times = (periods - 1) * period + period * np.arange(samples) / samples
        solution = solve_ivp(self.rates, (0.0, periods * period), start, method="DOP853", rtol=1e-10, atol=1e-12, t_eval=times)
        return 2.0 * np.mean(solution.y[:3] * np.exp(-1j * self.omega * times), axis=1)

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies [Hz] about the static pose under gravity and the mean drive:
        the stiffness by central differences of the static wrench in (position, small world
        rotation), the mass diag(m, I_world)."""

        def static(pose):
            force, moment = self.wrench(pose[:3], _rotation(pose[3:]), np.zeros(3), np.zeros(3), 0.0, sinusoid=False)
            return np.r_[force, moment]

        pose = fsolve(static, np.r_[0.0, 0.0, self.height, 0.0, 0.0, 0.0], xtol=1e-12)
        rotation = _rotation(pose[3:])
        step, columns = 1e-7, []
        for k in range(6):
            shift = np.zeros(6)
            shift[k] = step

            def at(delta):
                force, moment = self.wrench(
                    pose[:3] + delta[:3], _rotation(delta[3:]) @ rotation, np.zeros(3), np.zeros(3), 0.0, sinusoid=False
                )
                return np.r_[force, moment]

            columns.append(-(at(shift) - at(-shift)) / (2 * step))
        stiffness = np.column_stack(columns)
        mass = np.zeros((6, 6))
        mass[:3, :3] = self.mass * np.eye(3)
        mass[3:, 3:] = rotation @ self.inertia @ rotation.T
        squared = np.linalg.eigvals(np.linalg.solve(mass, stiffness))
        return np.sort(np.sqrt(squared.real)) / (2.0 * math.pi)
