"""A spatial machine's closed-chain model with names resolved: the platform's free flyer and the legs' slides.

Coordinates the user sees: the platform pose (x, y, z [m], r_x, r_y, r_z [rad]) is the world
position of the platform's CM (z up) and the rotation vector of its attitude (axis × angle, world
axes; the platform's axes are the world's at the reference pose).
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import pinocchio as pin

from pneuvib.machine.spatial_layout import SpatialLayout
from pneuvib.machine.spatial_machine import SpatialMachine
from pneuvib.model.closed_chain_model import ClosedChainModel
from pneuvib.model.machine_model import LegJoints, tree_model_of
from pneuvib.urdf.machine_urdf import loop_closures, platform_joint_names, spatial_joint_names, spatial_machine_urdf, urdf_string


class SpatialMachineModel:
    """The closed-chain Pinocchio model of a spatial machine, generated from its URDF.

    Args:
        machine: The spatial machine.
        chain, layout: Its closed chain and layout, if already made (see :meth:`with_geometry`).

    Attributes:
        machine: The description.
        layout: Bodies placed at the reference pose.
        chain: Tree model, geometry and loop closures (18 equations for six legs).
        legs: Each leg's slide (and first universal revolute, as ``pivot``) in q and v.
        platform_joints: The platform's joints (:func:`~pneuvib.urdf.machine_urdf.platform_joint_names`):
            the free flyer (q: x, y, z − H0, quaternion x, y, z, w), or one a free coordinate.
    """

    def __init__(self, machine: SpatialMachine, chain: Optional[ClosedChainModel] = None, layout: Optional[SpatialLayout] = None):
        self.machine = machine
        self.layout = SpatialLayout.from_machine(machine) if layout is None else layout
        self.chain = ClosedChainModel.from_urdf(urdf_string(machine)) if chain is None else chain
        model = self.chain.model
        self.legs = tuple(self._leg_joints(leg.name) for leg in machine.legs)
        self.platform_joints = tuple(model.joints[model.getJointId(name)] for name in platform_joint_names(machine))

    def with_geometry(self, machine: SpatialMachine) -> "SpatialMachineModel":
        """The model of ``machine``, whose kinematic tree is this one's, made from a copy of this
        Pinocchio model (:meth:`tree_model`) with ``machine``'s loop closures; a machine of another
        tree is built anew."""
        layout = SpatialLayout.from_machine(machine)
        model = self.tree_model(machine, layout)
        if model is None:
            return SpatialMachineModel(machine, layout=layout)
        chain = self.chain.with_closures(model, loop_closures(machine, layout), lambda: urdf_string(machine))
        return SpatialMachineModel(machine, chain, layout)

    def tree_model(self, machine: SpatialMachine, layout: Optional[SpatialLayout] = None, *, frames: bool = True) -> Optional[pin.Model]:
        """A copy of this Pinocchio model with ``machine``'s joint placements, inertias and frames
        (:func:`~pneuvib.model.machine_model.tree_model_of`); None when its tree is not this one's."""
        return tree_model_of(self.model, spatial_machine_urdf(machine, layout).robot, frames=frames)

    @property
    def model(self) -> pin.Model:
        return self.chain.model

    def reference_configuration(self) -> np.ndarray:
        """The reference pose (platform level, CM at (0, 0, H0), every stroke zero), shape (nq,)."""
        return pin.neutral(self.model)

    def platform_poses(self, qs: np.ndarray) -> np.ndarray:
        """Platform poses of each row of ``qs`` in the machine's free coordinates (x, y, z, r_x, r_y,
        r_z less the held ones), shape (n, c)."""
        qs = np.atleast_2d(qs)
        free = list(self.machine.free_coordinates)
        if self.machine.held:  # one joint a free coordinate, from the reference pose
            return self.layout.reference_pose[free] + qs[:, [joint.idx_q for joint in self.platform_joints]]
        origin, start = self.layout.platform_origin_in_world, self.platform_joints[0].idx_q
        poses = np.empty((len(qs), 6))
        for i, q in enumerate(qs):
            values = q[start : start + 7]
            poses[i, :3] = origin + values[:3]
            poses[i, 3:] = pin.log3(pin.Quaternion(values[6], *values[3:6]).toRotationMatrix())
        return poses

    def _leg_joints(self, name: str) -> LegJoints:
        first, _, slide = (self.model.joints[self.model.getJointId(j)] for j in spatial_joint_names(name))
        return LegJoints(name, slide.idx_q, slide.idx_v, first.idx_q, first.idx_v)
