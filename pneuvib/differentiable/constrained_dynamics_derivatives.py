"""Closed-chain forward dynamics and its exact first derivatives, from Pinocchio's analytic pieces.

pin 4.1's ``computeConstraintDynamicsDerivatives`` fails with more than one
closure, so the derivatives are assembled here. With M the joint-space
inertia, b the nonlinear effects, J the closures' point Jacobian (world
axes; 3 rows per closure, redundant rows allowed) and α(q, v, a) = J a + J̇ v
the closures' relative classical acceleration, the dynamics are

    M a + b − Jᵀ λ = τ,    α(q, v, a) = 0.

With N an orthonormal basis of null(J), G = N (Nᵀ M N)⁻¹ Nᵀ and P = I − G M:

    a = P J⁺ (−J̇ v) + G (τ − b),
    ∂a/∂q = −P J⁺ ∂α/∂q − G ∂ID/∂q,   ∂a/∂v = −P J⁺ ∂α/∂v − G ∂ID/∂v,   ∂a/∂τ = G,

where ID(q, v, a, λ) = M a + b − Jᵀ λ at the solution. ∂ID comes from
``computeRNEADerivatives`` with the closure forces as external forces, plus
the term that keeps those forces fixed in world axes rather than in the
joints' frames; ∂α from ``getJointAccelerationDerivatives`` and
``getJointVelocityDerivatives``, carried to the closure points (one query
per joint, then vectorised over all closure points at once).
Derivatives with respect to q are in the tangent space (nv columns), as
everywhere in Pinocchio. The null-space form is exact when rows of J are
redundant, as the out-of-plane rows of a planar loop are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pneuvib.model.closed_chain_model import ClosedChainModel

RANK_TOLERANCE = 1e-9


def _skews(vectors: np.ndarray) -> np.ndarray:
    """Cross-product matrices of each row, shape (k, 3, 3)."""
    result = np.zeros((len(vectors), 3, 3))
    result[:, 0, 1], result[:, 0, 2] = -vectors[:, 2], vectors[:, 1]
    result[:, 1, 0], result[:, 1, 2] = vectors[:, 2], -vectors[:, 0]
    result[:, 2, 0], result[:, 2, 1] = -vectors[:, 1], vectors[:, 0]
    return result


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a × b of (p, 3) arrays (numpy's cross is slow on small arrays)."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    return np.column_stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0))


@dataclass(frozen=True)
class DynamicsDerivatives:
    """a(q, v, τ) and its Jacobians.

    Attributes:
        acceleration: a, shape (nv,).
        d_q: ∂a/∂q in the tangent space, shape (nv, nv).
        d_v: ∂a/∂v, shape (nv, nv).
        d_tau: ∂a/∂τ, shape (nv, nv).
        closure_forces: λ, world-axis forces on each closure's body A [N], shape (3 n_closures,).
    """

    acceleration: np.ndarray
    d_q: np.ndarray
    d_v: np.ndarray
    d_tau: np.ndarray
    closure_forces: np.ndarray


class ConstrainedDynamicsDerivatives:
    """Evaluates a closed chain's forward dynamics with exact derivatives.

    Args:
        chain: Any closed chain from :class:`ClosedChainModel`.
    """

    def __init__(self, chain: ClosedChainModel):
        self.model = chain.model
        self.data = chain.model.createData()
        self.nv = chain.model.nv
        self.n_closures = len(chain.constraint_models)
        points, joints, rows, signs = [], [], [], []
        for index, cm in enumerate(chain.constraint_models):
            for joint, placement, sign in ((cm.joint1_id, cm.joint1_placement, 1.0), (cm.joint2_id, cm.joint2_placement, -1.0)):
                if joint > 0:  # points on the world do not move
                    points.append(placement.translation.copy())
                    joints.append(joint)
                    rows.append(index)
                    signs.append(sign)
        self.joints = sorted(set(joints))  # the moving joints that carry closure points
        self.point_joint = np.array([self.joints.index(j) for j in joints])  # per point: index into self.joints
        self.points = np.array(points)
        self.skew_points = _skews(self.points)
        self.signs = np.array(signs)
        self.rows = np.array(rows)
        # closure rows = Σ ± point quantities; joint totals = Σ point quantities
        self.scatter = np.zeros((self.n_closures, len(points)))
        self.scatter[self.rows, np.arange(len(points))] = self.signs
        self.membership = np.zeros((len(self.joints), len(points)))
        self.membership[self.point_joint, np.arange(len(points))] = 1.0

    def _to_rows(self, blocks: np.ndarray) -> np.ndarray:
        """Per-point (p, 3, …) blocks → stacked closure rows (3 n_closures, …)."""
        result = np.tensordot(self.scatter, blocks, axes=(1, 0))
        return result.reshape((3 * self.n_closures,) + blocks.shape[2:])

    def _joint_frames(self):
        """Per point: rotation (p, 3, 3) and LOCAL joint Jacobian (p, 6, nv)."""
        data = self.data
        rotations = np.array([data.oMi[j].rotation for j in self.joints])[self.point_joint]
        jacobians = np.array([pin.getJointJacobian(self.model, data, j, pin.LOCAL) for j in self.joints])
        return rotations, jacobians

    def _point_motion(self):
        """Per point: ω (p, 3), local point velocity (p, 3) and classical acceleration (p, 3)."""
        data = self.data
        velocities = np.array([data.v[j].vector for j in self.joints])[self.point_joint]
        accelerations = np.array([data.a[j].vector for j in self.joints])[self.point_joint]
        omega = velocities[:, 3:]
        point_velocity = velocities[:, :3] + _cross(omega, self.points)
        point_acceleration = accelerations[:, :3] + _cross(accelerations[:, 3:], self.points) + _cross(omega, point_velocity)
        return omega, point_velocity, point_acceleration

    def _point_jacobian(self, rotations, jacobians) -> np.ndarray:
        """J(q): the closures' relative point Jacobian, world axes, shape (3 n_closures, nv)."""
        local = jacobians[:, :3] - self.skew_points @ jacobians[:, 3:]
        return self._to_rows(rotations @ local)

    def _acceleration_derivatives(self, rotations, jacobians):
        """(∂α/∂q, ∂α/∂v) stacked over the closures, world axes.

        Needs ``computeForwardKinematicsDerivatives`` on ``self.data``. Per
        point p on a joint with velocity (v, ω) and acceleration (a, ω̇):
        v_p = v + ω × p, a_p = a + ω̇ × p + ω × v_p, differentiated with the
        joint's derivatives, then turned to world axes:
        ∂(R x)/∂q = R (∂x/∂q − [x]× J_ω).
        """
        model, data = self.model, self.data
        velocity_derivatives = [pin.getJointVelocityDerivatives(model, data, j, pin.LOCAL) for j in self.joints]
        acceleration_derivatives = [pin.getJointAccelerationDerivatives(model, data, j, pin.LOCAL) for j in self.joints]
        select = self.point_joint
        v_dq = np.array([d[0] for d in velocity_derivatives])[select]
        v_dv = np.array([d[1] for d in velocity_derivatives])[select]
        a_dq = np.array([d[1] for d in acceleration_derivatives])[select]
        a_dv = np.array([d[2] for d in acceleration_derivatives])[select]
        omega, point_velocity, point_acceleration = self._point_motion()
        skew_omega, skew_velocity, skew_acceleration = _skews(omega), _skews(point_velocity), _skews(point_acceleration)
        skew_points = self.skew_points
        angular = jacobians[:, 3:]
        velocity_q = v_dq[:, :3] - skew_points @ v_dq[:, 3:]
        velocity_v = v_dv[:, :3] - skew_points @ v_dv[:, 3:]
        acceleration_q = a_dq[:, :3] - skew_points @ a_dq[:, 3:] + skew_omega @ velocity_q - skew_velocity @ v_dq[:, 3:]
        acceleration_v = a_dv[:, :3] - skew_points @ a_dv[:, 3:] + skew_omega @ velocity_v - skew_velocity @ v_dv[:, 3:]
        return (
            self._to_rows(rotations @ (acceleration_q - skew_acceleration @ angular)),
            self._to_rows(rotations @ acceleration_v),
        )

    def evaluate(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> DynamicsDerivatives:
        """a and its Jacobians at (q, v, τ)."""
        model, data, nv = self.model, self.data, self.nv
        zero = np.zeros(nv)
        pin.forwardKinematics(model, data, q, v, zero)
        pin.computeJointJacobians(model, data, q)
        rotations, joint_jacobians = self._joint_frames()
        jacobians = joint_jacobians[self.point_joint]
        jacobian = self._point_jacobian(rotations, jacobians)
        bias = self._to_rows((rotations @ self._point_motion()[2][:, :, None])[:, :, 0])
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        nonlinear = pin.nonLinearEffects(model, data, q, v)
        u, s, vt = np.linalg.svd(jacobian)
        rank = int(np.sum(s > RANK_TOLERANCE * max(s[0], 1.0)))
        null = vt[rank:].T
        pseudo_inverse = (vt[:rank].T / s[:rank]) @ u[:, :rank].T
        g = null @ np.linalg.solve(null.T @ mass @ null, null.T)
        p = np.eye(nv) - g @ mass
        acceleration = p @ (pseudo_inverse @ -bias) + g @ (tau - nonlinear)
        closure_forces = pseudo_inverse.T @ (mass @ acceleration + nonlinear - tau)

        # ∂ID: RNEA derivatives with the closure forces as external forces, kept fixed in world axes
        world = self.signs[:, None] * closure_forces.reshape(-1, 3)[self.rows]
        local = (rotations.transpose(0, 2, 1) @ world[:, :, None])[:, :, 0]  # Rᵀ f per point
        totals = self.membership @ local
        torques = self.membership @ _cross(self.points, local)
        moments = np.einsum("jp,pik,pkl->jil", self.membership, self.skew_points, _skews(local))
        external = pin.StdVec_Force()
        for _ in range(model.njoints):
            external.append(pin.Force.Zero())
        for index, joint in enumerate(self.joints):
            external[joint] = pin.Force(totals[index], torques[index])
        angular = joint_jacobians[:, 3:]
        wrench_rates = np.concatenate([_skews(totals) @ angular, moments @ angular], axis=1)
        corrections = -np.einsum("jak,jal->kl", joint_jacobians, wrench_rates)
        d_id_q, d_id_v, _ = pin.computeRNEADerivatives(model, data, q, v, acceleration, external)
        d_id_q = np.array(d_id_q) + corrections

        # ∂α at the solution's acceleration
        pin.computeForwardKinematicsDerivatives(model, data, q, v, acceleration)
        d_alpha_q, d_alpha_v = self._acceleration_derivatives(rotations, jacobians)
        projected = p @ pseudo_inverse
        return DynamicsDerivatives(
            acceleration=acceleration,
            d_q=-projected @ d_alpha_q - g @ d_id_q,
            d_v=-projected @ d_alpha_v - g @ np.array(d_id_v),
            d_tau=g,
            closure_forces=closure_forces,
        )
