"""Rigid-body layout of a machine: where each body sits and what it weighs.

The URDF and MJCF writers both describe the same bodies; this module computes
them once from a :class:`~pneuvib.machine.Machine`.

Coordinates: world z-up, mechanism in the x–z plane. A leg's frame has its
origin at the base pivot and its z axis along the leg, from the base pivot to
the platform pivot, at the reference pose; it turns about y.

Assumptions where the paper gives no figures (stated here once):

* The barrel reaches from the base pivot to ``BARREL_FRACTION`` of the
  reference leg length; it is a thin-walled tube of the bore's radius with its
  mass at mid-length.
* The piston and rod reach from ``ROD_START_FRACTION`` of the reference length
  to the platform pivot; they are a solid rod of half the bore's radius with
  their mass at mid-length.
* The platform is a uniform plate whose centre of mass is at the centre of
  its pivot line.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pneuvib.machine.parameters import Leg, Machine, Plate

BARREL_FRACTION = 0.55
ROD_START_FRACTION = 0.45
ROD_RADIUS_FRACTION = 0.25  # rod radius / bore


PLANE = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0], [0, 0, 0, 0, -1.0, 0]])  # a world pose's (x, z, tilt γ about −y)


def world_poses(world_map: tuple, poses):
    """The six (x, y, z, rotation vector) of poses in a chart's n coordinates by a layout's affine
    ``world_map`` (offset (6,), matrix (6, n)): the platform CM's world position [m] and its
    attitude's rotation vector [rad]. Poses (k, n) give (k, 6); CasADi columns (n, k) give (6, k)."""
    offset, matrix = world_map
    if isinstance(poses, np.ndarray) or not hasattr(poses, "numel"):
        return offset + np.atleast_2d(np.asarray(poses, dtype=float)) @ matrix.T
    return offset[:, None] + matrix @ poses  # CasADi: one column a pose


def in_plane(world_map: tuple) -> bool:
    """Whether a world map keeps the platform in the world x–z plane: no y, no turn but about y."""
    offset, matrix = world_map
    return not (np.any(matrix[[1, 3, 5]]) or np.any(offset[[1, 3, 5]]))


@dataclass(frozen=True)
class RigidBody:
    """Mass properties of one body, in its own frame.

    Attributes:
        mass: [kg].
        com: Centre of mass in the body frame [m], shape (3,).
        inertia: Inertia about the centre of mass, body axes [kg m²], shape (3, 3).
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def box_inertia(mass: float, size: np.ndarray) -> np.ndarray:
    """Inertia of a uniform box about its centre [kg m²]; ``size`` is (x, y, z) [m]."""
    x, y, z = np.asarray(size, dtype=float) ** 2
    return mass / 12.0 * np.diag([y + z, x + z, x + y])


def tube_inertia(mass: float, radius: float, length: float) -> np.ndarray:
    """Inertia of a thin-walled tube along z about its centre [kg m²]."""
    transverse = mass * (radius**2 / 2.0 + length**2 / 12.0)
    return np.diag([transverse, transverse, mass * radius**2])


def rod_inertia(mass: float, radius: float, length: float) -> np.ndarray:
    """Inertia of a solid rod along z about its centre [kg m²]."""
    transverse = mass * (3.0 * radius**2 + length**2) / 12.0
    return np.diag([transverse, transverse, mass * radius**2 / 2.0])


def platform_arm(pivot_x, pivot_z, cos_tilt, sin_tilt):
    """R(γ) p: a platform pivot p = (p_x, p_z) (platform frame) turned by the tilt, in world axes [m].

    Arithmetic only, so that floats, numpy arrays (broadcast) and CasADi symbols all pass.
    """
    return cos_tilt * pivot_x - sin_tilt * pivot_z, sin_tilt * pivot_x + cos_tilt * pivot_z


def vector_loop(base_x, base_z, pivot_x, pivot_z, x, z, cos_tilt, sin_tilt):
    """The leg's vector loop d = r + R(γ) p − B: from the base pivot B to the platform pivot, world
    x–z axes [m], with the platform CM at r = (x, z) tilted by γ. The one place it is written: the
    layout's closed-form joints, the pose chart and the inverse kinematics all call it."""
    arm_x, arm_z = platform_arm(pivot_x, pivot_z, cos_tilt, sin_tilt)
    return x + arm_x - base_x, z + arm_z - base_z


@dataclass(frozen=True, kw_only=True)
class LegFrame:
    """What every placed leg has, planar or spatial (each subclass adds its description ``leg``
    and how its frame is turned).

    Attributes:
        base_pivot_in_world: Base pivot [m], shape (3,).
        platform_pivot_in_platform: Platform pivot in the platform frame [m], shape (3,).
        reference_length: Pivot-to-pivot length at the reference pose, along the leg frame's z [m].
        barrel_length: Visual length of the barrel from the base pivot [m].
        rod_start: Where the rod starts, from the base pivot at zero stroke [m].
        rod_radius: Visual rod radius [m].
        cylinder: Barrel mass properties, in the leg frame.
        piston: Piston and rod mass properties, in the leg frame at zero stroke.
    """

    base_pivot_in_world: np.ndarray
    platform_pivot_in_platform: np.ndarray
    reference_length: float
    barrel_length: float
    rod_start: float
    rod_radius: float
    cylinder: RigidBody
    piston: RigidBody

    @property
    def name(self) -> str:
        """The leg's name."""
        return self.leg.name

    @property
    def tip_in_piston(self) -> np.ndarray:
        """The leg's platform-side pivot in the piston frame [m], shape (3,)."""
        return np.array([0.0, 0.0, self.reference_length])


