"""Spatial machines, their description and URDF (issue #16's first part): checked against the
machine file's own numbers, in Pinocchio and in Drake.

* The example file (pneuvib/machine/spatial_example.toml) loads; bad vectors, pivots off their plates and
  an unknown mobility exit 2 naming the key.
* Its URDF in Pinocchio: a free flyer and 6 × (revolute, revolute, prismatic) joints, nq = 25,
  nv = 24, six ball closures with 18 equations, closed at the reference configuration; each
  leg's slide axis points from its base pivot to its platform pivot and its universal joint's
  axes are perpendicular to it and to each other (the vector written here from the file).
* In Drake: six ball constraints and 24 degrees of freedom, the platform left floating.
* The reference machine written as a spatial one (each planar leg at its depth y, universal at the
  base and spherical at the platform, the platform a free flyer): its full-chain time simulation
  gives the planar machine's ellipse, an independent model (another tree, other joints and
  coordinates) of the same motion, and no motion out of the x–z plane.
"""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from conftest import REPOSITORY
from pneuvib.machine import load_machine
from pneuvib.machine.machine_file import machine_from_dict
from pneuvib.model.assembly import closure_violation
from pneuvib.model.closed_chain_model import ClosedChainModel
from pneuvib.urdf.machine_urdf import PLATFORM_JOINT, spatial_joint_names, urdf_string
from test_cli import run

EXAMPLE = REPOSITORY / "pneuvib" / "machine" / "spatial_example.toml"


@pytest.fixture(scope="module")
def spatial():
    return load_machine(EXAMPLE)


def test_the_committed_spatial_urdf_matches_the_generator(spatial):
    assert (REPOSITORY / "urdf" / "pneuvib_spatial.urdf").read_text() == urdf_string(spatial), (
        "urdf/pneuvib_spatial.urdf is out of date: run `pneuvib urdf --machine pneuvib/machine/spatial_example.toml`"
    )


def test_the_urdf_in_pinocchio_against_the_file(spatial):
    chain = ClosedChainModel.from_urdf(urdf_string(spatial))
    model, data = chain.model, chain.model.createData()
    assert model.joints[model.getJointId(PLATFORM_JOINT)].shortname() == "JointModelFreeFlyer"
    assert (model.nq, model.nv, len(chain.constraint_models), chain.constraint_dimension) == (7 + 18, 6 + 18, 6, 18)
    q = pin.neutral(model)
    assert np.max(np.abs(closure_violation(chain, data, q))) < 1e-12
    pin.forwardKinematics(model, data, q)
    height = spatial.geometry.pivot_height
    for leg in spatial.legs:
        first, second, slide = (model.getJointId(name) for name in spatial_joint_names(leg.name))
        vector = np.array(leg.platform) + [0.0, 0.0, height] - np.array(leg.base)  # from the file: base to platform pivot
        axis = data.oMi[slide].rotation[:, 2]
        assert np.allclose(axis, vector / np.linalg.norm(vector), atol=1e-12)
        assert np.allclose(data.oMi[slide].translation, leg.base, atol=1e-12)
        a1, a2 = data.oMi[first].rotation[:, 0], data.oMi[second].rotation[:, 1]
        assert abs(a1 @ axis) < 1e-12 and abs(a2 @ axis) < 1e-12 and abs(a1 @ a2) < 1e-12


def test_the_urdf_in_drake(spatial, tmp_path):
    pytest.importorskip("pydrake", reason="drake is in the dev extra: pip install -e '.[dev]'")
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
    from pydrake.systems.framework import DiagramBuilder

    path = tmp_path / "spatial.urdf"
    assert run("urdf", "--machine", str(EXAMPLE), "--out", str(path)).returncode == 0
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-4, discrete_contact_approximation="sap"), builder)
    Parser(plant).AddModels(str(path))
    plant.Finalize()
    assert plant.num_constraints() == 6
    assert plant.num_velocities() == 24  # the platform floating (6) and three joints per leg
    assert plant.GetBodyByName("platform").is_floating_base_body()


