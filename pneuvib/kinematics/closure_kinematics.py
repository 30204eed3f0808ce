"""Joint motion of the whole closed chain for a given platform motion, on the Pinocchio model.

The platform's planar joint moves in its own rotated frame: its velocity is
(R(γ)ᵀ (ẋ, ż), γ̇). The legs' joints follow from the closures, J v = 0 and
J a + J̇ v = 0, solved for the leg joints (the out-of-plane closure rows are
redundant and consistent, so least squares solves them exactly).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from pneuvib.model.assembly import closure_bias, closure_jacobian
from pneuvib.model.machine_model import MachineModel


def platform_joint_rates(pose: np.ndarray, rate: np.ndarray, acceleration: Optional[np.ndarray] = None):
    """Planar-joint velocity (and acceleration) from the pose's world-frame derivatives.

    Args:
        pose: (x, z, γ) [m, m, rad].
        rate: (ẋ, ż, γ̇).
        acceleration: (ẍ, z̈, γ̈), or None.

    Returns:
        The joint velocity, shape (3,), and, if ``acceleration`` is given, the
        joint acceleration, shape (3,).
    """
    c, s = math.cos(pose[2]), math.sin(pose[2])
    transposed = np.array([[c, s], [-s, c]])
    velocity = np.r_[transposed @ rate[:2], rate[2]]
    if acceleration is None:
        return velocity
    turning = rate[2] * np.array([[-s, c], [-c, -s]])
    return velocity, np.r_[transposed @ acceleration[:2] + turning @ rate[:2], acceleration[2]]


def joint_motion(
    machine_model: MachineModel,
    q: np.ndarray,
    rate: np.ndarray,
    acceleration: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """All joint velocities and accelerations that move the platform at (rate, acceleration).

    Args:
        machine_model: The machine's model.
        q: An assembled configuration, shape (nq,).
        rate: Pose rate (ẋ, ż, γ̇).
        acceleration: Pose acceleration (ẍ, z̈, γ̈).

    Returns:
        (v, a), each shape (nv,), satisfying J v = 0 and J a + J̇ v = 0.
    """
    chain = machine_model.chain
    data = chain.model.createData()
    platform = np.arange(machine_model.platform_v.start, machine_model.platform_v.stop)
    others = np.setdiff1d(np.arange(chain.model.nv), platform)
    jacobian = closure_jacobian(chain, data, q)
    platform_velocity, platform_acceleration = platform_joint_rates(machine_model.platform_pose(q), rate, acceleration)
    v = np.zeros(chain.model.nv)
    v[platform] = platform_velocity
    v[others] = np.linalg.lstsq(jacobian[:, others], -jacobian[:, platform] @ platform_velocity, rcond=None)[0]
    a = np.zeros(chain.model.nv)
    a[platform] = platform_acceleration
    rhs = -jacobian[:, platform] @ platform_acceleration - closure_bias(chain, data, q, v)
    a[others] = np.linalg.lstsq(jacobian[:, others], rhs, rcond=None)[0]
    return v, a
