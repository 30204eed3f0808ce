"""The generated URDF: up to date, loadable, and meaning the x–z plane in Pinocchio."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from conftest import REPOSITORY
from pneuvib.model import MachineModel, closure_violation
from pneuvib.urdf import find_ball_constraints, urdf_string

COMMITTED_URDF = REPOSITORY / "urdf" / "pneuvib_planar.urdf"


def test_committed_urdf_matches_the_generator(reference_machine):
    assert COMMITTED_URDF.read_text(encoding="utf-8") == urdf_string(reference_machine), (
        "urdf/pneuvib_planar.urdf is out of date: run `pneuvib urdf`"
    )


def test_yourdfpy_reads_the_file_and_the_closures_survive():
    robot = yourdfpy.URDF.load(str(COMMITTED_URDF), build_scene_graph=False, load_meshes=False)
    assert robot.joint_map["platform_joint"].type == "planar"
    assert sum(j.type == "prismatic" for j in robot.joint_map.values()) == 6
    from lxml import etree

    closures = find_ball_constraints(etree.parse(str(COMMITTED_URDF)).getroot())
    assert [c.body_a for c in closures] == [f"{leg}_piston" for leg in ("leg1", "leg3", "leg2", "leg5", "leg4", "leg6")]
    assert all(c.body_b == "platform" for c in closures)


@pytest.fixture(scope="module")
def machine_model(reference_machine):
    return MachineModel(reference_machine)


def test_reference_pose_is_assembled(machine_model):
    data = machine_model.model.createData()
    q = machine_model.reference_configuration()
    assert np.max(np.abs(closure_violation(machine_model.chain, data, q))) < 1e-15
    assert machine_model.platform_pose(q) == pytest.approx([0.0, 0.25, 0.0])


def test_planar_joint_moves_in_the_world_xz_plane(machine_model):
    """x, z and a counter-clockwise tilt (about -y) reach the platform frame as written."""
    model = machine_model.model
    data = model.createData()
    q = machine_model.reference_configuration()
    x, dz, tilt = 0.01, -0.02, 0.1
    q[machine_model.platform_q] = [x, dz, math.cos(tilt), math.sin(tilt)]
    pin.framesForwardKinematics(model, data, q)
    placement = data.oMf[machine_model.platform_frame]
    assert placement.translation == pytest.approx([x, 0.0, 0.25 + dz], abs=1e-15)
    # the platform's +x axis tilts up toward +z; its y axis stays the world's
    assert placement.rotation[:, 0] == pytest.approx([math.cos(tilt), 0.0, math.sin(tilt)], abs=1e-15)
    assert placement.rotation[:, 1] == pytest.approx([0.0, 1.0, 0.0], abs=1e-15)


def test_mechanism_has_three_degrees_of_freedom(machine_model):
    from pneuvib.model import closure_jacobian

    data = machine_model.model.createData()
    jacobian = closure_jacobian(machine_model.chain, data, machine_model.reference_configuration())
    assert machine_model.model.nv - np.linalg.matrix_rank(jacobian) == 3


def test_masses_and_visuals(machine_model, reference_machine):
    model = machine_model.model
    total = sum(inertia.mass for inertia in model.inertias)
    legs = len(reference_machine.legs) * (reference_machine.leg_masses.cylinder + reference_machine.leg_masses.piston)
    assert total == pytest.approx(reference_machine.platform.mass + legs)
    colours = {g.name.rsplit("_", 1)[0]: tuple(np.round(g.meshColor, 3)) for g in machine_model.chain.visual_model.geometryObjects}
    assert colours["leg2_cylinder"] != colours["leg1_cylinder"]  # actuator vs support
    assert len({colours["base"], colours["platform"], colours["leg1_cylinder"], colours["leg2_cylinder"]}) == 4
    barrels = {g.name: g.geometry for g in machine_model.chain.visual_model.geometryObjects if g.name.endswith("cylinder_0")}
    assert barrels["leg2_cylinder_0"].radius == pytest.approx(0.020)
    assert barrels["leg1_cylinder_0"].radius == pytest.approx(0.016)
