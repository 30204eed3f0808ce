"""Kinematics: prescribed platform motions, inverse and forward kinematics, workspace."""

from pneuvib.kinematics.closure_kinematics import joint_motion, platform_joint_rates
from pneuvib.kinematics.forward_kinematics import forward_kinematics
from pneuvib.kinematics.inverse_kinematics import InverseKinematics, KinematicsResult, LegMotion
from pneuvib.kinematics.platform_motion import PlatformMotion
from pneuvib.kinematics.workspace import WorkspaceMap, workspace_map

__all__ = [
    "InverseKinematics",
    "KinematicsResult",
    "LegMotion",
    "PlatformMotion",
    "WorkspaceMap",
    "forward_kinematics",
    "joint_motion",
    "platform_joint_rates",
    "workspace_map",
]
