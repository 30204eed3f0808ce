"""Statics: the supports' charge pressures that hold the platform at a chosen working pose."""

from pneuvib.statics.pose_charge import PoseBalance, PoseCharge, charge_for_operating_tilt, charge_for_pose, pose_keys

__all__ = ["PoseBalance", "PoseCharge", "charge_for_operating_tilt", "charge_for_pose", "pose_keys"]
