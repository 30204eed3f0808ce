"""The URDF of a machine, built on yourdfpy's object model, with its loop closures.

The tree (world z-up, motion in the x–z plane):

* ``world`` → ``world_to_base`` (fixed) → ``base``: the base plate, fixed to
  the world (Drake takes a link named ``world`` as its world, and leaves an
  unattached root free; Pinocchio accepts it), its top face at z = 0 where
  the base pivots lie.
* ``platform_joint`` (planar) → ``platform_carriage`` → ``platform_alignment``
  (fixed) → ``platform``. URDF's planar joint moves in the plane normal to
  its axis; Pinocchio's parser ignores ``<axis>`` and moves in the joint
  frame's xy-plane. Turning the joint origin by rpy = (π/2, 0, 0) and using
  axis 0 0 1 makes both mean the world x–z plane; the fixed joint turns the
  platform frame back to world axes. The planar coordinates are then
  (x [m], z − H0 [m], γ [rad]) with γ counter-clockwise as seen with x to
  the right and z up (a rotation about −y).
* For each leg: ``<leg>_base_pivot`` (revolute about y) → ``<leg>_cylinder`` →
  ``<leg>_slide`` (prismatic along the leg) → ``<leg>_piston``. The slide's
  position is the stroke: leg length minus reference length [m].
* One ``<drake:ball_constraint>`` per leg pins the piston tip to its pivot on
  the platform.

A spatial machine (:class:`~pneuvib.machine.spatial_machine.SpatialMachine`)
has the same base, a ``floating`` ``platform_joint`` (Pinocchio's free flyer;
Drake warns and leaves the body free) from the base to the platform at
(0, 0, H0) (or, where the machine holds some of the platform's coordinates, one
``platform_<coordinate>`` joint per free one: prismatic along the world's x, y or z, then the one
revolute), and for each leg a universal joint at its base pivot,
``<leg>_base_x`` and ``<leg>_base_y`` (revolutes about the leg frame's x and y,
with the ``<leg>_cross`` link between them), then ``<leg>_slide`` along its z;
the ball constraints close the loops at the platform pivots (18 equations
for six legs).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional, Union

import numpy as np
import yourdfpy
from lxml import etree

from pneuvib.atomic_file import atomic_path
from pneuvib.machine.layout import LegLayout, MachineLayout, RigidBody, plate_size
from pneuvib.machine.parameters import Machine, StrokeLimits
from pneuvib.machine.spatial_layout import SpatialLayout, SpatialLegLayout
from pneuvib.machine.spatial_machine import COORDINATES, SpatialMachine
from pneuvib.urdf.ball_constraint import DRAKE_NAMESPACE, BallConstraint

WORLD_LINK = "world"
BASE_LINK = "base"
PLATFORM_LINK = "platform"
PLATFORM_JOINT = "platform_joint"

# Colours by role, RGBA.
COLOURS = {
    "base": (0.35, 0.35, 0.38, 1.0),
    "platform": (0.15, 0.45, 0.85, 1.0),
    "support": (0.20, 0.70, 0.30, 1.0),
    "actuator": (0.90, 0.45, 0.10, 1.0),
    "rod": (0.80, 0.80, 0.82, 1.0),
}


def leg_link_names(leg_name: str) -> tuple[str, str]:
    """(cylinder link, piston link) of a leg."""
    return f"{leg_name}_cylinder", f"{leg_name}_piston"


def leg_joint_names(leg_name: str) -> tuple[str, str]:
    """(base revolute joint, prismatic slide joint) of a leg."""
    return f"{leg_name}_base_pivot", f"{leg_name}_slide"


def machine_urdf(machine: Machine, layout: Optional[MachineLayout] = None) -> yourdfpy.URDF:
    """The machine's kinematic tree as a yourdfpy URDF (without the loop closures); ``layout``, its
    bodies placed, if already made."""
    layout = MachineLayout.from_machine(machine) if layout is None else layout
    materials, links, joints = _base_elements(machine)
    links += [
        yourdfpy.Link(name="platform_carriage"),
        yourdfpy.Link(
            name=PLATFORM_LINK,
            inertial=_inertial(layout.platform),
            visuals=[_box_visual("platform_plate", plate_size(machine.platform), np.eye(4), "platform")],
        ),
    ]
    joints += [
        yourdfpy.Joint(
            name=PLATFORM_JOINT,
            type="planar",
            parent=BASE_LINK,
            child="platform_carriage",
            origin=_transform(xyz=layout.platform_origin_in_world, rpy=(math.pi / 2.0, 0.0, 0.0)),
            axis=np.array([0.0, 0.0, 1.0]),
        ),
        yourdfpy.Joint(
            name="platform_alignment",
            type="fixed",
            parent="platform_carriage",
            child=PLATFORM_LINK,
            origin=_transform(rpy=(-math.pi / 2.0, 0.0, 0.0)),
        ),
    ]
    return _urdf("pneuvib_planar", materials, links, joints, [_leg_elements(leg, machine.stroke_limits) for leg in layout.legs])


def spatial_machine_urdf(machine: SpatialMachine, layout: Optional[SpatialLayout] = None) -> yourdfpy.URDF:
    """A spatial machine's kinematic tree as a yourdfpy URDF (without the loop closures; ``layout``, if already made)."""
    layout = SpatialLayout.from_machine(machine) if layout is None else layout
    materials, links, joints = _base_elements(machine)
    links.append(
        yourdfpy.Link(
            name=PLATFORM_LINK,
            inertial=_inertial(layout.platform),
            visuals=[_box_visual("platform_plate", plate_size(machine.platform), np.eye(4), "platform")],
        )
    )
    names = platform_joint_names(machine)
    if names == (PLATFORM_JOINT,):
        joints.append(
            yourdfpy.Joint(
                name=PLATFORM_JOINT,
                type="floating",
                parent=BASE_LINK,
                child=PLATFORM_LINK,
                origin=_transform(xyz=layout.platform_origin_in_world),
            )
        )
    else:  # the free coordinates one joint each, translations along the world's axes, then the one turn
        parent, origin = BASE_LINK, _transform(xyz=layout.platform_origin_in_world)
        for index, (name, coordinate) in enumerate(zip(names, machine.free_coordinates)):
            child = PLATFORM_LINK if index == len(names) - 1 else f"{name}_carriage"
            if child != PLATFORM_LINK:
                links.append(yourdfpy.Link(name=child))
            axis = np.eye(3)[coordinate % 3]
            kind = "prismatic" if coordinate < 3 else "revolute"
            limit = yourdfpy.Limit(effort=0.0, velocity=100.0, lower=-1.0, upper=1.0)
            joints.append(yourdfpy.Joint(name=name, type=kind, parent=parent, child=child, origin=origin, axis=axis, limit=limit))
            parent, origin = child, np.eye(4)
    return _urdf("pneuvib_spatial", materials, links, joints, [_spatial_leg_elements(leg, machine.stroke_limits) for leg in layout.legs])


