"""Closure kinematics: violation, Jacobian, and assembly of a closed chain.

All quantities are in the world frame. For each ball constraint, the
violation is the world position of its point on body A minus that of its
point on body B [m].
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
import pinocchio as pin

from pneuvib.exceptions import ComputationError
from pneuvib.model.closed_chain_model import ClosedChainModel


def closure_violation(chain: ClosedChainModel, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Stacked closure violations p_A − p_B [m], shape (3 n_closures,).

    Runs forward kinematics on ``data``.
    """
    pin.forwardKinematics(chain.model, data, q)
    placements = data.oMi
    return np.concatenate(
        [
            _point(placements[cm.joint1_id], cm.joint1_placement.translation)
            - _point(placements[cm.joint2_id], cm.joint2_placement.translation)
            for cm in chain.constraint_models
        ]
    )


def closure_jacobian(chain: ClosedChainModel, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """Jacobian of :func:`closure_violation` w.r.t. the velocity, shape (3 n_closures, nv).

    Runs forward kinematics and joint Jacobians on ``data``.
    """
    pin.computeJointJacobians(chain.model, data, q)
    rows = []
    for cm in chain.constraint_models:
        rows.append(
            _point_jacobian(chain.model, data, cm.joint1_id, cm.joint1_placement)
            - _point_jacobian(chain.model, data, cm.joint2_id, cm.joint2_placement)
        )
    return np.vstack(rows)


def closure_bias(chain: ClosedChainModel, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """J̇ v of the closure violation: its second time derivative at zero joint acceleration [m/s²].

    The closures' acceleration constraint is J a + J̇ v = 0. Shape (3 n_closures,).
    Runs forward kinematics (with zero acceleration) on ``data``.
    """
    pin.forwardKinematics(chain.model, data, q, v, np.zeros(chain.model.nv))
    return np.concatenate(
        [
            _point_acceleration(data, cm.joint1_id, cm.joint1_placement.translation)
            - _point_acceleration(data, cm.joint2_id, cm.joint2_placement.translation)
            for cm in chain.constraint_models
        ]
    )


def assemble(
    chain: ClosedChainModel,
    q_guess: np.ndarray,
    free_dofs: Optional[Sequence[int]] = None,
    tolerance: float = 1e-12,
    max_iterations: int = 50,
    data: Optional[pin.Data] = None,
) -> np.ndarray:
    """Configuration nearest ``q_guess`` that satisfies the closures (Gauss–Newton).

    Args:
        chain: The closed chain.
        q_guess: Starting configuration, shape (nq,).
        free_dofs: Velocity indices that may move; None moves all of them
            (minimum-norm steps). Fixing, e.g., the platform's coordinates
            solves the legs for a given platform pose.
        tolerance: Largest closure violation accepted [m].
        max_iterations: Newton iterations before giving up.
        data: Pinocchio data to work in; None creates one.

    Raises:
        ComputationError: The violation stays above ``tolerance`` (problem "assembly").
    """
    model = chain.model
    data = data if data is not None else model.createData()
    free = np.arange(model.nv) if free_dofs is None else np.asarray(free_dofs)
    q = np.array(q_guess, dtype=float)
    residual = np.inf
    for _ in range(max_iterations):
        violation = closure_violation(chain, data, q)
        residual = float(np.max(np.abs(violation), initial=0.0))
        if residual <= tolerance:
            return q
        jacobian = closure_jacobian(chain, data, q)[:, free]
        step = np.zeros(model.nv)
        step[free] = -np.linalg.lstsq(jacobian, violation, rcond=None)[0]
        q = pin.integrate(model, q, step)
    raise ComputationError.no_convergence("assembly", max_iterations, residual)


def project_velocity(chain: ClosedChainModel, data: pin.Data, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The velocity nearest ``v`` (Euclidean in v) that keeps the closures, J v = 0."""
    jacobian = closure_jacobian(chain, data, q)
    return v - np.linalg.lstsq(jacobian, jacobian @ v, rcond=None)[0]


def _point(joint_placement: pin.SE3, point: np.ndarray) -> np.ndarray:
    return joint_placement.rotation @ point + joint_placement.translation


def _point_acceleration(data: pin.Data, joint: int, point: np.ndarray) -> np.ndarray:
    """Classical acceleration of a point fixed to a joint, world axes."""
    velocity, acceleration = data.v[joint], data.a[joint]
    omega = velocity.angular
    local = acceleration.linear + np.cross(acceleration.angular, point) + np.cross(omega, velocity.linear + np.cross(omega, point))
    return data.oMi[joint].rotation @ local


def _point_jacobian(model: pin.Model, data: pin.Data, joint: int, placement: pin.SE3) -> np.ndarray:
    """Linear velocity Jacobian of a point fixed to a joint, world axes, shape (3, nv)."""
    jacobian = pin.getJointJacobian(model, data, joint, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    offset = data.oMi[joint].rotation @ placement.translation
    return jacobian[:3] - pin.skew(offset) @ jacobian[3:]
