"""A Pinocchio model of a closed-chain mechanism, built from a URDF with loop closures.

Nothing here knows about vibratory machines: any URDF whose loops are closed
with ``<drake:ball_constraint>`` elements (see
:mod:`pneuvib.urdf.ball_constraint`) loads into a tree model, its geometry and
one ``RigidConstraintModel`` (3-D point contact) per closure.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Callable, Optional, Union

import pinocchio as pin
from lxml import etree

from pneuvib.exceptions import InputError
from pneuvib.urdf.ball_constraint import BallConstraint, find_ball_constraints


@dataclass(frozen=True)
class ClosedChainModel:
    """A kinematic tree plus the loop closures that make it a closed chain.

    Attributes:
        model: Pinocchio model of the spanning tree.
        closures: The loop closures as written in the URDF.
        constraint_models: One ``RigidConstraintModel`` (CONTACT_3D, LOCAL)
            per closure, in the same order.
        urdf_text: The URDF it was built from, or a function that writes it (its geometry is read
            from it when first asked for).
        package_dirs: Where its meshes are looked for, as for Pinocchio.
    """

    model: pin.Model
    closures: tuple[BallConstraint, ...]
    constraint_models: tuple[pin.RigidConstraintModel, ...]
    urdf_text: Union[str, Callable[[], str]] = field(repr=False)
    package_dirs: Optional[object] = None

    @cached_property
    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry (built on first use: the dynamics never need it)."""
        return pin.buildGeomFromUrdfString(self.model, self._text, pin.GeometryType.VISUAL, package_dirs=self.package_dirs)

    @cached_property
    def collision_model(self) -> pin.GeometryModel:
        """Collision geometry (built on first use)."""
        return pin.buildGeomFromUrdfString(self.model, self._text, pin.GeometryType.COLLISION, package_dirs=self.package_dirs)

    @property
    def _text(self) -> str:
        return self.urdf_text() if callable(self.urdf_text) else self.urdf_text

    def with_closures(self, model: pin.Model, closures: tuple[BallConstraint, ...], urdf_text) -> "ClosedChainModel":
        """Another model of the same tree (e.g. with its placements and inertias updated), closed by
        ``closures``."""
        return ClosedChainModel(model, tuple(closures), tuple(_constraint_model(model, c) for c in closures), urdf_text, self.package_dirs)

    @classmethod
    def from_urdf(cls, urdf: Union[str, Path], package_dirs=None) -> "ClosedChainModel":
        """Load a URDF file, or URDF text, with its ball-constraint loop closures.

        Args:
            urdf: Path of a URDF file, or the URDF text itself.
            package_dirs: Where to look for meshes, as for Pinocchio.

        Raises:
            InputError: A closure names a link the model does not have, or
                is malformed.
        """
        text = Path(urdf).read_text(encoding="utf-8") if _is_path(urdf) else str(urdf)
        model = pin.buildModelFromXML(text)
        root = etree.fromstring(text.encode("utf-8"))
        closures = tuple(find_ball_constraints(root))
        constraints = tuple(_constraint_model(model, closure) for closure in closures)
        return cls(model, closures, constraints, text, package_dirs)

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
        raise InputError.closure(closure.name, f"no link '{link}' in the model; links are: {', '.join(links)}")
    frame = model.frames[model.getBodyId(link)]
    return frame.parentJoint, frame.placement * pin.SE3(pin.SE3.Identity().rotation, point)