@pytest.mark.parametrize(
    "machine, override, key",
    [
        (EXAMPLE, "legs.leg1.base=[0.1, 0.2]", "legs.leg1.base"),
        (EXAMPLE, "legs.leg2.platform=[0.6, 0.0, 0.0]", "legs.leg2.platform"),
        (EXAMPLE, "legs.leg3.base=[0.1, 0.9, 0.0]", "legs.leg3.base"),
        (EXAMPLE, "legs.leg1.platform=[-0.132, -0.119, -0.25]", "legs.leg1"),  # on its base pivot: a leg of length 0
        (EXAMPLE, "legs.leg1.depth_y=0.1", "legs.leg1.depth_y"),  # a planar key in a spatial file
        ("reference", "legs.leg1.base=[0.0, 0.0, 0.0]", "legs.leg1.base"),  # and the other way round
    ],
)
def test_bad_spatial_legs_exit_2(machine, override, key):
    completed = run("urdf", "--machine", str(machine), "--set", override, "--out", "/dev/null")
    assert completed.returncode == 2 and key in completed.stderr and "Traceback" not in completed.stderr, completed.stderr


def test_an_unknown_mobility_and_the_planar_commands_exit_2(tmp_path):
    other = tmp_path / "other.toml"
    other.write_text(EXAMPLE.read_text().replace('mobility = "spatial"', 'mobility = "spherical"'))
    completed = run("urdf", "--machine", str(other))
    assert completed.returncode == 2 and "mobility" in completed.stderr and "'spatial'" in completed.stderr
    completed = run("optimize", "--problem", "screen", "--machine", str(EXAMPLE), "--feed", "gravel")
    assert completed.returncode == 2 and "--problem" in completed.stderr and "x-z plane" in completed.stderr
    completed = run("pneumatics", "--machine", "hexapod", "--pose", "tilt=1deg")  # the planar key: a spatial pose gives two tilts
    assert completed.returncode == 2 and "tilt_x=ANGLE, tilt_y=ANGLE" in completed.stderr and "Traceback" not in completed.stderr


def test_the_pneumatics_report_of_a_spatial_machine_is_its_legs_gas_springs():
    """pneumatics on the hexapod: the planar report's keys, each leg's small-signal stiffness the
    slope of its own force-stroke curve at the reference pose (central differences of the tabulated
    polytropic curve, Boyle's law by hand), and the supply limit 2 F0 <= p A of the smallest bore."""
    completed = run("pneumatics", "--machine", "hexapod", "--json", "--strokes", "-1e-6:1e-6:3")
    assert completed.returncode == 0, completed.stderr
    spatial = json.loads(completed.stdout)
    planar = json.loads(run("pneumatics", "--json").stdout)
    assert set(planar) == set(spatial) and set(planar["actuator"]) == set(spatial["actuator"]) and len(spatial["legs"]) == 6
    machine = load_machine("hexapod")
    for leg in machine.legs:
        report = spatial["legs"][leg.name]
        force = report["force_stroke"]["force"]
        assert -(force[2] - force[0]) / 2e-6 == pytest.approx(report["stiffness"], rel=1e-6)
        area, n = report["piston_area"], report["polytropic_index"]
        p1, v1 = report["charge_pressure"], report["chamber_volume"]
        p2, v2, area2 = report["rod_side_pressure"], report["rod_side_volume"], report["rod_side_area"]
        assert report["stiffness"] == pytest.approx(n * (p1 * area**2 / v1 + p2 * area2**2 / v2), rel=1e-12)  # d(p V^n = const)/ds
    smallest = min(np.pi * leg.bore**2 / 4 for leg in machine.legs if leg.is_actuator)
    assert spatial["actuator"]["max_force"] == pytest.approx(machine.pneumatics.supply_pressure * smallest, rel=1e-12)


