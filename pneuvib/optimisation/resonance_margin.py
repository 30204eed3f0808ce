"""The resonance margin as a design problems' constraint: the drive kept a margin from every natural frequency.

For each undamped natural frequency ω_i of the linear model about the design's loaded equilibrium
(:class:`~pneuvib.linear.linear_batch.LinearBatch`), the constraint is

    g_i = (ω / ω_i − 1)² − m² ≥ 0,

that is |f_drive − f_i| ≥ m f_i, the feasibility report's resonance item
(:data:`~pneuvib.feasibility.feasibility_report.RESONANCE_MARGIN`, 10 % by default) held by
IPOPT. Its derivatives are central differences of the linear model: in p, all in one batch of the
compiled rest Functions; in the machine's own values (when they vary), one batch a value. The
frequencies are smooth in the design wherever they are distinct, and a margin keeps the drive
away from the one place (a crossing with the drive) where the constraint changes its active mode.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from pneuvib.dynamics.jacobian_callback import JacobianCallback
from pneuvib.exceptions import InputError, PneuvibError
from pneuvib.feasibility.feasibility_report import RESONANCE_MARGIN
from pneuvib.linear.linear_batch import LinearBatch
from pneuvib.machine.design_parameters import OMEGA

PARAMETER_STEP = 1e-6  # relative central-difference step in p (absolute for an entry at 0)


def checked_margin(margin: float) -> float:
    """``margin`` as a fraction in [0, 1), 0 turning the constraint off.

    Raises:
        InputError: Out of that range.
    """
    if not (isinstance(margin, (int, float)) and 0.0 <= margin < 1.0):
        raise InputError("resonance_margin", margin, "a fraction in [0, 1), e.g. 0.1 for 10 %; 0 turns it off")
    return float(margin)


class ResonanceMargins(JacobianCallback):
    """CasADi Function 'resonance_margins': (p [5][, g: the machine values varied]) → g_i per mode
    (see the module's notes), NaN where the equilibrium is unstable or not found.

    Args:
        dynamics: The machine's reduced dynamics (any mobility).
        margin: m, a fraction of each natural frequency (:data:`RESONANCE_MARGIN` by default).
        space: The machine values varied (:class:`~pneuvib.optimisation.design_space.DesignSpace`),
            if any: the designs then go through the parametric Functions of the machine's structure.
    """

    def __init__(self, dynamics, margin: float = RESONANCE_MARGIN, space=None):
        self.dynamics, self.margin, self.space = dynamics, checked_margin(margin), space
        inputs = [5] + ([len(space.variables)] if space is not None else [])
        super().__init__("resonance_margins", inputs, dynamics.coordinates, self._evaluate, self._value)

    def margins(self, designs: np.ndarray, values: Optional[np.ndarray] = None) -> np.ndarray:
        """g_i of each design p (rows), of the machine at the varied values ``values``, shape (k, n)."""
        designs = np.atleast_2d(designs)
        machines = None
        if values is not None:
            found = self.dynamics.machine_values(self.space.machine_at(values))
            if found is None:
                return np.full((len(designs), self.dynamics.coordinates), np.nan)
            machines = np.tile(found, (len(designs), 1))
        try:
            batch = LinearBatch(self.dynamics, designs, machines=machines)
        except PneuvibError:  # no loaded equilibrium to linearise about
            return np.full((len(designs), self.dynamics.coordinates), np.nan)
        ratio = designs[:, OMEGA, None] / (2.0 * np.pi * batch.frequencies)  # NaN where a mode has negative stiffness
        return (ratio - 1.0) ** 2 - self.margin**2

    def _value(self, p: np.ndarray, values: Optional[np.ndarray] = None) -> np.ndarray:
        return self.margins(p[None, :], values)[0]

    def _evaluate(self, p: np.ndarray, values: Optional[np.ndarray] = None):
        steps = PARAMETER_STEP * np.where(p != 0.0, np.abs(p), 1.0)
        rows = np.vstack([p, p + np.diag(steps), p - np.diag(steps)])
        found = self.margins(rows, values)
        value, up, down = found[0], found[1:6], found[6:]
        jacobians = [((up - down) / (2.0 * steps[:, None])).T]
        if values is not None:
            jacobians.append(self.space.derivative(lambda varied: self.margins(p[None, :], varied)[0], values))
        return value, jacobians
