"""A Pinocchio model of a closed-chain mechanism, built from a URDF with loop closures.

Nothing here knows about vibratory machines: any URDF whose loops are closed
with ``<drake:ball_constraint>`` elements (see
:mod:`pneuvib.urdf.ball_constraint`) loads into a tree model, its geometry and
one ``RigidConstraintModel`` (3-D point contact) per closure.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Union

import pinocchio as pin
from lxml import etree

from pneuvib.exceptions import ClosureError
from pneuvib.urdf.ball_constraint import BallConstraint, find_ball_constraints


@dataclass(frozen=True)
class ClosedChainModel:
    """A kinematic tree plus the loop closures that make it a closed chain.

    Attributes:
        model: Pinocchio model of the spanning tree.
        visual_model: Visual geometry.
        collision_model: Collision geometry.
        closures: The loop closures as written in the URDF.
        constraint_models: One ``RigidConstraintModel`` (CONTACT_3D, LOCAL)
            per closure, in the same order.
    """

    model: pin.Model
    visual_model: pin.GeometryModel
    collision_model: pin.GeometryModel
    closures: tuple[BallConstraint, ...]
    constraint_models: tuple[pin.RigidConstraintModel, ...]

    @classmethod
    def from_urdf(cls, urdf: Union[str, Path], package_dirs=None) -> "ClosedChainModel":
        """Load a URDF file, or URDF text, with its ball-constraint loop closures.

        Args:
            urdf: Path of a URDF file, or the URDF text itself.
            package_dirs: Where to look for meshes, as for Pinocchio.

        Raises:
            ClosureError: A closure names a link the model does not have, or
                is malformed.
        """
        text = Path(urdf).read_text(encoding="utf-8") if _is_path(urdf) else str(urdf)
        model = pin.buildModelFromXML(text)
        geometries = [
            pin.buildGeomFromUrdfString(model, text, kind, package_dirs=package_dirs)
            for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION)
        ]
        root = etree.fromstring(text.encode("utf-8"))
        closures = tuple(find_ball_constraints(root))
        constraints = tuple(_constraint_model(model, closure) for closure in closures)
        return cls(model, geometries[0], geometries[1], closures, constraints)

    @property
    def constraint_dimension(self) -> int:
        """Number of closure equations: 3 per ball constraint."""
        return sum(cm.residualSize() for cm in self.constraint_models)


def _is_path(urdf: Union[str, Path]) -> bool:
    return isinstance(urdf, Path) or (isinstance(urdf, str) and "<" not in urdf)


def _constraint_model(model: pin.Model, closure: BallConstraint) -> pin.RigidConstraintModel:
    placements = [
        _point_on_joint(model, closure, body, point)
        for body, point in ((closure.body_a, closure.point_in_a), (closure.body_b, closure.point_in_b))
    ]
    (joint_a, placement_a), (joint_b, placement_b) = placements
    constraint = pin.RigidConstraintModel(
        pin.ContactType.CONTACT_3D,
        model,
        joint_a,
        placement_a,
        joint_b,
        placement_b,
        pin.ReferenceFrame.LOCAL,
    )
    constraint.name = closure.name
    return constraint


def _point_on_joint(model: pin.Model, closure: BallConstraint, link: str, point) -> tuple[int, pin.SE3]:
    """(parent joint, placement in that joint's frame) of a point given in a link's frame."""
    if not model.existBodyName(link):
        links = sorted(f.name for f in model.frames if f.type == pin.FrameType.BODY)
        raise ClosureError(closure.name, f"no link '{link}' in the model; links are: {', '.join(links)}")
    frame = model.frames[model.getBodyId(link)]
    return frame.parentJoint, frame.placement * pin.SE3(pin.SE3.Identity().rotation, point)