@dataclass(frozen=True, kw_only=True)
class LegLayout(LegFrame):
    """One leg placed in the world (the rest of its attributes: :class:`LegFrame`).

    Attributes:
        leg: The leg's description.
        pitch: Rotation about +y that turns the world z axis onto the leg
            direction at the reference pose [rad].
    """

    leg: Leg
    pitch: float

    def vector(self, x, z, cos_tilt, sin_tilt):
        """:func:`vector_loop` of this leg: (d_x, d_z) from its base pivot to its platform pivot [m]."""
        (bx, bz), (px, pz) = self.base_pivot_in_world[[0, 2]], self.platform_pivot_in_platform[[0, 2]]
        return vector_loop(bx, bz, px, pz, x, z, cos_tilt, sin_tilt)

    def joint_positions(self, x: float, z: float, tilt: float) -> tuple[float, float]:
        """(base revolute angle [rad], stroke [m]) that reach the platform pivot at pose (x, z, γ).

        The vector loop in closed form: the leg's inclination from +x is
        π/2 − pitch − angle, and its stroke the pivot distance minus the
        reference length.
        """
        dx, dz = self.vector(x, z, math.cos(tilt), math.sin(tilt))
        angle = math.remainder(math.pi / 2.0 - self.pitch - math.atan2(dz, dx), 2.0 * math.pi)
        return angle, math.hypot(dx, dz) - self.reference_length


@dataclass(frozen=True)
class MachineLayout:
    """All bodies of a machine, placed at the reference pose.

    Attributes:
        machine: The description it was built from.
        platform_origin_in_world: Platform frame origin (its CM) at the
            reference pose [m], shape (3,).
        platform: Platform mass properties, in the platform frame.
        legs: One layout per leg, in machine order.
    """

    machine: Machine
    platform_origin_in_world: np.ndarray
    platform: RigidBody
    legs: tuple[LegLayout, ...]

    world_map = (np.zeros(6), PLANE.T)  # a pose (x, z, γ) in the world: (x, 0, z, 0, −γ, 0), the tilt γ lifting +x a turn about −y

    def world_poses(self, poses: np.ndarray) -> np.ndarray:
        """The six (x, y, z, rotation vector) of planar poses (x, z, γ) (k, 3), shape (k, 6) (:func:`world_poses`)."""
        return world_poses(self.world_map, poses)

    @classmethod
    def from_machine(cls, machine: Machine) -> "MachineLayout":
        """Place every body of ``machine``."""
        return cls(
            machine=machine,
            platform_origin_in_world=np.array([0.0, 0.0, machine.geometry.pivot_height]),
            platform=loaded_platform(machine),
            legs=tuple(_leg_layout(machine, leg) for leg in machine.legs),
        )


def loaded_platform(machine: Machine) -> RigidBody:
    """The platform's mass properties in its frame, with the ``load`` it carries (if any): the
    plate a uniform box about the origin, the load at (x, 0, z) with its inertia about y and, as a
    sheet in the deck's plane, m w²/12 about x (w the deck's width) and the sum of the two about z."""
    platform = machine.platform
    plate = RigidBody(mass=platform.mass, com=np.zeros(3), inertia=box_inertia(platform.mass, plate_size(platform)))
    if machine.load is None:
        return plate
    load = machine.load
    across = load.mass * machine.deck_width**2 / 12.0
    carried = RigidBody(mass=load.mass, com=np.array([load.x, 0.0, load.z]), inertia=np.diag([across, load.inertia, across + load.inertia]))
    mass = plate.mass + carried.mass
    com = (plate.mass * plate.com + carried.mass * carried.com) / mass
    inertia = np.zeros((3, 3))
    for body in (plate, carried):
        r = body.com - com
        inertia += body.inertia + body.mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))  # the parallel axes
    return RigidBody(mass=mass, com=com, inertia=inertia)


def plate_size(plate: Plate) -> np.ndarray:
    """(length, width, thickness) of a plate [m]."""
    return np.array([plate.length, plate.width, plate.thickness])


def _leg_layout(machine: Machine, leg: Leg) -> LegLayout:
    dx = leg.platform_x - leg.base_x
    dz = machine.geometry.pivot_height
    length = math.hypot(dx, dz)
    bodies = leg_bodies(length, leg.bore, machine.leg_masses)
    return LegLayout(
        leg=leg,
        base_pivot_in_world=np.array([leg.base_x, leg.depth_y, 0.0]),
        platform_pivot_in_platform=np.array([leg.platform_x, leg.depth_y, 0.0]),
        reference_length=length,
        pitch=math.atan2(dx, dz),
        **bodies,
    )


def leg_bodies(length: float, bore: float, masses) -> dict:
    """A leg's barrel and piston along its axis (z from the base pivot) at its reference length:
    ``barrel_length``, ``rod_start``, ``rod_radius`` [m] and the ``cylinder`` and ``piston``
    bodies (see the module's assumptions); planar and spatial legs alike."""
    radius = bore / 2.0
    barrel = BARREL_FRACTION * length
    rod_start = ROD_START_FRACTION * length
    rod = length - rod_start
    return {
        "barrel_length": barrel,
        "rod_start": rod_start,
        "rod_radius": ROD_RADIUS_FRACTION * bore,
        "cylinder": RigidBody(
            mass=masses.cylinder, com=np.array([0.0, 0.0, barrel / 2.0]), inertia=tube_inertia(masses.cylinder, radius, barrel)
        ),
        "piston": RigidBody(
            mass=masses.piston,
            com=np.array([0.0, 0.0, rod_start + rod / 2.0]),
            inertia=rod_inertia(masses.piston, ROD_RADIUS_FRACTION * bore, rod),
        ),
    }
