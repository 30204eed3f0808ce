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
joints' frames; ∂α from ``getFrameAccelerationDerivatives`` and
``getFrameVelocityDerivatives`` at frames added on the closure points.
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


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for 3-vectors (numpy's cross is slow on single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@dataclass(frozen=True)
class DynamicsDerivatives:
    """a(q, v, τ) and its Jacobians.

    Attributes:
        acceleration: a, shape (nv,).
        d_q: ∂a/∂q in the tangent space, shape (nv, nv).
        d_v: ∂a/∂v, shape (nv, nv).
        d_tau: ∂a/∂τ, shape (nv, nv).
        closure_forces: λ, world-axis forces on each closure's body A [N], shape (3 n_closures,).
        closure_jacobian: J, shape (3 n_closures, nv).
        closure_velocity_derivative: ∂(J v)/∂q at fixed v, shape (3 n_closures, nv).
    """

    acceleration: np.ndarray
    d_q: np.ndarray
    d_v: np.ndarray
    d_tau: np.ndarray
    closure_forces: np.ndarray
    closure_jacobian: np.ndarray
    closure_velocity_derivative: np.ndarray


class ConstrainedDynamicsDerivatives:
    """Evaluates a closed chain's forward dynamics with exact derivatives.

    Args:
        chain: Any closed chain from :class:`ClosedChainModel`.
    """

    def __init__(self, chain: ClosedChainModel):
        model = pin.Model(chain.model)
        self.points = []  # (joint, offset in joint frame, frame id) for A and B of each closure
        for index, cm in enumerate(chain.constraint_models):
            pair = []
            for side, joint, placement in (("A", cm.joint1_id, cm.joint1_placement), ("B", cm.joint2_id, cm.joint2_placement)):
                parent_frame = model.getFrameId(model.names[joint]) if joint > 0 else 0
                frame = pin.Frame(f"closure{index}_{side}", joint, parent_frame, placement, pin.FrameType.OP_FRAME)
                pair.append((joint, placement.translation.copy(), model.addFrame(frame, False)))
            self.points.append(tuple(pair))
        self.model = model
        self.data = model.createData()
        self.nv = model.nv

    def closure_jacobian(self, q: np.ndarray) -> np.ndarray:
        """J(q): the closures' relative point Jacobian, world axes, shape (3 n_closures, nv)."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return self._closure_jacobian()

    def _closure_jacobian(self) -> np.ndarray:
        rows = []
        for (_, _, frame_a), (_, _, frame_b) in self.points:
            rows.append(
                pin.getFrameJacobian(self.model, self.data, frame_a, pin.LOCAL_WORLD_ALIGNED)[:3]
                - pin.getFrameJacobian(self.model, self.data, frame_b, pin.LOCAL_WORLD_ALIGNED)[:3]
            )
        return np.vstack(rows)

    def _classical_acceleration_derivatives(self, frame: int):
        """(∂α/∂q, ∂α/∂v, ∂v_point/∂q) of a frame's classical acceleration and velocity, world axes.

        Needs ``computeForwardKinematicsDerivatives`` and frame placements on
        ``self.data``. Computed in the frame's own axes, a = a_lin + ω × v_lin,
        then turned to world axes: ∂(R a)/∂q = R ∂a/∂q − R [a]× J_ω.
        """
        model, data = self.model, self.data
        v_dq, v_dv = pin.getFrameVelocityDerivatives(model, data, frame, pin.LOCAL)
        _, a_dq, a_dv, _ = pin.getFrameAccelerationDerivatives(model, data, frame, pin.LOCAL)
        velocity = pin.getFrameVelocity(model, data, frame, pin.LOCAL)
        acceleration = pin.getFrameAcceleration(model, data, frame, pin.LOCAL)
        omega, linear = velocity.angular, velocity.linear
        local = acceleration.linear + _cross(omega, linear)
        rotation = data.oMf[frame].rotation
        angular_jacobian = pin.getFrameJacobian(model, data, frame, pin.LOCAL)[3:]
        d_q = a_dq[:3] + pin.skew(omega) @ v_dq[:3] - pin.skew(linear) @ v_dq[3:]
        d_v = a_dv[:3] + pin.skew(omega) @ v_dv[:3] - pin.skew(linear) @ v_dv[3:]
        d_velocity = rotation @ (v_dq[:3] - pin.skew(linear) @ angular_jacobian)
        return rotation @ (d_q - pin.skew(local) @ angular_jacobian), rotation @ d_v, d_velocity

    def evaluate(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, jacobian: np.ndarray = None) -> DynamicsDerivatives:
        """a and its Jacobians at (q, v, τ); ``jacobian`` is J(q) if already known."""
        model, data, nv = self.model, self.data, self.nv
        zero = np.zeros(nv)
        # J and J̇v from the closure frames at zero acceleration
        if jacobian is None:
            jacobian = self.closure_jacobian(q)
        pin.forwardKinematics(model, data, q, v, zero)
        pin.updateFramePlacements(model, data)
        world = pin.LOCAL_WORLD_ALIGNED
        bias = np.concatenate(
            [
                pin.getFrameClassicalAcceleration(model, data, a, world).linear
                - pin.getFrameClassicalAcceleration(model, data, b, world).linear
                for (_, _, a), (_, _, b) in self.points
            ]
        )
        mass = pin.crba(model, data, q)
        mass = np.triu(mass) + np.triu(mass, 1).T
        nonlinear = pin.nonLinearEffects(model, data, q, v)
        u, s, vt = np.linalg.svd(jacobian)
        rank = int(np.sum(s > RANK_TOLERANCE * max(s[0], 1.0)))
        null = vt[rank:].T
        pseudo_inverse = vt[:rank].T @ np.diag(1.0 / s[:rank]) @ u[:, :rank].T
        reduced = np.linalg.inv(null.T @ mass @ null)
        g = null @ reduced @ null.T
        p = np.eye(nv) - g @ mass
        acceleration = p @ (pseudo_inverse @ -bias) + g @ (tau - nonlinear)
        closure_forces = pseudo_inverse.T @ (mass @ acceleration + nonlinear - tau)

        # ∂ID: RNEA derivatives with the closure forces as external forces, kept fixed in world axes
        pin.forwardKinematics(model, data, q, v, acceleration)
        pin.computeJointJacobians(model, data, q)
        external = [pin.Force.Zero() for _ in range(model.njoints)]
        corrections = np.zeros((nv, nv))
        for index, ((joint_a, point_a, _), (joint_b, point_b, _)) in enumerate(self.points):
            world = closure_forces[3 * index : 3 * index + 3]
            for joint, point, sign in ((joint_a, point_a, 1.0), (joint_b, point_b, -1.0)):
                if joint == 0:
                    continue
                local = data.oMi[joint].rotation.T @ (sign * world)
                external[joint] += pin.Force(local, _cross(point, local))
                joint_jacobian = pin.getJointJacobian(model, data, joint, pin.LOCAL)
                d_force = pin.skew(local) @ joint_jacobian[3:]
                d_wrench = np.vstack([d_force, pin.skew(point) @ d_force])
                corrections -= joint_jacobian.T @ d_wrench
        forces = pin.StdVec_Force()
        for force in external:
            forces.append(force)
        d_id_q, d_id_v, _ = pin.computeRNEADerivatives(model, data, q, v, acceleration, forces)
        d_id_q = np.array(d_id_q) + corrections

        # ∂α at the solution's acceleration (and ∂(J v)/∂q, which does not depend on it)
        pin.computeForwardKinematicsDerivatives(model, data, q, v, acceleration)
        pin.updateFramePlacements(model, data)
        d_alpha_q, d_alpha_v, d_closure_velocity = [], [], []
        for (_, _, frame_a), (_, _, frame_b) in self.points:
            dq_a, dv_a, dvel_a = self._classical_acceleration_derivatives(frame_a)
            dq_b, dv_b, dvel_b = self._classical_acceleration_derivatives(frame_b)
            d_alpha_q.append(dq_a - dq_b)
            d_alpha_v.append(dv_a - dv_b)
            d_closure_velocity.append(dvel_a - dvel_b)
        d_alpha_q, d_alpha_v = np.vstack(d_alpha_q), np.vstack(d_alpha_v)
        projected = p @ pseudo_inverse
        return DynamicsDerivatives(
            acceleration=acceleration,
            d_q=-projected @ d_alpha_q - g @ d_id_q,
            d_v=-projected @ d_alpha_v - g @ np.array(d_id_v),
            d_tau=g,
            closure_forces=closure_forces,
            closure_jacobian=jacobian,
            closure_velocity_derivative=np.vstack(d_closure_velocity),
        )
