"""Named CasADi Functions of the closed-chain and the machine-level dynamics.

* ``closed_chain_dynamics(q, v, tau) → a`` for any chain the loader returns;
  its Jacobian with respect to the configuration coordinates q is the
  tangent-space one mapped through the coordinates' own Jacobian (so it is
  exact along the configuration manifold, e.g. for cos γ, sin γ).
* ``machine_dynamics(x, t, p) → ẋ`` with x = (x, z, γ, ẋ, ż, γ̇) of the
  platform (world x–z plane, z up) and p = (F0, Δφ, k, c, ω).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pneuvib.differentiable.casadi_callbacks import JacobianCallback
from pneuvib.differentiable.constrained_dynamics_derivatives import ConstrainedDynamicsDerivatives
from pneuvib.differentiable.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.exceptions import InvalidParameterError
from pneuvib.machine.parameters import Machine
from pneuvib.model.closed_chain_model import ClosedChainModel


def coordinate_jacobian(model: pin.Model, q: np.ndarray) -> np.ndarray:
    """∂q/∂δ of q ⊕ δ at δ = 0, shape (nq, nv), for the joint types a planar machine uses.

    Raises:
        InvalidParameterError: A joint type with a configuration this does not cover.
    """
    result = np.zeros((model.nq, model.nv))
    for joint in model.joints[1:]:
        iq, iv, nq, nv = joint.idx_q, joint.idx_v, joint.nq, joint.nv
        if nq == nv:
            result[iq : iq + nq, iv : iv + nv] = np.eye(nq)
        elif joint.shortname() == "JointModelPlanar":
            c, s = q[iq + 2], q[iq + 3]
            result[iq : iq + 2, iv : iv + 2] = [[c, -s], [s, c]]
            result[iq + 2 : iq + 4, iv + 2] = [-s, c]
        elif joint.shortname().startswith("JointModelRUB"):
            c, s = q[iq], q[iq + 1]
            result[iq : iq + 2, iv] = [-s, c]
        else:
            raise InvalidParameterError("joint", joint.shortname(), "joints with nq == nv, planar or unbounded revolute")
    return result


def closed_chain_dynamics_function(chain: ClosedChainModel) -> JacobianCallback:
    """CasADi Function 'closed_chain_dynamics': (q [nq], v [nv], tau [nv]) → a [nv]."""
    derivatives = ConstrainedDynamicsDerivatives(chain)
    model = chain.model

    def evaluate(q, v, tau):
        result = derivatives.evaluate(q, v, tau)
        d_q = result.d_q @ np.linalg.pinv(coordinate_jacobian(model, q))
        return result.acceleration, [d_q, result.d_v, result.d_tau]

    return JacobianCallback("closed_chain_dynamics", [model.nq, model.nv, model.nv], model.nv, evaluate)


def machine_dynamics_function(machine: Machine) -> JacobianCallback:
    """CasADi Function 'machine_dynamics': (x [6], t [1], p [5]) → ẋ [6]."""
    dynamics = ReducedMachineDynamics(machine)

    def evaluate(x, t, p):
        r = dynamics.evaluate(x[:3], x[3:], float(t[0]), p)
        d_x = np.zeros((6, 6))
        d_x[:3, 3:] = np.eye(3)
        d_x[3:, :3], d_x[3:, 3:] = r.d_pose, r.d_rate
        d_t = np.r_[np.zeros(3), r.d_time][:, None]
        d_p = np.vstack([np.zeros((3, 5)), r.d_parameters])
        return np.r_[x[3:], r.acceleration], [d_x, d_t, d_p]

    function = JacobianCallback("machine_dynamics", [6, 1, 5], 6, evaluate)
    function.dynamics = dynamics
    return function
