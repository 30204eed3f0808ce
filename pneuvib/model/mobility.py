"""The one place that tells a planar machine from a spatial one: its model and its chart (and, above
them, :func:`pneuvib.kinematics.inverse_kinematics_of`, its legs' closed-form kinematics).

A planar machine's platform moves in three coordinates (x, z, tilt) on revolute–prismatic–revolute
legs (:class:`~pneuvib.model.machine_model.MachineModel`, :class:`~pneuvib.model.pose_chart.PoseChart`);
a spatial machine's in six (x, y, z and a rotation vector) on universal–prismatic–spherical legs
(:class:`~pneuvib.model.spatial_machine_model.SpatialMachineModel`,
:class:`~pneuvib.model.spatial_pose_chart.SpatialPoseChart`), or in those of them it does not hold.
Everything above the chart takes the number of coordinates from it, and reads poses in the world
(x, y, z, rotation vector) through the layout's one affine map (:func:`world_poses`); a deck whose
platform stays in the x–z plane (:func:`moves_in_plane`) is read by the deck's plane models.
"""

from __future__ import annotations

import numpy as np


def is_spatial(machine) -> bool:
    """Whether ``machine`` is a spatial one (up to six coordinates), for the layers that pick a
    mobility's own closed-form pieces without building its model."""
    from pneuvib.machine.spatial_machine import SpatialMachine

    return isinstance(machine, SpatialMachine)


def moves_in_plane(machine) -> bool:
    """Whether ``machine``'s platform moves in the world x–z plane only: a planar machine, or a
    spatial one that holds y, rx and rz (:func:`~pneuvib.machine.layout.in_plane` of its layout's
    world map). Its deck then moves in that plane, and the deck's plane models apply
    (:mod:`pneuvib.deck.deck_motion`)."""
    from pneuvib.machine.layout import in_plane

    return in_plane(layout_of(machine).world_map)


def machine_model_of(machine):
    """The closed-chain Pinocchio model of any machine."""
    if is_spatial(machine):
        from pneuvib.model.spatial_machine_model import SpatialMachineModel

        return SpatialMachineModel(machine)
    from pneuvib.model.machine_model import MachineModel

    return MachineModel(machine)


def chart_of(machine_model):
    """The closed-form chart y → q of a machine's model (see the module's notes)."""
    from pneuvib.model.spatial_machine_model import SpatialMachineModel

    if isinstance(machine_model, SpatialMachineModel):
        from pneuvib.model.spatial_pose_chart import SpatialPoseChart

        return SpatialPoseChart(machine_model)
    from pneuvib.model.pose_chart import PoseChart

    return PoseChart(machine_model)


def layout_of(machine):
    """The bodies of any machine placed at its reference pose (:class:`~pneuvib.machine.layout.MachineLayout`,
    :class:`~pneuvib.machine.spatial_layout.SpatialLayout`): each has ``platform_origin_in_world``
    and legs with ``base_pivot_in_world``, ``platform_pivot_in_platform`` and ``reference_length``."""
    if is_spatial(machine):
        from pneuvib.machine.spatial_layout import SpatialLayout

        return SpatialLayout.from_machine(machine)
    from pneuvib.machine.layout import MachineLayout

    return MachineLayout.from_machine(machine)


def world_poses(machine, poses: np.ndarray) -> np.ndarray:
    """The six (x, y, z, rotation vector) of any machine's poses in its chart's coordinates (k, n):
    the platform CM's world position [m] and its attitude's rotation vector [rad], shape (k, 6)
    (its layout's ``world_map``: :func:`pneuvib.machine.layout.world_poses`)."""
    return layout_of(machine).world_poses(poses)


def platform_frames(machine, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(the platform origin's world position (k, 3) [m], its attitude (k, 3, 3)) at any machine's
    poses in its chart's coordinates (k, n) (:func:`world_poses`)."""
    from pneuvib.machine.spatial_layout import attitudes

    world = world_poses(machine, poses)
    return world[:, :3].copy(), attitudes(world)


def plane_period(machine, period):
    """A steady period (:class:`~pneuvib.ellipse.platform_period.PlatformPeriod`) in the chart's
    coordinates as a planar machine's poses (x, z, tilt), what the deck's plane models take: the
    period itself on a planar machine.

    Raises:
        InputError: The machine's platform moves out of the x–z plane (:func:`moves_in_plane`):
            the surface model reads its deck.
    """
    from pneuvib.ellipse.platform_period import PlatformPeriod
    from pneuvib.exceptions import InputError
    from pneuvib.machine.layout import PLANE

    if not moves_in_plane(machine):
        raise InputError(
            "machine",
            "a platform that moves out of the x-z plane",
            "a machine whose platform moves in the x-z plane only, for the deck's plane models (the surface model reads another's deck)",
        )
    if not is_spatial(machine):
        return period
    return PlatformPeriod(period.times, world_poses(machine, period.poses) @ PLANE.T, period.angular_frequency)
