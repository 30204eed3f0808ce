"""Statics: the supports' charge pressures that hold the platform at a chosen working pose."""

from pneuvib.statics.pose_charge import PoseCharge, charge_for_operating_tilt, charge_for_pose

__all__ = ["PoseCharge", "charge_for_operating_tilt", "charge_for_pose"]