def test_an_actuator_may_have_a_phase_of_its_own():
    assert load_machine(EXAMPLE, ["legs.leg2.phase=0.3"]).legs[1].phase == 0.3
    completed = run("urdf", "--machine", str(EXAMPLE), "--set", "legs.leg1.phase=0.3", "--out", "/dev/null")
    assert completed.returncode == 2 and "legs.leg1.phase" in completed.stderr and "actuator" in completed.stderr


def spatial_twin(planar) -> dict:
    """The planar machine as a spatial machine file's data: each leg at its depth y."""
    data = planar.to_dict()
    legs = [
        {
            "name": leg["name"],
            "base": [leg["base_x"], leg["depth_y"], 0.0],
            "platform": [leg["platform_x"], leg["depth_y"], 0.0],
            "bore": leg["bore"],
            **({"actuator": leg["actuator"]} if "actuator" in leg else {}),
        }
        for leg in data["legs"]
    ]
    sections = ("platform", "base", "geometry", "leg_masses", "supports", "drive", "stroke_limits", "pneumatics")
    return {"mobility": "spatial", **{key: data[key] for key in sections}, "legs": legs}


def test_the_planar_machine_as_a_spatial_one_moves_as_the_planar_model(reference_machine, capsys):
    from pneuvib.cli.main import main

    twin = machine_from_dict(spatial_twin(reference_machine))
    path = REPOSITORY / "pneuvib" / "machine" / "reference_machine.toml"
    assert main(["simulate", "--machine", str(path), "--method", "time", "--json"]) == 0
    planar = json.loads(capsys.readouterr().out)
    from pneuvib.steady_state.time_domain import simulate_machine

    spatial = simulate_machine(twin).as_dict()
    ellipse = planar["ellipse"]
    assert spatial["cm"]["amplitude"][0] == pytest.approx(ellipse["xa"], rel=1e-6)
    assert spatial["cm"]["amplitude"][2] == pytest.approx(ellipse["za"], rel=1e-6)
    assert spatial["cm"]["phase"][0] == pytest.approx(ellipse["phase_x"], abs=1e-6)
    assert spatial["cm"]["phase"][2] == pytest.approx(ellipse["phase_z"], abs=1e-6)
    assert (spatial["ellipse"]["a"], spatial["ellipse"]["b"]) == (
        pytest.approx(ellipse["a"], rel=1e-6),
        pytest.approx(ellipse["b"], rel=1e-6),
    )
    assert spatial["cm"]["amplitude"][1] < 1e-12 and max(spatial["rotation"]["amplitude"][0::2]) < 1e-12  # nothing out of the plane
    assert abs(spatial["ellipse"]["normal"][1]) == pytest.approx(1.0, abs=1e-12)
    assert spatial["mean"]["z"] == pytest.approx(planar["mean"]["z"], rel=1e-9)
    assert spatial["mean"]["rotation"][1] == pytest.approx(-planar["mean"]["tilt"], abs=1e-9)  # the tilt is about −y


