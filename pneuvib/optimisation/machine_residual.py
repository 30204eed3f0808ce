"""The periodic orbit's collocation residual as a function of the machine's own values too.

:class:`MachineResidual` is the CasADi Function (x, p, g) → [R; S; strokes] of
:meth:`PeriodicOrbit.residual_and_jacobians` evaluated with the dynamics of the
machine whose values are g (:class:`~pneuvib.optimisation.design_space.DesignSpace`):
∂/∂x and ∂/∂p exact, ∂/∂g by central differences of the rebuilt dynamics at the
same samples (each machine's dynamics cached, its Pinocchio model updated from
the nominal one's rather than built from URDF text).
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from pneuvib.dynamics.jacobian_callback import JacobianCallback
from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.optimisation.design_space import DesignSpace
from pneuvib.steady_state.periodic_orbit import PeriodicOrbit

CACHED_MACHINES = 48  # dynamics kept: a Jacobian needs 2 per machine value around the current one


class MachineResidual(JacobianCallback):
    """CasADi Function 'collocation_with_machine_values': (x, p, g) → [R; S; strokes].

    Args:
        orbit: The periodic orbit of the nominal machine (its samples and sizes).
        space: The machine values g.
    """

    def __init__(self, orbit: PeriodicOrbit, space: DesignSpace):
        self.orbit, self.space = orbit, space
        self._dynamics: OrderedDict = OrderedDict()
        size = orbit.state_size + orbit.samples * orbit.n_legs
        super().__init__("collocation_with_machine_values", [orbit.state_size, 5, len(space.variables)], size, self._evaluate)

    def dynamics_at(self, values) -> ReducedMachineDynamics:
        """The reduced dynamics of the machine with values g (cached)."""
        key = tuple(float(v) for v in values)
        if key not in self._dynamics:
            self._dynamics[key] = self.orbit.dynamics.with_geometry(self.space.machine_at(key))
            if len(self._dynamics) > CACHED_MACHINES:
                self._dynamics.popitem(last=False)
        self._dynamics.move_to_end(key)
        return self._dynamics[key]

    def _evaluate(self, x: np.ndarray, p: np.ndarray, g: np.ndarray):
        value, (d_x, d_p) = self.orbit.residual_and_jacobians(x, p, self.dynamics_at(g))
        d_g = self.space.derivative(lambda values: self.orbit.residual_value(x, p, self.dynamics_at(values)), g)
        return value, [d_x, d_p, d_g]
