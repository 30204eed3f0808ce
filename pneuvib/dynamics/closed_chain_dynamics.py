"""Forward dynamics of a closed chain with Pinocchio's constraint dynamics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from pneuvib.model.closed_chain_model import ClosedChainModel


class ClosedChainDynamics:
    """Joint accelerations of a closed chain under given joint torques.

    The loop closures are enforced at the acceleration level by
    ``pinocchio.constraintDynamics`` (proximal KKT solve; the redundant
    closure rows of a planar loop are handled by its regularisation), with
    Baumgarte stabilisation a_c = −K_d v_c − K_p e_c against drift.

    Args:
        chain: The closed chain.
        baumgarte_kp: Position gain K_p [1/s²].
        baumgarte_kd: Velocity gain K_d [1/s].
        proximal_accuracy: Absolute accuracy of the proximal iterations.
        proximal_mu: Proximal regularisation μ.
        proximal_iterations: Maximum proximal iterations.
    """

    def __init__(
        self,
        chain: ClosedChainModel,
        *,
        baumgarte_kp: float = 0.0,
        baumgarte_kd: float = 0.0,
        proximal_accuracy: float = 1e-12,
        proximal_mu: float = 1e-10,
        proximal_iterations: int = 10,
    ):
        self.chain = chain
        self.model = chain.model
        self.data = chain.model.createData()
        self.constraint_models = pin.StdVec_RigidConstraintModel()
        for cm in chain.constraint_models:
            copy = pin.RigidConstraintModel(cm)
            copy.setBaumgarteCorrectorParameters(pin.BaumgarteCorrectorParameters(baumgarte_kp, baumgarte_kd))
            self.constraint_models.append(copy)
        self.constraint_datas = pin.StdVec_RigidConstraintData()
        for cm in self.constraint_models:
            self.constraint_datas.append(cm.createData())
        self.settings = pin.ProximalSettings(proximal_accuracy, proximal_mu, proximal_iterations)
        pin.initConstraintDynamics(self.model, self.data, self.constraint_models, self.constraint_datas)

    def acceleration(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations [SI per joint], shape (nv,).

        Args:
            q: Configuration, shape (nq,).
            v: Velocity, shape (nv,).
            tau: Joint torques and forces (everything but gravity), shape (nv,).
        """
        return pin.constraintDynamics(self.model, self.data, q, v, tau, self.constraint_models, self.constraint_datas, self.settings).copy()
