"""Kinematics: prescribed platform motions, inverse and forward kinematics, workspace."""

from pneuvib.kinematics.closure_kinematics import joint_motion, platform_joint_rates
from pneuvib.kinematics.forward_kinematics import forward_kinematics
from pneuvib.kinematics.inverse_kinematics import InverseKinematics, KinematicsResult, LegMotion
from pneuvib.kinematics.platform_motion import PlatformMotion
from pneuvib.kinematics.workspace import WorkspaceMap, workspace_map


def inverse_kinematics_of(machine):
    """The closed-form inverse kinematics of any machine's legs: its strokes, inclinations,
    leg-rate condition number and the platform's lowest point at poses
    (:class:`~pneuvib.kinematics.inverse_kinematics.InverseKinematics`,
    :class:`~pneuvib.kinematics.spatial_inverse_kinematics.SpatialInverseKinematics`), by the
    machine's model as :mod:`pneuvib.model.mobility` tells it."""
    from pneuvib.model.mobility import is_spatial

    if is_spatial(machine):
        from pneuvib.kinematics.spatial_inverse_kinematics import SpatialInverseKinematics

        return SpatialInverseKinematics(machine)
    return InverseKinematics(machine)


__all__ = [
    "InverseKinematics",
    "KinematicsResult",
    "LegMotion",
    "PlatformMotion",
    "WorkspaceMap",
    "forward_kinematics",
    "inverse_kinematics_of",
    "joint_motion",
    "platform_joint_rates",
    "workspace_map",
]
