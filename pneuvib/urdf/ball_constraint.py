"""Loop closures in URDF, written as Drake's ``<drake:ball_constraint>`` extension.

URDF describes trees only. Drake's extension closes a loop by pinning point P
of body A to point Q of body B::

    <robot name="..." xmlns:drake="http://drake.mit.edu">
      <drake:ball_constraint>
        <drake:ball_constraint_body_A name="leg1_piston"/>
        <drake:ball_constraint_body_B name="platform"/>
        <drake:ball_constraint_p_AP value="0 0 0.362"/>
        <drake:ball_constraint_p_BQ value="-0.12 0.15 0"/>
      </drake:ball_constraint>
    </robot>

``p_AP`` is in body A's link frame and ``p_BQ`` in body B's [m]. Pinocchio's
URDF parser ignores these elements; :class:`pneuvib.model.ClosedChainModel` reads them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from lxml import etree

from pneuvib.exceptions import InputError

DRAKE_NAMESPACE = "http://drake.mit.edu"
_TAG = f"{{{DRAKE_NAMESPACE}}}ball_constraint"


@dataclass(frozen=True)
class BallConstraint:
    """A point-on-point loop closure between two links.

    Attributes:
        body_a: Name of link A.
        point_in_a: P in link A's frame [m], shape (3,).
        body_b: Name of link B.
        point_in_b: Q in link B's frame [m], shape (3,).
    """

    body_a: str
    point_in_a: np.ndarray
    body_b: str
    point_in_b: np.ndarray

    @property
    def name(self) -> str:
        """A readable name, ``"<body_a>-<body_b>"``."""
        return f"{self.body_a}-{self.body_b}"

    def to_element(self) -> etree._Element:
        """This closure as a ``<drake:ball_constraint>`` element."""
        element = etree.Element(_TAG, nsmap={"drake": DRAKE_NAMESPACE})
        for suffix, attribute, value in (
            ("body_A", "name", self.body_a),
            ("body_B", "name", self.body_b),
            ("p_AP", "value", _format_vector(self.point_in_a)),
            ("p_BQ", "value", _format_vector(self.point_in_b)),
        ):
            child = etree.SubElement(element, f"{_TAG}_{suffix}")
            child.set(attribute, value)
        return element

    @classmethod
    def from_element(cls, element: etree._Element, index: int) -> "BallConstraint":
        """Parse one ``<drake:ball_constraint>`` element.

        Raises:
            InputError: A child element or attribute is missing or malformed.
        """
        label = f"#{index}"

        def attribute(suffix: str, name: str) -> str:
            child = element.find(f"{_TAG}_{suffix}")
            if child is None or child.get(name) is None:
                raise InputError.closure(label, f"missing <drake:ball_constraint_{suffix} {name}=...>")
            return child.get(name)

        def vector(suffix: str) -> np.ndarray:
            text = attribute(suffix, "value")
            try:
                values = np.array([float(v) for v in text.split()])
            except ValueError:
                values = np.array([])
            if values.shape != (3,):
                raise InputError.closure(label, f"ball_constraint_{suffix} value '{text}' is not three numbers")
            return values

        return cls(
            body_a=attribute("body_A", "name"),
            point_in_a=vector("p_AP"),
            body_b=attribute("body_B", "name"),
            point_in_b=vector("p_BQ"),
        )


def find_ball_constraints(robot: etree._Element) -> list[BallConstraint]:
    """All ball constraints under a ``<robot>`` element, in document order."""
    return [BallConstraint.from_element(e, i) for i, e in enumerate(robot.iter(_TAG))]


def _format_vector(vector: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in vector)