def _urdf(name: str, materials: list, links: list, joints: list, legs: list) -> yourdfpy.URDF:
    """The URDF of the base and platform's ``links`` and ``joints`` and each leg's (links, joints)."""
    for leg_links, leg_joints in legs:
        links += leg_links
        joints += leg_joints
    robot = yourdfpy.Robot(name=name, links=links, joints=joints, materials=materials)
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def _base_elements(machine) -> tuple[list, list, list]:
    """(materials, [world, base] links, [world_to_base] joint): the base plate fixed to the world,
    its top face at z = 0, planar and spatial machines alike."""
    materials = [yourdfpy.Material(name=role, color=yourdfpy.Color(rgba=np.array(rgba))) for role, rgba in COLOURS.items()]
    base_visual = _box_visual("base_plate", plate_size(machine.base), _transform(xyz=(0.0, 0.0, -machine.base.thickness / 2.0)), "base")
    links = [yourdfpy.Link(name=WORLD_LINK), yourdfpy.Link(name=BASE_LINK, visuals=[base_visual])]
    return materials, links, [yourdfpy.Joint(name="world_to_base", type="fixed", parent=WORLD_LINK, child=BASE_LINK, origin=np.eye(4))]


def platform_joint_names(machine: SpatialMachine) -> tuple[str, ...]:
    """The platform's joints of a spatial machine: ``platform_joint`` (floating) when it holds no
    coordinate, else ``platform_<coordinate>`` for each free one (a prismatic joint along the
    world's axis, or the one revolute), from the base to the platform in that order."""
    if not machine.held:
        return (PLATFORM_JOINT,)
    return tuple(f"platform_{COORDINATES[i]}" for i in machine.free_coordinates)


