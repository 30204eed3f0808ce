"""The leg layout's constraints of the machine-design problems, as CasADi Functions.

* **Inclination** of every leg from the horizontal at the reference pose,
  within a stated range (the paper recommends legs near 45°): by default
  ``INCLINATION_RANGE``, 30° to 60°.
* **Closed length**: no leg shorter than its cylinder can close to. ASSUMPTION:
  a cylinder's dead length (pivot to pivot fully retracted, less its stroke)
  is ``DEAD_LENGTH`` + ``DEAD_LENGTH_PER_BORE`` × bore, 0.09 m + 2 × bore, as
  ISO 15552 cylinders with a rear clevis and a rod clevis (Ø32: 154 mm, Ø40:
  170 mm); the cylinder's stroke is the legs' stroke range. The spare length
  L0 + s_min − (dead + s_max − s_min) stays ≥ 0.
* **Spring range**: a leg that follows the common stiffness k must reach it by
  its charge pressure, so when its bore varies, k stays within the range its
  gas spring reaches at that bore (atmospheric to ``pneumatics.max_pressure``).
* **Condition number** of the dimensionless leg-rate Jacobian along the orbit
  (:meth:`InverseKinematics.condition`) below a stated bound, by default
  ``MAX_CONDITION``, 10 (the reference machine: 1.9), away from singular poses.

Their derivatives in the machine values are central differences
(:meth:`DesignSpace.derivative`) of the leg layout, its inclinations and
lengths; the condition numbers are CasADi expressions of the orbit's poses and
the layout's numbers (exact derivatives in both).
"""

from __future__ import annotations

import math

import casadi
import numpy as np

from pneuvib.dynamics.jacobian_callback import JacobianCallback
from pneuvib.kinematics.compiled_pose_figures import geometry_vector, pose_figures_function
from pneuvib.model.mobility import layout_of
from pneuvib.machine.parameters import Machine
from pneuvib.optimisation.design_space import DesignSpace
from pneuvib.pneumatics.gas_spring import GasSpring

INCLINATION_RANGE = (math.radians(30.0), math.radians(60.0))  # [rad] from the horizontal
DEAD_LENGTH = 0.09  # [m]
DEAD_LENGTH_PER_BORE = 2.0  # [-]
MAX_CONDITION = 10.0  # [-]
CONDITION_STEPS = (12, 12)  # Newton steps to JᵀJ's smallest and largest eigenvalue in a design problem (8 and 6 converge the hexapod's)


def closed_length(machine: Machine, bore: float) -> float:
    """A cylinder's length fully retracted, pivot to pivot: dead length + stroke [m]."""
    limits = machine.stroke_limits
    return DEAD_LENGTH + DEAD_LENGTH_PER_BORE * bore + (limits.longest - limits.shortest)


def leg_layout_values(machine) -> tuple[np.ndarray, np.ndarray]:
    """(inclinations [rad] from the horizontal at the reference pose, spare lengths [m] beyond the
    closed length at the shortest stroke), one per leg in machine order, for either mobility."""
    layout = layout_of(machine)
    inclinations, spare = [], []
    for leg in layout.legs:
        dx, dy, dz = layout.platform_origin_in_world + leg.platform_pivot_in_platform - leg.base_pivot_in_world
        inclinations.append(math.atan2(abs(dz), math.hypot(dx, dy)))
        spare.append(leg.reference_length + machine.stroke_limits.shortest - closed_length(machine, leg.leg.bore))
    return np.array(inclinations), np.array(spare)


class LegLayoutConstraints(JacobianCallback):
    """CasADi Function 'leg_layout': g → [inclinations (n_legs) [rad]; spare lengths (n_legs) [m]]."""

    def __init__(self, space: DesignSpace):
        self.space = space
        n = len(space.machine.legs)
        super().__init__("leg_layout", [len(space.variables)], 2 * n, self._evaluate, self._values)

    def _values(self, g):
        return np.concatenate(leg_layout_values(self.space.machine_at(g)))

    def _evaluate(self, g: np.ndarray):
        return self._values(g), [self.space.derivative(self._values, g)]


class LayoutGeometry(JacobianCallback):
    """CasADi Function 'layout_geometry': g → the layout's numbers that the leg-rate Jacobian takes
    (:func:`~pneuvib.kinematics.compiled_pose_figures.geometry_vector`), by central differences
    (:meth:`DesignSpace.derivative`)."""

    def __init__(self, space: DesignSpace):
        self.space = space
        self.length = space.machine.platform.length / 2.0  # [m], scales the rotation columns, as the kinematics do
        super().__init__("layout_geometry", [len(space.variables)], len(self._values(space.nominal)), self._evaluate, self._values)

    def _values(self, g):
        return geometry_vector(layout_of(self.space.machine_at(g)), self.length)

    def _evaluate(self, g: np.ndarray):
        return self._values(g), [self.space.derivative(self._values, g)]


class ConditionNumbers:
    """(Y (n M: the M poses of n coordinates, interleaved), g) → the leg-rate Jacobian's condition
    number at each of the M poses, as CasADi expressions: the SX Function of
    :mod:`~pneuvib.kinematics.compiled_pose_figures` (the extreme eigenvalues of JᵀJ by Newton's
    method, ``CONDITION_STEPS`` steps each), exact in the poses and in the layout's numbers, which
    come from g through :class:`LayoutGeometry`."""

    def __init__(self, space: DesignSpace, samples: int, coordinates: int):
        self.samples, self.coordinates = samples, coordinates
        self.geometry = LayoutGeometry(space)  # CasADi holds callbacks by reference: it lives as long as this
        self.mapped = pose_figures_function(len(space.machine.legs), coordinates, CONDITION_STEPS).map(samples)

    def __call__(self, y, g):
        poses = casadi.reshape(y, self.coordinates, self.samples)
        return self.mapped(poses, casadi.repmat(self.geometry(g), 1, self.samples))[0, :].T


def spring_ranges(machine: Machine, legs) -> np.ndarray:
    """(lowest, highest) stiffness [N/m] each of ``legs`` (names) reaches by its charge pressure, flattened."""
    by_name = {leg.name: leg for leg in machine.legs}
    lowest = machine.pneumatics.atmospheric_pressure  # a charge every spring takes; its range does not depend on it
    return np.concatenate([GasSpring.of_leg(machine, by_name[name], charge_pressure=lowest).stiffness_range() for name in legs])


class SpringRanges(JacobianCallback):
    """CasADi Function 'spring_ranges': g → (k_low, k_high) of each leg that follows k, flattened [N/m]."""

    def __init__(self, space: DesignSpace, legs):
        self.space, self.legs = space, tuple(legs)
        super().__init__("spring_ranges", [len(space.variables)], 2 * len(self.legs), self._evaluate, self._values)

    def _values(self, g):
        return spring_ranges(self.space.machine_at(g), self.legs)

    def _evaluate(self, g: np.ndarray):
        return self._values(g), [self.space.derivative(self._values, g)]