def test_modes_of_the_planar_machine_as_a_spatial_one(reference_machine, capsys):
    """The spatial linear model of the planar twin: its static pose and its three in-plane modes are
    the planar linear model's (another chart, other coordinates); of the out-of-plane three, the
    lateral one is unstable (the legs lie in planes y = const and carry the weight: no lateral
    stiffness, only the preload's negative geometric one), as a layout symmetric about the centre
    plane is. Its chart closes every loop, and it finds the configuration the time simulation reached."""
    from pneuvib.cli.main import main
    from pneuvib.linear.linear_model import LinearModel
    from pneuvib.steady_state.time_domain import simulate_machine

    twin = machine_from_dict(spatial_twin(reference_machine))
    spatial, planar = LinearModel(twin), LinearModel(reference_machine)
    modes = spatial.modes()
    frequencies, shapes = modes.frequencies, modes.shapes
    in_plane = sorted(
        f for f, shape in zip(frequencies, shapes.T) if np.max(np.abs(shape[[0, 2, 4]])) > 1e3 * np.max(np.abs(shape[[1, 3, 5]]))
    )
    assert np.allclose(in_plane, planar.modes().frequencies, rtol=1e-6)
    assert spatial.equilibrium[2] == pytest.approx(planar.equilibrium[1], rel=1e-9)
    assert np.isnan(frequencies).sum() == 1 and abs(shapes[1, 0]) == pytest.approx(np.max(np.abs(shapes[:, 0])))  # lateral, unstable
    chart, machine_model = spatial.dynamics.chart, spatial.dynamics.machine_model
    rng, data = np.random.default_rng(5), machine_model.model.createData()
    for _ in range(3):
        pose = spatial.equilibrium + rng.normal(size=6) * [2e-3, 2e-3, 2e-3, 1e-2, 1e-2, 1e-2]
        q = chart.states(pose[None], np.zeros((1, 6)))[0][0]
        assert np.max(np.abs(closure_violation(machine_model.chain, data, q))) < 1e-12
        assert np.allclose(machine_model.platform_poses(q)[0], pose, atol=1e-12)
    trajectory = simulate_machine(load_machine(EXAMPLE)).trajectory
    q = trajectory.q[-1]
    example = LinearModel(load_machine(EXAMPLE)).dynamics
    assert np.allclose(example.chart.states(example.machine_model.platform_poses(q), np.zeros((1, 6)))[0][0], q, atol=1e-7)
    assert main(["modes", "--machine", str(EXAMPLE), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert len(data["modes"]) == 6 and all(f is not None for f in data["frequencies_hz"]) and data["mode_shapes"]["coordinates"][3] == "rx"


def test_the_planar_machine_as_a_spatial_one_gives_the_planar_results_to_1e9(reference_machine):
    """Through the one pipeline, the planar reference machine and its spatial twin (each leg at its
    depth, the same values): their steady states by the reduced time simulation at tight tolerances
    (each its own chart, three or six coordinates) and the feasibility items they share agree to 1e-9:
    the ellipse, the CM's mean and the tilt, every leg's stroke range, the clearance, the actuators'
    demand and the foundation loads in the plane (measured: 1e-12). The twin's other items differ, as
    they should: its legs give no lateral stiffness (an unstable mode, a singular leg-rate Jacobian)."""
    from pneuvib.feasibility.feasibility_report import feasibility_report
    from pneuvib.simulation import SimulationSettings
    from pneuvib.steady_state.time_domain import simulate_machine

    twin = machine_from_dict(spatial_twin(reference_machine))
    settings = SimulationSettings(integrator="reduced", integration_tolerance=1e-12)
    planar, spatial = (simulate_machine(machine, settings, tolerance=1e-11, max_periods=400) for machine in (reference_machine, twin))
    assert spatial.spatial and not planar.spatial
    assert spatial.ellipse.to_vector() == pytest.approx(planar.ellipse.to_vector(), rel=1e-9)
    assert spatial.cm_mean == pytest.approx(planar.cm_mean, rel=1e-9, abs=1e-12)
    assert spatial.mean_tilt == pytest.approx(planar.mean_tilt, rel=1e-9)
    ours, theirs = (
        feasibility_report(machine, steady.period, resonance=False) for machine, steady in ((twin, spatial), (reference_machine, planar))
    )
    for leg in reference_machine.legs:
        for side in ("min", "max"):
            assert ours.check("strokes").details["legs"][leg.name][side] == pytest.approx(
                theirs.check("strokes").details["legs"][leg.name][side], abs=1e-12
            )
    for item in ("clearance", "actuator_force"):
        assert ours.check(item).value == pytest.approx(theirs.check(item).value, rel=1e-9)
    for component in ("force_x", "force_z", "moment_y"):
        for figure in ("mean", "amplitude"):
            assert ours.check("foundation_loads").details[component][figure] == pytest.approx(
                theirs.check("foundation_loads").details[component][figure], rel=1e-9, abs=1e-9
            )
