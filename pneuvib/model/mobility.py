"""The one place that tells a planar machine from a spatial one: its model, its chart and its legs' closed-form kinematics.

A planar machine's platform moves in three coordinates (x, z, tilt) on revolute–prismatic–revolute
legs (:class:`~pneuvib.model.machine_model.MachineModel`, :class:`~pneuvib.model.pose_chart.PoseChart`);
a spatial machine's in six (x, y, z and a rotation vector) on universal–prismatic–spherical legs
(:class:`~pneuvib.model.spatial_machine_model.SpatialMachineModel`,
:class:`~pneuvib.model.spatial_pose_chart.SpatialPoseChart`). Everything above the chart takes the
number of coordinates from it.
"""

from __future__ import annotations


def machine_model_of(machine):
    """The closed-chain Pinocchio model of any machine."""
    from pneuvib.machine.spatial_machine import SpatialMachine

    if isinstance(machine, SpatialMachine):
        from pneuvib.model.spatial_machine_model import SpatialMachineModel

        return SpatialMachineModel(machine)
    from pneuvib.model.machine_model import MachineModel

    return MachineModel(machine)


def inverse_kinematics_of(machine):
    """The closed-form inverse kinematics of any machine's legs: its strokes, inclinations,
    leg-rate condition number and the platform's lowest point at poses
    (:class:`~pneuvib.kinematics.inverse_kinematics.InverseKinematics`,
    :class:`~pneuvib.kinematics.spatial_inverse_kinematics.SpatialInverseKinematics`)."""
    from pneuvib.machine.spatial_machine import SpatialMachine

    if isinstance(machine, SpatialMachine):
        from pneuvib.kinematics.spatial_inverse_kinematics import SpatialInverseKinematics

        return SpatialInverseKinematics(machine)
    from pneuvib.kinematics.inverse_kinematics import InverseKinematics

    return InverseKinematics(machine)


def chart_of(machine_model):
    """The closed-form chart y → q of a machine's model (see the module's notes)."""
    return chart_class(machine_model)(machine_model)


def chart_class(machine_model):
    """The class of :func:`chart_of`'s chart, whose attributes name the coordinates without building it."""
    from pneuvib.model.spatial_machine_model import SpatialMachineModel

    if isinstance(machine_model, SpatialMachineModel):
        from pneuvib.model.spatial_pose_chart import SpatialPoseChart

        return SpatialPoseChart
    from pneuvib.model.pose_chart import PoseChart

    return PoseChart
