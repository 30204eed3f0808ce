"""The machine as MuJoCo MJCF, for cross-checks against an independent engine.

The same bodies as the URDF (:mod:`pneuvib.machine.layout`, :mod:`pneuvib.machine.spatial_layout`).
A planar machine's platform moves on slide x, slide z and a hinge about −y (so its tilt γ has the
URDF's sign), each leg on a hinge about y at its base pivot; a spatial machine's platform is a free
body (``platform_joint``), each leg on a universal joint at its base pivot (hinges about the leg
frame's x, then its turned y: the URDF's ``<leg>_base_x`` and ``<leg>_base_y``). Every leg slides
along itself with its spring (``stiffness``, its small-signal k from the force law, ``springref``
F(0)/k, 0 unless the leg's ``rod_pressure`` preloads it) and damper, and one ``<equality connect>``
per leg closes it on the platform: a ball joint at the platform pivot.
The actuators are ``<motor>``s on their slides: set ``ctrl`` to the drive
force [N]. World frame z up; the mechanism moves in the x–z plane.

MuJoCo's equality constraints are soft; ``closure_time_constant`` sets
their stiffness (MuJoCo's ``solref``). Pinocchio's
``buildModelAndConstraintsFromMJCF`` reads the file too.
"""

from __future__ import annotations

from xml.etree import ElementTree

import numpy as np

from pneuvib.exceptions import InputError
from pneuvib.forces.leg_force_law import LegForceLaw
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.machine.layout import RigidBody, plate_size
from pneuvib.machine.parameters import Machine
from pneuvib.model.mobility import is_spatial, layout_of
from pneuvib.urdf.machine_urdf import (
    PLATFORM_JOINT,
    PLATFORM_LINK,
    leg_joint_names,
    leg_link_names,
    platform_joint_names,
    spatial_joint_names,
)

GRAVITY = 9.81  # [m/s²], Pinocchio's default


def platform_joints(machine) -> tuple:
    """The platform's (name, type, axis) joints, one a chart coordinate, from the reference pose:
    a planar machine's slides along x and z and its hinge about −y (the tilt lifts +x), a spatial
    machine's that holds coordinates one slide or hinge along the world's axis per free one; empty
    for a free spatial platform (a free joint)."""
    if not is_spatial(machine):
        return (("platform_x", "slide", "1 0 0"), ("platform_z", "slide", "0 0 1"), ("platform_tilt", "hinge", "0 -1 0"))
    if not machine.held:
        return ()
    axes = ("1 0 0", "0 1 0", "0 0 1")
    return tuple(
        (name, "slide" if i < 3 else "hinge", axes[i % 3]) for name, i in zip(platform_joint_names(machine), machine.free_coordinates)
    )


def actuator_name(leg_name: str) -> str:
    """MJCF motor of an actuator leg."""
    return f"{leg_name}_drive"


