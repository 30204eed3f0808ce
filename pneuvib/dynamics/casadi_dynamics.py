"""The machine's reduced dynamics as a named CasADi Function, for users' own CasADi problems.

``machine_dynamics(x, t, p) → ẋ`` with x = (x, z, γ, ẋ, ż, γ̇) of the platform
(world x–z plane, z up) and p = (F0, Δφ, k, c, ω), its Jacobians exact
(:mod:`pneuvib.dynamics.reduced_machine_dynamics`). Machines with a valve-fed
drive carry chamber pressures as extra states, which this Function does not
take: it refuses them.
"""

from __future__ import annotations

import numpy as np

from pneuvib.dynamics.jacobian_callback import JacobianCallback
from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.exceptions import InvalidParameterError
from pneuvib.machine.parameters import Machine


def machine_dynamics_function(machine: Machine) -> JacobianCallback:
    """CasADi Function 'machine_dynamics': (x [6], t [1], p [5]) → ẋ [6].

    Raises:
        InvalidParameterError: The drive is valve-fed (``drive.model = "chamber"``).
    """
    if machine.drive.model != "ideal":
        raise InvalidParameterError("drive.model", machine.drive.model, "'ideal': the chamber drive's pressures are extra states")
    dynamics = ReducedMachineDynamics(machine)

    def evaluate(x, t, p):
        r = dynamics.evaluate(x[:3], x[3:], float(t[0]), p)
        d_x = np.zeros((6, 6))
        d_x[:3, 3:] = np.eye(3)
        d_x[3:, :3], d_x[3:, 3:] = r.d_pose, r.d_rate
        d_t = np.r_[np.zeros(3), r.d_time][:, None]
        d_p = np.vstack([np.zeros((3, 5)), r.d_parameters])
        return np.r_[x[3:], r.acceleration], [d_x, d_t, d_p]

    return JacobianCallback("machine_dynamics", [6, 1, 5], 6, evaluate)
