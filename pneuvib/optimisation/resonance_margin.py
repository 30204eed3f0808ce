"""The resonance margin as a design problems' constraint: the drive kept a margin from every natural frequency.

For each undamped natural frequency ω_i of the linear model about the design's loaded equilibrium
(:class:`~pneuvib.linear.linear_batch.LinearBatch`), the constraint is

    g_i = (ω / ω_i − 1)² − m² ≥ 0,

that is |f_drive − f_i| ≥ m f_i, the feasibility report's resonance item
(:data:`~pneuvib.feasibility.feasibility_report.RESONANCE_MARGIN`, 10 % by default) held by
IPOPT. Its derivatives are exact: with K = ∂r/∂y and M the reduced mass at the equilibrium y*
(r(y*, p) = 0) and φ_i the mass-normalised mode shape, the eigenvalue λ_i = ω_i² moves by

    dλ_i = ∂/∂(p, c) [φ_iᵀ (K − λ_i M) φ_i] + ∂/∂y [φ_iᵀ (K − λ_i M) φ_i] dy*,   dy* = −K⁻¹ ∂r/∂(p, c),

from CasADi's AD of the rest linearisation, in p and in the machine's values c (the parametric
Functions); c follows the design's machine values g by :class:`~pneuvib.optimisation.machine_residual.MachineValues`
(its central differences, shared with the collocation's). The frequencies are smooth in the
design wherever they are distinct, and a margin keeps the drive away from the one place (a
crossing with the drive) where the constraint changes its active mode.
"""

from __future__ import annotations

import functools
from typing import Optional

import casadi
import numpy as np

from pneuvib.dynamics.jacobian_callback import JacobianCallback
from pneuvib.dynamics.reduced_expressions import rest_functions
from pneuvib.exceptions import InputError, PneuvibError
from pneuvib.feasibility.feasibility_report import RESONANCE_MARGIN
from pneuvib.linear.linear_batch import LinearBatch
from pneuvib.machine.design_parameters import OMEGA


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
        values: The map from the machine values varied to the parametric Functions' values
            (:class:`~pneuvib.optimisation.machine_residual.MachineValues`), if any are varied.
    """

    def __init__(self, dynamics, margin: float = RESONANCE_MARGIN, values=None):
        self.dynamics, self.margin, self.values = dynamics, checked_margin(margin), values
        self.space = None if values is None else values.space
        inputs = [5] + ([len(self.space.variables)] if values is not None else [])
        super().__init__("resonance_margins", inputs, dynamics.coordinates, self._evaluate, self._value)

    def margins(self, designs: np.ndarray, values: Optional[np.ndarray] = None) -> np.ndarray:
        """g_i of each design p (rows), of the machine at the varied values ``values``, shape (k, n)."""
        return self._margins(np.atleast_2d(designs), values)[0]

    def _margins(self, designs: np.ndarray, values: Optional[np.ndarray]):
        """(g_i (k, n), the linear batch or None, the machine's parametric values or None)."""
        machines = found = None
        if values is not None:
            found = self.dynamics.machine_values(self.space.machine_at(values))
            if found is None:
                return np.full((len(designs), self.dynamics.coordinates), np.nan), None, None
            machines = np.tile(found, (len(designs), 1))
        try:
            batch = LinearBatch(self.dynamics, designs, machines=machines)
        except PneuvibError:  # no loaded equilibrium to linearise about
            return np.full((len(designs), self.dynamics.coordinates), np.nan), None, None
        ratio = designs[:, OMEGA, None] / (2.0 * np.pi * batch.frequencies)  # NaN where a mode has negative stiffness
        return (ratio - 1.0) ** 2 - self.margin**2, batch, found

    def _value(self, p: np.ndarray, values: Optional[np.ndarray] = None) -> np.ndarray:
        return self.margins(p[None, :], values)[0]

    @functools.cached_property
    def _sensitivity(self) -> casadi.Function:
        parametric = self.values is not None
        rest = (self.dynamics.parametric_rest if parametric else self.dynamics.rest)[1]
        if rest.class_name() != "SXFunction":  # machine code from the function store: AD needs the expressions
            rest = rest_functions(self.dynamics, parametric=parametric)[1]
        return sensitivity_function(rest)

    def _evaluate(self, p: np.ndarray, values: Optional[np.ndarray] = None):
        margins, batch, machine = self._margins(p[None, :], values)
        n = self.dynamics.coordinates
        size = 5 + (0 if machine is None else len(machine))
        if batch is None:
            d_margins = np.full((n, size), np.nan)
        else:
            omega = p[OMEGA]
            squared = (2.0 * np.pi * batch.frequencies[0]) ** 2  # λ_i = ω_i²
            arguments = [batch.equilibrium[0], p] + ([] if machine is None else [machine])
            d_margins = np.empty((n, size))
            for i in range(n):
                form, d_residual, stiffness = (np.array(v) for v in self._sensitivity(*arguments, batch.shapes[0][:, i], squared[i]))
                shift = -np.linalg.solve(stiffness, d_residual)  # dy*/d(p, c)
                d_squared = form[0, n:] + form[0, :n] @ shift
                natural = np.sqrt(squared[i])
                ratio = omega / natural
                d_ratio = -ratio / (2.0 * squared[i]) * d_squared
                d_ratio[OMEGA] += 1.0 / natural
                d_margins[i] = 2.0 * (ratio - 1.0) * d_ratio
        jacobians = [d_margins[:, :5]]
        if values is not None:
            jacobians.append(d_margins[:, 5:] @ self.values.value_and_jacobians(values)[1][0])
        return margins[0], jacobians


def sensitivity_function(rest: casadi.Function) -> casadi.Function:
    """'resonance_sensitivity' (the rest linearisation's inputs: pose, p[, machine]; φ [n], λ) →
    (∂/∂(pose, p[, machine]) of φᵀ (K − λ M) φ, shape (1, n + 5[ + c]); ∂r/∂(p[, machine]), shape
    (n, 5[ + c]); K = ∂r/∂pose, shape (n, n)), r the rest residual and M the reduced mass."""
    inputs = [casadi.SX.sym(name, *rest.size_in(i)) for i, name in enumerate(rest.name_in())]
    outputs = dict(zip(rest.name_out(), rest(*inputs)))
    pose, rest_of = inputs[0], casadi.vertcat(*inputs[1:])
    shape, eigenvalue = casadi.SX.sym("phi", pose.numel()), casadi.SX.sym("lambda")
    residual = outputs["residual"]
    stiffness = casadi.jacobian(residual, pose)
    form = casadi.bilin(stiffness - eigenvalue * outputs["reduced_mass"], shape, shape)
    return casadi.Function(
        "resonance_sensitivity",
        [*inputs, shape, eigenvalue],
        [casadi.jacobian(form, casadi.vertcat(pose, rest_of)), casadi.jacobian(residual, rest_of), stiffness],
    )
