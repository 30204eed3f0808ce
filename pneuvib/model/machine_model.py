"""A machine's closed-chain model with names resolved: platform and leg joints.

Coordinates the user sees: the platform pose (x [m], z [m], γ [rad]) is the
world position of the platform's CM in the x–z plane (z up) and its tilt,
counter-clockwise with x to the right and z up.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np
import pinocchio as pin

from pneuvib.machine.layout import MachineLayout
from pneuvib.machine.parameters import Machine
from pneuvib.model.assembly import assemble
from pneuvib.model.closed_chain_model import ClosedChainModel
from pneuvib.urdf.machine_urdf import PLATFORM_JOINT, PLATFORM_LINK, leg_joint_names, urdf_string


@dataclass(frozen=True)
class LegJoints:
    """Where one leg's joints sit in the model's vectors.

    Attributes:
        name: Leg name.
        slide_q: Index of the slide (stroke [m]) in q.
        slide_v: Index of the slide rate [m/s] in v.
        pivot_q: Index of the base revolute angle [rad] in q.
        pivot_v: Index of the base revolute rate [rad/s] in v.
    """

    name: str
    slide_q: int
    slide_v: int
    pivot_q: int
    pivot_v: int


class MachineModel:
    """The closed-chain Pinocchio model of a machine, generated from its URDF.

    Args:
        machine: The machine description.

    Attributes:
        machine: The description.
        layout: Bodies placed at the reference pose.
        chain: Tree model, geometry and loop closures.
        legs: Joint indices of each leg, in machine order.
        platform_q: Slice of the planar joint in q (x, z − H0, cos γ, sin γ).
        platform_v: Slice of the planar joint in v.
        platform_frame: Frame id of the platform link (origin at its CM).
    """

    def __init__(self, machine: Machine):
        self.machine = machine
        self.layout = MachineLayout.from_machine(machine)
        self.chain = ClosedChainModel.from_urdf(urdf_string(machine))
        model = self.chain.model
        self.legs = tuple(self._leg_joints(leg.name) for leg in machine.legs)
        platform = model.joints[model.getJointId(PLATFORM_JOINT)]
        self.platform_q = slice(platform.idx_q, platform.idx_q + platform.nq)
        self.platform_v = slice(platform.idx_v, platform.idx_v + platform.nv)
        self.platform_frame = model.getFrameId(PLATFORM_LINK, pin.FrameType.BODY)
        self._data = model.createData()

    @property
    def model(self) -> pin.Model:
        """The Pinocchio tree model."""
        return self.chain.model

    def reference_configuration(self) -> np.ndarray:
        """The reference pose (platform at height H0, every stroke zero), shape (nq,)."""
        return pin.neutral(self.model)

    def configuration_at_pose(self, x: float, z: float, tilt: float, guess: Optional[np.ndarray] = None) -> np.ndarray:
        """The assembled configuration with the platform CM at (x, z) [m], tilted by γ [rad].

        The legs start from their closed-form vector loop (or from ``guess``)
        and Newton's method on the URDF's closures finishes the assembly.

        Args:
            x, z, tilt: The platform pose.
            guess: Leg joints to start Newton's method from instead; None
                takes the closed form.

        Raises:
            AssemblyError: The legs cannot reach that pose.
        """
        if guess is None:
            q = self.reference_configuration()
            for leg, joints in zip(self.layout.legs, self.legs):
                q[joints.pivot_q], q[joints.slide_q] = leg.joint_positions(x, z, tilt)
        else:
            q = np.array(guess, dtype=float)
        height = self.layout.platform_origin_in_world[2]
        q[self.platform_q] = [x, z - height, math.cos(tilt), math.sin(tilt)]
        platform = set(range(self.platform_v.start, self.platform_v.stop))
        free = [i for i in range(self.model.nv) if i not in platform]
        return assemble(self.chain, q, free_dofs=free, data=self._data)

    def platform_pose(self, q: np.ndarray) -> np.ndarray:
        """Platform pose (x [m], z [m], γ [rad]) in the world x–z plane, shape (3,)."""
        x, dz, cos_tilt, sin_tilt = q[self.platform_q]
        height = self.layout.platform_origin_in_world[2]
        return np.array([x, height + dz, math.atan2(sin_tilt, cos_tilt)])

    def platform_poses(self, qs: np.ndarray) -> np.ndarray:
        """:meth:`platform_pose` of each row of ``qs``, shape (n, 3)."""
        x, dz, cos_tilt, sin_tilt = np.asarray(qs)[:, self.platform_q].T
        height = self.layout.platform_origin_in_world[2]
        return np.column_stack([x, height + dz, np.arctan2(sin_tilt, cos_tilt)])

    def _leg_joints(self, name: str) -> LegJoints:
        pivot, slide = (self.model.joints[self.model.getJointId(j)] for j in leg_joint_names(name))
        return LegJoints(name, slide.idx_q, slide.idx_v, pivot.idx_q, pivot.idx_v)
