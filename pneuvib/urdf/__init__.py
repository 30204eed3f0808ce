"""URDF of a machine with its loop closures (Drake's ``drake:ball_constraint``)."""

from pneuvib.urdf.ball_constraint import BallConstraint, find_ball_constraints
from pneuvib.urdf.machine_urdf import (
    PLATFORM_JOINT,
    PLATFORM_LINK,
    leg_joint_names,
    leg_link_names,
    loop_closures,
    machine_urdf,
    urdf_string,
    write_urdf,
)

__all__ = [
    "BallConstraint",
    "PLATFORM_JOINT",
    "PLATFORM_LINK",
    "find_ball_constraints",
    "leg_joint_names",
    "leg_link_names",
    "loop_closures",
    "machine_urdf",
    "urdf_string",
    "write_urdf",
]