def spatial_joint_names(leg_name: str) -> tuple[str, str, str]:
    """(first universal revolute, second universal revolute, prismatic slide) of a spatial leg."""
    return f"{leg_name}_base_x", f"{leg_name}_base_y", leg_joint_names(leg_name)[1]


def _spatial_leg_elements(leg: SpatialLegLayout, strokes: StrokeLimits) -> tuple[list[yourdfpy.Link], list[yourdfpy.Joint]]:
    """A spatial leg's links and joints: the universal joint and its cross, then the barrel and
    piston as a planar leg's."""
    first, second, _ = spatial_joint_names(leg.name)
    origin = np.eye(4)
    origin[:3, :3], origin[:3, 3] = leg.orientation, leg.base_pivot_in_world
    limit = yourdfpy.Limit(effort=0.0, velocity=100.0, lower=-math.pi, upper=math.pi)
    cross = f"{leg.name}_cross"
    joints = [
        yourdfpy.Joint(
            name=first, type="revolute", parent=BASE_LINK, child=cross, origin=origin, axis=np.array([1.0, 0.0, 0.0]), limit=limit
        ),
        yourdfpy.Joint(
            name=second,
            type="revolute",
            parent=cross,
            child=leg_link_names(leg.name)[0],
            origin=np.eye(4),
            axis=np.array([0.0, 1.0, 0.0]),
            limit=limit,
        ),
        _slide_joint(leg, strokes),
    ]
    return [yourdfpy.Link(name=cross), *_leg_links(leg)], joints


def loop_closures(machine: Machine, layout: Optional[MachineLayout] = None) -> list[BallConstraint]:
    """One ball constraint per leg: piston tip on the platform pivot (``layout``, if already made)."""
    if layout is None:
        layout = SpatialLayout.from_machine(machine) if isinstance(machine, SpatialMachine) else MachineLayout.from_machine(machine)
    return [
        BallConstraint(
            body_a=leg_link_names(leg.name)[1],
            point_in_a=leg.tip_in_piston,
            body_b=PLATFORM_LINK,
            point_in_b=leg.platform_pivot_in_platform,
        )
        for leg in layout.legs
    ]


def urdf_string(machine: Union[Machine, SpatialMachine]) -> str:
    """The complete URDF text of the machine, planar or spatial, loop closures included."""
    spatial = isinstance(machine, SpatialMachine)
    tree = (spatial_machine_urdf(machine) if spatial else machine_urdf(machine)).write_xml()
    old_root = tree.getroot()
    root = etree.Element(old_root.tag, attrib=dict(old_root.attrib), nsmap={"drake": DRAKE_NAMESPACE})
    root.extend(list(old_root))
    root.append(etree.Comment(" Loop closures (Drake's URDF extension): each piston tip on its platform pivot. "))
    for closure in loop_closures(machine):
        root.append(closure.to_element())
    etree.cleanup_namespaces(root)
    header = (
        "<?xml version='1.0' encoding='utf-8'?>\n"
        "<!-- Generated by pneuvib (pneuvib.urdf.machine_urdf) from the machine description;"
        " do not edit: run `pneuvib urdf` instead. World z-up; "
        + ("a spatial mechanism (6 DOF). -->\n" if spatial else "the mechanism moves in the x-z plane. -->\n")
    )
    return header + etree.tostring(root, pretty_print=True, encoding="unicode")


