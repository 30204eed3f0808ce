"""The periodic orbit's collocation residual as a function of the machine's own values too.

:class:`MachineResidual` gives [G; S; strokes] at (x, p, g): the collocation
(:meth:`~pneuvib.steady_state.periodic_orbit.PeriodicOrbit.collocation`) on the parametric
Functions of the machine's structure, fed the machine values of the machine whose design values
are g (:class:`~pneuvib.optimisation.design_space.DesignSpace`). Its derivatives by x, p and the
machine values (the chart's geometry, the tree's placements and inertias, the force law's
constants) are CasADi's exact AD; only the map from g to those values (pivots to the chart's
geometry, bores to areas and leg masses: no dynamics) is differentiated by central differences
(:class:`MachineValues`).
"""

from __future__ import annotations

import casadi
import numpy as np

from pneuvib.dynamics.jacobian_callback import JacobianCallback
from pneuvib.exceptions import InputError
from pneuvib.optimisation.design_space import DesignSpace
from pneuvib.steady_state.periodic_orbit import PeriodicOrbit


class MachineValues(JacobianCallback):
    """CasADi Function 'machine_values': g → the machine values of the machine at g
    (:meth:`~pneuvib.dynamics.reduced_machine_dynamics.ReducedMachineDynamics.machine_values`).

    Raises:
        InputError: A value of g gives a machine of another structure (a leg's own value
            that the parametric Functions fix).
    """

    def __init__(self, orbit: PeriodicOrbit, space: DesignSpace):
        self.dynamics, self.space = orbit.dynamics, space
        size = len(self.dynamics.machine_values())
        super().__init__("machine_values", [len(space.variables)], size, self._evaluate, self.values)

    def values(self, g) -> np.ndarray:
        found = self.dynamics.machine_values(self.space.machine_at(g))
        if found is None:
            raise InputError(
                "variables", self.space.names, "machine values that keep the machine's structure (its legs' kinds and own values)"
            )
        return found

    def _evaluate(self, g: np.ndarray):
        return self.values(g), [self.space.derivative(self.values, g)]


class MachineResidual:
    """[G; S; strokes] at (x, p, g) as CasADi expressions (see the module's notes).

    Args:
        orbit: The periodic orbit of the nominal machine (its samples and sizes).
        space: The machine values g.
    """

    def __init__(self, orbit: PeriodicOrbit, space: DesignSpace):
        self.orbit, self.space = orbit, space
        self.values = MachineValues(orbit, space)  # CasADi holds callbacks by reference: it lives as long as this

    def __call__(self, x, p, g):
        machine = self.values(g)
        return casadi.vertcat(self.orbit.collocation(x, p, machine), self.orbit.strokes(x, machine))