def machine_mjcf(
    machine: Machine,
    *,
    timestep: float = 1e-4,
    closure_time_constant: float = 2e-4,
    integrator: str = "RK4",
) -> str:
    """MJCF text of the machine.

    Args:
        machine: The machine description.
        timestep: MuJoCo's step [s].
        closure_time_constant: ``solref`` time constant of the loop closures [s]
            (MuJoCo needs at least twice the step).
        integrator: MuJoCo integrator name.
    """
    if machine.supports.model != "linear" or machine.drive.model != "ideal":
        raise InputError(
            "supports.model" if machine.supports.model != "linear" else "drive.model",
            machine.supports.model if machine.supports.model != "linear" else machine.drive.model,
            "linear springs and the ideal drive: MuJoCo's joint springs are linear and its motors ideal",
        )
    spatial = is_spatial(machine)
    layout = layout_of(machine)
    law = LegForceLaw(machine)
    stiffness = law.reference_stiffness(nominal_vector(machine))  # a leg's charge pressure may fix its own
    spring_rest = law.preload / stiffness  # −k (s − s_ref) = F(0) − k s: a leg's rod_pressure preloads it
    root = ElementTree.Element("mujoco", model="pneuvib_spatial" if spatial else "pneuvib_planar")
    ElementTree.SubElement(root, "compiler", angle="radian", inertiafromgeom="auto", autolimits="true")
    ElementTree.SubElement(root, "option", timestep=_number(timestep), gravity=f"0 0 {-GRAVITY!r}", integrator=integrator)
    # One root body (welded to the world, no joint) holds the rest: Pinocchio's
    # MJCF parser reads a single tree below the world.
    # A free platform must be a top-level body of its own (MuJoCo's rule).
    top = ElementTree.SubElement(root, "worldbody")
    world = ElementTree.SubElement(top, "body", name="base")
    _geom(world, "base_plate", "box", plate_size(machine.base) / 2.0, pos=(0.0, 0.0, -machine.base.thickness / 2.0))
    free = platform_joints(machine)
    platform = ElementTree.SubElement(world if free else top, "body", name=PLATFORM_LINK, pos=_vector(layout.platform_origin_in_world))
    if not free:
        ElementTree.SubElement(platform, "freejoint", name=PLATFORM_JOINT)
    for name, kind, axis in free:
        ElementTree.SubElement(platform, "joint", name=name, type=kind, axis=axis)
    _inertial(platform, layout.platform)
    _geom(platform, "platform_plate", "box", plate_size(machine.platform) / 2.0)
    equality = ElementTree.Element("equality")
    actuators = ElementTree.Element("actuator")
    supports = machine.supports
    for leg, leg_stiffness, leg_rest in zip(layout.legs, stiffness, spring_rest):
        cylinder_name, piston_name = leg_link_names(leg.name)
        slide_name = leg_joint_names(leg.name)[1]
        if spatial:  # the leg frame's axes: the universal joint's two, then the leg's direction
            turned = {"xyaxes": _vector(leg.orientation[:, :2].T.ravel())}
            pivots = [(name, axis) for name, axis in zip(spatial_joint_names(leg.name)[:2], ("1 0 0", "0 1 0"))]
        else:
            turned = {"euler": f"0 {leg.pitch!r} 0"}
            pivots = [(leg_joint_names(leg.name)[0], "0 1 0")]
        cylinder = ElementTree.SubElement(world, "body", name=cylinder_name, pos=_vector(leg.base_pivot_in_world), **turned)
        for name, axis in pivots:
            ElementTree.SubElement(cylinder, "joint", name=name, type="hinge", axis=axis)
        _inertial(cylinder, leg.cylinder)
        _geom(
            cylinder,
            f"{leg.name}_barrel",
            "cylinder",
            (leg.leg.bore / 2.0, leg.barrel_length / 2.0),
            pos=(0.0, 0.0, leg.barrel_length / 2.0),
        )
        piston = ElementTree.SubElement(cylinder, "body", name=piston_name)
        ElementTree.SubElement(
            piston,
            "joint",
            name=slide_name,
            type="slide",
            axis="0 0 1",
            stiffness=_number(leg_stiffness),
            damping=_number(supports.damping),
            springref=_number(leg_rest),
        )
        _inertial(piston, leg.piston)
        rod = leg.reference_length - leg.rod_start
        _geom(piston, f"{leg.name}_rod", "cylinder", (leg.rod_radius, rod / 2.0), pos=(0.0, 0.0, leg.rod_start + rod / 2.0))
        ElementTree.SubElement(
            equality,
            "connect",
            name=f"{leg.name}_closure",
            body1=piston_name,
            body2=PLATFORM_LINK,
            anchor=_vector(leg.tip_in_piston),
            solref=f"{closure_time_constant!r} 1",
        )
        if leg.leg.is_actuator:
            ElementTree.SubElement(actuators, "motor", name=actuator_name(leg.name), joint=slide_name, gear="1")
    root.append(equality)
    root.append(actuators)
    ElementTree.indent(root)
    return ElementTree.tostring(root, encoding="unicode")


def _inertial(body: ElementTree.Element, rigid_body: RigidBody) -> None:
    inertia = rigid_body.inertia
    ElementTree.SubElement(
        body,
        "inertial",
        pos=_vector(rigid_body.com),
        mass=_number(rigid_body.mass),
        fullinertia=_vector([inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]),
    )


def _geom(body: ElementTree.Element, name: str, kind: str, size, pos=(0.0, 0.0, 0.0)) -> None:
    ElementTree.SubElement(body, "geom", name=name, type=kind, size=_vector(size), pos=_vector(pos), contype="0", conaffinity="0")


def _vector(values) -> str:
    return " ".join(repr(float(v)) for v in np.asarray(values, dtype=float))


def _number(value: float) -> str:
    return repr(float(value))
