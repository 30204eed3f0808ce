"""An independent reduced model of the machine, written by hand for the tests.

A rigid platform with 3 DOF (x, z, γ) in the world x–z plane (z up) on six
massless spring-damper legs between fixed base pivots and platform pivots.
Each leg pushes along its own line with F = −k (L − L0) − c L̇ + F_drive(t).
It uses nothing of pneuvib's computation: only the machine's numbers.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

GRAVITY = 9.81  # [m/s²]


class ReducedPlatformModel:
    """Rigid platform on massless legs; state (x, z, γ, ẋ, ż, γ̇) with (x, z) the CM."""

    def __init__(self, machine, force_amplitude=None, damping=None):
        self.mass = machine.platform.mass
        p = machine.platform
        self.inertia = self.mass * (p.length**2 + p.thickness**2) / 12.0  # plate about y
        self.height = machine.geometry.pivot_height
        self.base_x = np.array([leg.base_x for leg in machine.legs])
        self.pivot_x = np.array([leg.platform_x for leg in machine.legs])
        self.rest_length = np.hypot(self.pivot_x - self.base_x, self.height)
        # a leg's own stiffness, F0 and phase, where it has them (legs.<name>.stiffness, .force_amplitude, .phase)
        self.stiffness = np.array([machine.supports.stiffness if leg.stiffness is None else leg.stiffness for leg in machine.legs])
        self.damping = machine.supports.damping if damping is None else damping
        default = machine.drive.force_amplitude if force_amplitude is None else force_amplitude
        self.force_amplitude = np.array([default if leg.force_amplitude is None else leg.force_amplitude for leg in machine.legs])
        self.omega = 2.0 * math.pi * machine.drive.frequency
        self.lag = np.array(
            [leg.phase if leg.phase is not None else machine.drive.phase_offset if leg.actuator == "lag" else 0.0 for leg in machine.legs]
        )
        self.driven = np.array([leg.actuator is not None for leg in machine.legs])

    def leg_state(self, state):
        """Leg unit vectors, lengths, rates and lever arms at a state."""
        x, z, gamma, vx, vz, w = state
        c, s = math.cos(gamma), math.sin(gamma)
        arm = np.column_stack([self.pivot_x * c, self.pivot_x * s])  # CM → pivot
        pivot = np.array([x, z]) + arm
        base = np.column_stack([self.base_x, np.zeros_like(self.base_x)])
        d = pivot - base
        length = np.linalg.norm(d, axis=1)
        unit = d / length[:, None]
        pivot_velocity = np.array([vx, vz]) + w * np.column_stack([-arm[:, 1], arm[:, 0]])
        rate = np.sum(unit * pivot_velocity, axis=1)
        return unit, length, rate, arm

    def rhs(self, t, state, sinusoid=True):
        unit, length, rate, arm = self.leg_state(state)
        wave = np.sin(self.omega * t - self.lag) if sinusoid else 0.0
        drive = np.where(self.driven, self.force_amplitude * (wave + 1.0), 0.0)
        force = -self.stiffness * (length - self.rest_length) - self.damping * rate + drive
        f = force[:, None] * unit
        moment = np.sum(arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0])
        ax = f[:, 0].sum() / self.mass
        az = f[:, 1].sum() / self.mass - GRAVITY
        return np.concatenate([state[3:], [ax, az, moment / self.inertia]])

    def mass_matrix(self):
        """diag(m, m, I)."""
        return np.diag([self.mass, self.mass, self.inertia])

    def static_acceleration(self, pose):
        """(ẍ, z̈, γ̈) at rest under gravity and the mean actuator force."""
        return self.rhs(0.0, np.r_[pose, 0.0, 0.0, 0.0], sinusoid=False)[3:]

    def equilibrium(self):
        """The loaded static pose, by Newton with a finite-difference Jacobian."""
        pose = np.array([0.0, self.height, 0.0])
        for _ in range(20):
            jacobian = self.stiffness_jacobian(pose)
            step = np.linalg.solve(jacobian, self.static_acceleration(pose))
            pose = pose - step
            if np.max(np.abs(step)) < 1e-14:
                break
        return pose

    def stiffness_jacobian(self, pose, h=1e-7):
        """∂(static acceleration)/∂pose by central differences."""
        columns = []
        for i in range(3):
            e = np.zeros(3)
            e[i] = h
            columns.append((self.static_acceleration(pose + e) - self.static_acceleration(pose - e)) / (2 * h))
        return np.array(columns).T

    def steady_harmonics(self, periods=14, samples=256):
        """First harmonics (xa, φx, za, φz) of the CM over the last of ``periods`` periods from rest."""
        period = 2.0 * math.pi / self.omega
        start = np.array([0.0, self.height, 0.0, 0.0, 0.0, 0.0])
        t_eval = (periods - 1) * period + period * np.arange(samples) / samples
        solution = solve_ivp(self.rhs, (0.0, periods * period), start, method="DOP853", t_eval=t_eval, rtol=1e-11, atol=1e-13)
        t, x, z = solution.t, solution.y[0], solution.y[1]
        harmonics = []
        for signal in (x, z):
            coefficient = 2.0 * np.mean(signal * np.exp(-1j * self.omega * t))
            harmonics += [abs(coefficient), np.angle(coefficient)]
        return tuple(harmonics)
