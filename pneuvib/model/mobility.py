"""The one place that tells a planar machine from a spatial one: its model and its chart (and, above
them, :func:`pneuvib.kinematics.inverse_kinematics_of`, its legs' closed-form kinematics).

A planar machine's platform moves in three coordinates (x, z, tilt) on revolute–prismatic–revolute
legs (:class:`~pneuvib.model.machine_model.MachineModel`, :class:`~pneuvib.model.pose_chart.PoseChart`);
a spatial machine's in six (x, y, z and a rotation vector) on universal–prismatic–spherical legs
(:class:`~pneuvib.model.spatial_machine_model.SpatialMachineModel`,
:class:`~pneuvib.model.spatial_pose_chart.SpatialPoseChart`). Everything above the chart takes the
number of coordinates from it.
"""

from __future__ import annotations


def is_spatial(machine) -> bool:
    """Whether ``machine`` is a spatial one (six coordinates), for the layers that pick a
    mobility's own closed-form pieces without building its model."""
    from pneuvib.machine.spatial_machine import SpatialMachine

    return isinstance(machine, SpatialMachine)


def machine_model_of(machine):
    """The closed-chain Pinocchio model of any machine."""
    if is_spatial(machine):
        from pneuvib.model.spatial_machine_model import SpatialMachineModel

        return SpatialMachineModel(machine)
    from pneuvib.model.machine_model import MachineModel

    return MachineModel(machine)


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


def layout_of(machine):
    """The bodies of any machine placed at its reference pose (:class:`~pneuvib.machine.layout.MachineLayout`,
    :class:`~pneuvib.machine.spatial_layout.SpatialLayout`): each has ``platform_origin_in_world``
    and legs with ``base_pivot_in_world``, ``platform_pivot_in_platform`` and ``reference_length``."""
    if is_spatial(machine):
        from pneuvib.machine.spatial_layout import SpatialLayout

        return SpatialLayout.from_machine(machine)
    from pneuvib.machine.layout import MachineLayout

    return MachineLayout.from_machine(machine)
