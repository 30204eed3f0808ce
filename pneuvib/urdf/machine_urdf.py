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
    materials = [
        yourdfpy.Material(name=role, color=yourdfpy.Color(rgba=np.array(rgba)))
        for role, rgba in COLOURS.items()
    ]
    links = [
        yourdfpy.Link(name=WORLD_LINK),
        yourdfpy.Link(
            name=BASE_LINK,
            visuals=[
                _box_visual(
                    "base_plate",
                    plate_size(machine.base),
                    _transform(xyz=(0.0, 0.0, -machine.base.thickness / 2.0)),
                    "base",
                )
            ],
        ),
        yourdfpy.Link(name="platform_carriage"),
        yourdfpy.Link(
            name=PLATFORM_LINK,
            inertial=_inertial(layout.platform),
            visuals=[_box_visual("platform_plate", plate_size(machine.platform), np.eye(4), "platform")],
        ),
    ]
    joints = [
        yourdfpy.Joint(name="world_to_base", type="fixed", parent=WORLD_LINK, child=BASE_LINK, origin=np.eye(4)),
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
    for leg in layout.legs:
        leg_links, leg_joints = _leg_elements(leg, machine.stroke_limits)
        links += leg_links
        joints += leg_joints
    robot = yourdfpy.Robot(name="pneuvib_planar", links=links, joints=joints, materials=materials)
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def loop_closures(machine: Machine, layout: Optional[MachineLayout] = None) -> list[BallConstraint]:
    """One ball constraint per leg: piston tip on the platform pivot (``layout``, if already made)."""
    return [
        BallConstraint(
            body_a=leg_link_names(leg.name)[1],
            point_in_a=leg.tip_in_piston,
            body_b=PLATFORM_LINK,
            point_in_b=leg.platform_pivot_in_platform,
        )
        for leg in (MachineLayout.from_machine(machine) if layout is None else layout).legs
    ]


def urdf_string(machine: Machine) -> str:
    """The complete URDF text of the machine, loop closures included."""
    tree = machine_urdf(machine).write_xml()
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
        " do not edit: run `pneuvib urdf` instead. World z-up; the mechanism moves in the x-z plane. -->\n"
    )
    return header + etree.tostring(root, pretty_print=True, encoding="unicode")


def write_urdf(machine: Machine, path: Union[str, Path]) -> Path:
    """Write the machine's URDF to ``path`` atomically and return the path."""
    path = Path(path)
    with atomic_path(path) as temporary:
        temporary.write_text(urdf_string(machine), encoding="utf-8")
    return path


def _leg_elements(leg: LegLayout, strokes: StrokeLimits) -> tuple[list[yourdfpy.Link], list[yourdfpy.Joint]]:
    role = "actuator" if leg.leg.is_actuator else "support"
    cylinder_link, piston_link = leg_link_names(leg.name)
    pivot_joint, slide_joint = leg_joint_names(leg.name)
    radius = leg.leg.bore / 2.0
    rod_length = leg.reference_length - leg.rod_start
    links = [
        yourdfpy.Link(
            name=cylinder_link,
            inertial=_inertial(leg.cylinder),
            visuals=[
                _cylinder_visual(
                    f"{leg.name}_barrel", radius, leg.barrel_length, leg.barrel_length / 2.0, role
                )
            ],
        ),
        yourdfpy.Link(
            name=piston_link,
            inertial=_inertial(leg.piston),
            visuals=[
                _cylinder_visual(
                    f"{leg.name}_rod",
                    leg.rod_radius,
                    rod_length,
                    leg.rod_start + rod_length / 2.0,
                    "rod",
                ),
                _cylinder_visual(f"{leg.name}_piston_head", 0.9 * radius, 0.02, leg.rod_start, role),
            ],
        ),
    ]
    joints = [
        yourdfpy.Joint(
            name=pivot_joint,
            type="revolute",
            parent=BASE_LINK,
            child=cylinder_link,
            origin=_transform(xyz=leg.base_pivot_in_world, rpy=(0.0, leg.pitch, 0.0)),
            axis=np.array([0.0, 1.0, 0.0]),
            limit=yourdfpy.Limit(effort=0.0, velocity=100.0, lower=-math.pi, upper=math.pi),
        ),
        yourdfpy.Joint(
            name=slide_joint,
            type="prismatic",
            parent=cylinder_link,
            child=piston_link,
            origin=np.eye(4),
            axis=np.array([0.0, 0.0, 1.0]),
            limit=yourdfpy.Limit(
                effort=1.0e4, velocity=10.0, lower=strokes.shortest, upper=strokes.longest
            ),
        ),
    ]
    return links, joints


def _transform(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    roll, pitch, yaw = rpy
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    )
    transform = np.eye(4)
    transform[:3, :3] = np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
    transform[:3, 3] = xyz
    return transform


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
