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
from pneuvib.urdf.machine_urdf import PLATFORM_JOINT, PLATFORM_LINK, leg_joint_names, loop_closures, machine_urdf, urdf_string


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

    def __init__(self, machine: Machine, chain: Optional[ClosedChainModel] = None, layout: Optional[MachineLayout] = None):
        self.machine = machine
        self.layout = MachineLayout.from_machine(machine) if layout is None else layout
        self.chain = ClosedChainModel.from_urdf(urdf_string(machine)) if chain is None else chain
        model = self.chain.model
        self.legs = tuple(self._leg_joints(leg.name) for leg in machine.legs)
        platform = model.joints[model.getJointId(PLATFORM_JOINT)]
        self.platform_q = slice(platform.idx_q, platform.idx_q + platform.nq)
        self.platform_v = slice(platform.idx_v, platform.idx_v + platform.nv)
        self.platform_frame = model.getFrameId(PLATFORM_LINK, pin.FrameType.BODY)
        self._data = model.createData()

    def with_geometry(self, machine: Machine) -> "MachineModel":
        """The model of ``machine``, whose kinematic tree is this one's (the same legs, joints and
        links), made from a copy of this Pinocchio model (:meth:`tree_model`) with the loop closures
        of ``machine``'s URDF description; a machine of another tree is built anew."""
        layout = MachineLayout.from_machine(machine)
        model = self.tree_model(machine, layout)
        if model is None:
            return MachineModel(machine)
        chain = self.chain.with_closures(model, loop_closures(machine, layout), lambda: urdf_string(machine))
        return MachineModel(machine, chain, layout)

    def tree_model(self, machine: Machine, layout: Optional[MachineLayout] = None, *, frames: bool = True) -> Optional[pin.Model]:
        """A copy of this Pinocchio model with ``machine``'s joint placements, inertias and frames
        (:func:`tree_model_of`); None when ``machine``'s kinematic tree is not this one's."""
        return tree_model_of(self.model, machine_urdf(machine, layout).robot, frames=frames)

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
            ComputationError: The legs cannot reach that pose (problem "assembly").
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


def tree_model_of(model: pin.Model, robot, *, frames: bool = True) -> Optional[pin.Model]:
    """A copy of ``model`` with the joint placements, inertias and (unless not ``frames``) frames
    of ``robot``, a machine's URDF description (yourdfpy), which is built but neither written nor
    parsed; None when ``robot``'s kinematic tree is not ``model``'s. The placements compose the
    URDF's fixed joints as Pinocchio's parser does (a fixed joint's child joins its parent's body)."""
    model = pin.Model(model)
    movable = {j.name: j for j in robot.joints if j.type != "fixed"}
    if set(movable) != {model.names[i] for i in range(1, model.njoints)}:
        return None
    into = {j.child: j for j in robot.joints}

    def on_body(link: str) -> tuple[str, pin.SE3]:
        """(the movable joint whose body carries ``link``, or "universe"; link frame in that joint's frame)."""
        placement = pin.SE3.Identity()
        while link in into:
            joint = into[link]
            if joint.type != "fixed":
                return joint.name, placement
            placement = pin.SE3(joint.origin) * placement
            link = joint.parent
        return "universe", placement

    for name, joint in movable.items():
        parent, placement = on_body(joint.parent)
        index = model.getJointId(name)
        if model.names[model.parents[index]] != parent:
            return None
        model.jointPlacements[index] = placement * pin.SE3(joint.origin)
        model.inertias[index] = pin.Inertia.Zero()
    for link in robot.links:
        body, placement = on_body(link.name)
        if link.inertial is not None and body != "universe":
            origin = pin.SE3(link.inertial.origin)
            inertia = pin.Inertia(link.inertial.mass, np.zeros(3), np.asarray(link.inertial.inertia))
            index = model.getJointId(body)
            model.inertias[index] = model.inertias[index] + (placement * origin).act(inertia)
    for frame in model.frames if frames else ():
        if frame.type == pin.FrameType.BODY:
            frame.placement = on_body(frame.name)[1]
        elif frame.type == pin.FrameType.FIXED_JOINT and frame.name in into:
            frame.placement = on_body(into[frame.name].child)[1]
    return model
