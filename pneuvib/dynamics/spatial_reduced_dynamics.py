"""A spatial machine's dynamics in the platform's six coordinates, as compiled CasADi Functions.

y = (x, y, z [m], r_x, r_y, r_z [rad]): the CM's world position (z up) and the rotation vector of
the platform's attitude. The legs follow from y in closed form (:mod:`pneuvib.model.spatial_pose_chart`,
every loop closed), and the accelerations are the projected inverse dynamics
Qᵀ (RNEA(q, v, Q ÿ + b) − τ) = 0 written in SX over the model's own tree, as for a planar
machine (:mod:`pneuvib.dynamics.reduced_expressions`): exact Jacobians by CasADi's AD, evaluated in C.
Linear springs and the ideal drive (the compiled force law's reach).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from pneuvib.dynamics.reduced_expressions import CompiledFunctions
from pneuvib.forces.leg_force_law import LegForceLaw
from pneuvib.machine.spatial_machine import SpatialMachine
from pneuvib.model.spatial_machine_model import SpatialMachineModel
from pneuvib.model.spatial_pose_chart import SpatialPoseChart


class SpatialReducedDynamics(CompiledFunctions):
    """The reduced dynamics of a spatial machine (see the module's notes).

    Args:
        machine: The spatial machine (linear or gas springs, the ideal drive).
        machine_model: Its Pinocchio model, if already built.

    Attributes:
        coordinates: 6.
        reference_pose: (0, 0, H0, 0, 0, 0).
        function, rest: The compiled Functions (:class:`~pneuvib.dynamics.reduced_expressions.CompiledFunctions`).
    """

    coordinates = 6

    def __init__(self, machine: SpatialMachine, machine_model: Optional[SpatialMachineModel] = None):
        self.machine = machine
        self.machine_model = SpatialMachineModel(machine) if machine_model is None else machine_model
        self.model = self.machine_model.model
        self.nv = self.model.nv
        self.chart = SpatialPoseChart(self.machine_model)
        self.law = LegForceLaw(machine)
        self.slide_q = np.array([leg.slide_q for leg in self.machine_model.legs])
        self.slide_v = np.array([leg.slide_v for leg in self.machine_model.legs])
        self.reference_pose = np.r_[self.machine_model.layout.platform_origin_in_world, np.zeros(3)]
