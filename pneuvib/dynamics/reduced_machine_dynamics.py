"""A machine's dynamics in its platform's n independent coordinates, as compiled CasADi Functions.

State x = (y, ẏ[, w]): the platform's pose in the chart's coordinates (:mod:`pneuvib.model.mobility`:
(x, z, γ) for a planar machine, its CM in the world x–z plane and its tilt; (x, y, z, r) for a
spatial one, its CM and the rotation vector of its attitude; z up), their rates, and with the
valve-fed chamber drive the chambers' pressures w. The legs follow from y in closed form, every
loop closed, with v = Q ẏ and a = Q ÿ + b; projecting Pinocchio's inverse dynamics onto the
chart's tangent Q eliminates the closure forces:

    Qᵀ M Q ÿ = Qᵀ (τ − RNEA(q, v, b)),

written in SX (:mod:`pneuvib.dynamics.reduced_expressions`), so that every Jacobian is CasADi's
exact AD and every evaluation runs in CasADi's virtual machine or in C. The leg forces τ come from
the one force law (:mod:`pneuvib.forces`): linear or gas springs, the ideal or the chamber drive.
Design parameters p = (F0 [N], Δφ [rad], k [N/m], c [N s/m], ω [rad/s])
(:mod:`pneuvib.machine.design_parameters`).
"""

from __future__ import annotations

import functools
from typing import Optional

import numpy as np

from pneuvib.dynamics.reduced_expressions import CompiledFunctions
from pneuvib.forces.leg_force_law import LegForceLaw
from pneuvib.machine.design_parameters import geometry_of
from pneuvib.model.mobility import chart_of, layout_of, machine_model_of
from pneuvib.model.symbolic_inverse_dynamics import SymbolicInverseDynamics


class ReducedMachineDynamics(CompiledFunctions):
    """The reduced dynamics of any machine, planar or spatial (see the module's notes).

    Args:
        machine: The machine, with any spring and drive model.
        machine_model: Its Pinocchio model, if already built (see :meth:`with_geometry`).

    Attributes:
        coordinates: n, the platform's coordinates (3 planar, 6 spatial).
        reference_pose: The pose at which every stroke is zero, shape (n,).
        auxiliary_size: a, the chambers' pressures among the states (0 without the chamber drive).
        function, inverse_dynamics, rest: The compiled Functions (:class:`~pneuvib.dynamics.reduced_expressions.CompiledFunctions`).
    """

    @classmethod
    def of(cls, machine) -> "ReducedMachineDynamics":
        """The reduced dynamics of ``machine``, shared by every machine of its geometry (the design
        p = (F0, Δφ, k, c, ω) is their input: :func:`~pneuvib.machine.design_parameters.geometry_of`),
        built once per process for the last ``SHARED`` geometries."""
        return _shared_dynamics(geometry_of(machine))

    def __init__(self, machine, machine_model=None):
        self.machine = machine
        self.machine_model = machine_model_of(machine) if machine_model is None else machine_model
        self.chart = chart_of(self.machine_model)
        self.law = LegForceLaw(machine)
        mm = self.machine_model
        self.model = mm.model
        self.nv = mm.model.nv
        self.slide_q = np.array([leg.slide_q for leg in mm.legs])
        self.slide_v = np.array([leg.slide_v for leg in mm.legs])
        self.auxiliary_size = self.law.auxiliary_size
        self.moving_mass = float(sum(inertia.mass for inertia in self.model.inertias))  # [kg]
        self.evaluations = 0  # samples evaluated by the collocation, for its reports

    def soft_direction(self, parameters: np.ndarray, tolerance: float = 1e-9) -> Optional[np.ndarray]:
        """The direction of the platform's coordinates that the legs' springs do not hold at the
        reference pose, for design p: an eigenvector of Σ k_i J_iᵀ J_i (J the legs' stroke rates per
        coordinate rate, from the chart; k_i each leg's small-signal stiffness) whose eigenvalue is
        below ``tolerance`` times the largest, largest entry positive; or None, a layout that holds
        every direction. (Such a layout has no static equilibrium to linearise about.)"""
        jacobian = self.chart.tangent(self.reference_pose)[self.slide_v]
        stiffness = self.law.reference_stiffness(parameters)
        values, vectors = np.linalg.eigh(jacobian.T @ (stiffness[:, None] * jacobian))
        if values[0] > tolerance * values[-1]:
            return None
        direction = vectors[:, 0]
        return direction * np.sign(direction[np.argmax(np.abs(direction))])

    @functools.cached_property
    def structure(self) -> tuple:
        """What this machine's compiled rest Functions fix, hashable: the chart's topology, the
        Pinocchio tree and the zeros of its placements and inertias, the force law's structure and
        gravity. Machines of equal structure share :attr:`parametric_rest`, fed :meth:`machine_values`."""
        return (self.chart.topology, self._tree.structure, self.law.structure, tuple(self._tree.gravity))

    @functools.cached_property
    def _tree(self) -> SymbolicInverseDynamics:
        return SymbolicInverseDynamics(self.model)

    def machine_values(self, machine=None) -> Optional[np.ndarray]:
        """The ``machine`` input of :attr:`parametric_rest` for this machine (None) or another one:
        the chart's geometry (:meth:`PoseChart.geometry_of`), the tree's placement and inertia entries
        (:meth:`SymbolicInverseDynamics.values`) and the force law's constants; None when ``machine``
        is not of this one's structure (another tree, a zero of the tree where this one has none,
        another force law's structure)."""
        if machine is None:
            return np.concatenate([self.chart.geometry, self._tree.values(self.model), self.law.constants()])
        kept = self._machine_values.get(id(machine))
        if kept is not None and kept[0] is machine:  # a design problem's constraints ask for one machine's values each
            return kept[1]
        found = self._values_of(machine)
        if len(self._machine_values) >= KEPT_VALUES:
            self._machine_values.pop(next(iter(self._machine_values)))
        self._machine_values[id(machine)] = (machine, found)
        return found

    @functools.cached_property
    def _machine_values(self) -> dict:
        return {}  # id → (machine, its values), the last KEPT_VALUES machines asked for

    def _values_of(self, machine) -> Optional[np.ndarray]:
        law = LegForceLaw(machine)
        if law.structure != self.law.structure:
            return None
        layout = layout_of(machine)
        model = self.machine_model.tree_model(machine, layout, frames=False)
        tree = None if model is None else self._tree.values(model)
        if tree is None:
            return None
        return np.concatenate([self.chart.geometry_of(layout), tree, law.constants()])

    def reference_poses(self, values: np.ndarray) -> np.ndarray:
        """The reference pose of each row of :meth:`machine_values`, shape (k, n) (the chart's)."""
        return self.chart.reference_poses(values)

    def with_geometry(self, machine) -> "ReducedMachineDynamics":
        """The dynamics of ``machine``, another geometry of this kinematic tree, its model updated
        from this one's (:meth:`MachineModel.with_geometry`) rather than built from URDF text where
        the model can."""
        return ReducedMachineDynamics(machine, self.machine_model.with_geometry(machine))


SHARED = 8  # geometries whose reduced dynamics ReducedMachineDynamics.of keeps
KEPT_VALUES = 64  # machines whose machine_values() a dynamics object keeps


@functools.lru_cache(maxsize=SHARED)
def _shared_dynamics(geometry) -> ReducedMachineDynamics:
    return ReducedMachineDynamics(geometry)