def write_urdf(machine: Machine, path: Union[str, Path]) -> Path:
    """Write the machine's URDF to ``path`` atomically and return the path."""
    path = Path(path)
    with atomic_path(path) as temporary:
        temporary.write_text(urdf_string(machine), encoding="utf-8")
    return path


def _leg_elements(leg: LegLayout, strokes: StrokeLimits) -> tuple[list[yourdfpy.Link], list[yourdfpy.Joint]]:
    cylinder_link = leg_link_names(leg.name)[0]
    pivot_joint = leg_joint_names(leg.name)[0]
    pivot = yourdfpy.Joint(
        name=pivot_joint,
        type="revolute",
        parent=BASE_LINK,
        child=cylinder_link,
        origin=_transform(xyz=leg.base_pivot_in_world, rpy=(0.0, leg.pitch, 0.0)),
        axis=np.array([0.0, 1.0, 0.0]),
        limit=yourdfpy.Limit(effort=0.0, velocity=100.0, lower=-math.pi, upper=math.pi),
    )
    return _leg_links(leg), [pivot, _slide_joint(leg, strokes)]


def _leg_links(leg) -> list[yourdfpy.Link]:
    """A leg's barrel and piston links, along its frame's z (planar and spatial legs alike)."""
    role = "actuator" if leg.leg.is_actuator else "support"
    cylinder_link, piston_link = leg_link_names(leg.name)
    radius = leg.leg.bore / 2.0
    rod_length = leg.reference_length - leg.rod_start
    return [
        yourdfpy.Link(
            name=cylinder_link,
            inertial=_inertial(leg.cylinder),
            visuals=[_cylinder_visual(f"{leg.name}_barrel", radius, leg.barrel_length, leg.barrel_length / 2.0, role)],
        ),
        yourdfpy.Link(
            name=piston_link,
            inertial=_inertial(leg.piston),
            visuals=[
                _cylinder_visual(f"{leg.name}_rod", leg.rod_radius, rod_length, leg.rod_start + rod_length / 2.0, "rod"),
                _cylinder_visual(f"{leg.name}_piston_head", 0.9 * radius, 0.02, leg.rod_start, role),
            ],
        ),
    ]


def _slide_joint(leg, strokes: StrokeLimits) -> yourdfpy.Joint:
    """The prismatic joint along the leg: its position is the stroke [m]."""
    cylinder_link, piston_link = leg_link_names(leg.name)
    return yourdfpy.Joint(
        name=f"{leg.name}_slide",
        type="prismatic",
        parent=cylinder_link,
        child=piston_link,
        origin=np.eye(4),
        axis=np.array([0.0, 0.0, 1.0]),
        limit=yourdfpy.Limit(effort=1.0e4, velocity=10.0, lower=strokes.shortest, upper=strokes.longest),
    )


def _transform(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    roll, pitch, yaw = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw))
    x, y, z = xyz
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, x],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr, y],
            [-sp, cp * sr, cp * cr, z],
            [0.0, 0.0, 0.0, 1.0],
        ],
        dtype=float,
    )


def _inertial(body: RigidBody) -> yourdfpy.Inertial:
    return yourdfpy.Inertial(origin=_transform(xyz=body.com), mass=body.mass, inertia=body.inertia)


def _material(role: str) -> yourdfpy.Material:
    return yourdfpy.Material(name=role)


def _box_visual(name: str, size, origin: np.ndarray, role: str) -> yourdfpy.Visual:
    return yourdfpy.Visual(
        name=name,
        origin=origin,
        geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=np.asarray(size, dtype=float))),
        material=_material(role),
    )


def _cylinder_visual(name: str, radius: float, length: float, centre_z: float, role: str) -> yourdfpy.Visual:
    return yourdfpy.Visual(
        name=name,
        origin=_transform(xyz=(0.0, 0.0, centre_z)),
        geometry=yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=radius, length=length)),
        material=_material(role),
    )
