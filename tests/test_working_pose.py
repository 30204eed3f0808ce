"""The working angle set by the supports' pressures (pneumatics --pose): a static balance written here
from the pivots holds the reported pose with the reported forces, and a saved machine works at the tilt."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pneuvib.cli.main import main
from pneuvib.machine import load_machine
from test_cli import run
from test_preloaded_supports import GRAVITY, hand_leg_force, hand_resultant

LIGHT_LEGS = ["--set", "leg_masses.cylinder=1e-9", "--set", "leg_masses.piston=1e-9"]


def pose_json(capsys, *argv):
    assert main(["pneumatics", "--json", *argv]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("model", ["linear", "gas"])
def test_the_reported_forces_hold_the_reported_pose(capsys, model):
    """Net force and moment on the platform below 1e-6 of its weight (and of weight × half-length), with the
    reported leg forces along the legs at the reported pose, gravity and the actuators' mean force; for gas
    springs the forces also follow from the reported charges by the polytropic law."""
    overrides = [*LIGHT_LEGS, "--set", f"supports.model={model}"]
    result = pose_json(capsys, "--pose", "tilt=0.4deg", "--at-rest", *overrides)
    machine = load_machine(None, [item for item in overrides if item != "--set"])
    pose = np.array([result["pose"][key] for key in ("x", "z", "tilt")])
    assert pose[2] == pytest.approx(math.radians(0.4), abs=1e-15)
    legs = result["legs"]
    force, moment = hand_resultant(machine, pose, lambda leg, stroke: legs[leg.name]["force"])
    weight = machine.platform.mass * GRAVITY
    assert np.max(np.abs(force)) < 1e-6 * weight
    assert abs(moment) < 1e-6 * weight * machine.platform.length / 2
    for leg in machine.legs:  # the strokes are the pose's, from the pivots
        arm = leg.platform_x * np.array([math.cos(pose[2]), math.sin(pose[2])])
        length = np.linalg.norm(pose[:2] + arm - [leg.base_x, 0.0])
        rest = math.hypot(leg.platform_x - leg.base_x, machine.geometry.pivot_height)
        assert legs[leg.name]["stroke"] == pytest.approx(length - rest, abs=1e-12)
        if model == "gas":
            charges = {leg.name: (legs[leg.name]["cap_pressure"], legs[leg.name]["rod_pressure"])}
            assert legs[leg.name]["force"] == pytest.approx(hand_leg_force(machine, leg, length - rest, charges), rel=1e-9, abs=1e-7)
    assert all(legs[name]["cap_pressure"] != legs["leg1"]["cap_pressure"] for name in ("leg4", "leg6"))  # the ends differ


def test_a_machine_saved_for_a_tilt_works_at_it(tmp_path, capsys):
    """The reference machine (its legs' masses too): simulate's mean tilt of the saved machine is the tilt
    asked for, within 1e-3 relative, in the periodic and the time simulation alike; at rest, the linear
    model's static tilt is."""
    saved, at_rest = tmp_path / "tilted.toml", tmp_path / "at_rest.toml"
    result = pose_json(capsys, "--pose", "tilt=0.5deg", "--save-machine", str(saved))
    assert result["mean_pose"]["tilt"] == pytest.approx(math.radians(0.5), abs=1e-7)
    pose_json(capsys, "--pose", "tilt=0.5deg", "--at-rest", "--save-machine", str(at_rest))
    header = saved.read_text().splitlines()[0]
    assert header.startswith("# Written by pneuvib") and "--pose tilt=0.5deg" in header
    for machine, method in ((saved, "periodic"), (saved, "time"), (at_rest, "linear")):
        assert main(["simulate", "--machine", str(machine), "--method", method, "--json"]) == 0
        tilt = json.loads(capsys.readouterr().out)["mean"]["tilt"]
        assert tilt == pytest.approx(math.radians(0.5), rel=1e-3), (machine.name, method)
    assert main(["convey", "--machine", str(saved), "--points", "3", "--json", "--set", "deck.inclination=0.05"]) == 0
    deck = json.loads(capsys.readouterr().out)["deck"]  # the deck works at the platform's tilt plus its mounting angle
    assert deck["working_slope"] == pytest.approx(math.radians(0.5) + 0.05, rel=1e-6)
    for command in (["modes"], ["urdf", "--out", str(tmp_path / "tilted.urdf")]):
        assert main([command[0], "--machine", str(saved), *command[1:]]) == 0
    capsys.readouterr()


def test_a_design_problem_holds_the_working_tilt(tmp_path):
    """optimize --tilt 0.3 with the supports' cap charges as unknowns (their rod sides charged by
    pneumatics --pose): the optimum's mean tilt is 0.3°, and the saved machine's full-chain time
    simulation works at it within 1e-3 relative; the charges stay within atmospheric to the rating."""
    charged, designed = tmp_path / "charged.toml", tmp_path / "designed.toml"
    assert run("pneumatics", "--pose", "tilt=0deg", "--save-machine", str(charged)).returncode == 0
    supports = ",".join(f"legs.{name}.charge_pressure" for name in ("leg1", "leg3", "leg4", "leg6"))
    completed = run(
        "optimize",
        "--machine",
        str(charged),
        "--problem",
        "target",
        "--target",
        "a=1e-3,b=0.5e-3,alpha=free",
        "--vary",
        f"drive.force_amplitude,drive.phase_offset,{supports}",
        "--tilt",
        "0.3",
        "--starts",
        "1",
        "--json",
        "--save-machine",
        str(designed),
    )
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert data["mean_tilt"] == pytest.approx(math.radians(0.3), abs=1e-9)
    for key, value in data["machine_values"].items():
        assert 101325.0 * (1 - 1e-9) <= value <= 101325.0 + 10e5, key
    simulated = run("simulate", "--machine", str(designed), "--method", "time", "--json")
    assert simulated.returncode == 0, simulated.stderr
    assert json.loads(simulated.stdout)["mean"]["tilt"] == pytest.approx(math.radians(0.3), rel=1e-3)


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--pose", "tilt=3deg"], "stroke_limits"),  # the pose itself is beyond the strokes
        (["--pose", "tilt=0.9deg"], "pneumatics.max_pressure"),  # no charge in range holds it
        (["--pose", "tilt=0.3deg,x=0,z=0.25"], "free one of them"),
    ],
)
def test_unreachable_poses_exit_1(argv, fragment):
    """No charge holds the pose: a computation that failed for this design, not bad input."""
    completed = run("pneumatics", *argv)
    assert completed.returncode == 1, completed.stderr
    assert fragment in completed.stderr and "no charge of the supports holds" in completed.stderr


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--pose", "tilt=0.3"], "--pose tilt"),  # no unit
        (["--pose", "tilt=0.3deg", "--rod-pressure", "-1"], "rod_pressure = -1"),
        (["--pose", "z=0.25"], "--pose"),
        (["--rod-pressure", "4e5"], "only with --pose"),
        (["--pose", "tilt=0.3deg", "--set", "legs.leg1.stiffness=9e4"], "legs.leg1.stiffness"),
    ],
)
def test_bad_poses_exit_2(argv, fragment):
    completed = run("pneumatics", *argv)
    assert completed.returncode == 2, completed.stderr
    assert fragment in completed.stderr and "Traceback" not in completed.stderr


def rodrigues(rotation: np.ndarray) -> np.ndarray:
    """The rotation matrix of a rotation vector, by Rodrigues' formula."""
    angle = np.linalg.norm(rotation)
    axis = rotation / angle
    skew = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * skew + (1.0 - math.cos(angle)) * skew @ skew


def test_a_spatial_pose_is_held_by_the_reported_forces(capsys):
    """The hexapod on gas springs at tilt_x 0.2°, tilt_y −0.5° at rest: a six-coordinate balance written
    here holds it, net force below 1e-6 of the platform's weight and net moment about the CM below 1e-6 of
    weight × half-length, from each leg's reported force along its line from the base pivot to the
    platform pivot r + R P (R by Rodrigues' formula), the actuators' mean force F0 and gravity; the
    strokes are the pivots' distances less the reference lengths, and the forces follow from the
    reported charges by the polytropic law."""
    overrides = [*LIGHT_LEGS, "--set", "supports.model=gas"]
    result = pose_json(capsys, "--machine", "hexapod", "--pose", "tilt_x=0.2deg,tilt_y=-0.5deg", "--at-rest", *overrides)
    machine = load_machine("hexapod", [item for item in overrides if item != "--set"])
    pose, legs = result["pose"], result["legs"]
    position = np.array([pose[key] for key in ("x", "y", "z")])
    rotation = np.array([pose[key] for key in ("tilt_x", "tilt_y", "tilt_z")])
    assert rotation[:2] == pytest.approx([math.radians(0.2), math.radians(-0.5)], abs=1e-15)
    assert pose["tilt"] == -pose["tilt_y"]  # the planar tilt, about −y
    turn = rodrigues(rotation)
    weight = machine.platform.mass * GRAVITY
    force, moment = np.array([0.0, 0.0, -weight]), np.zeros(3)
    for leg in machine.legs:
        arm = turn @ np.array(leg.platform)
        line = position + arm - np.array(leg.base)
        length = np.linalg.norm(line)
        stroke = length - np.linalg.norm(machine.leg_vector(leg))
        assert legs[leg.name]["stroke"] == pytest.approx(stroke, abs=1e-12)
        charges = {leg.name: (legs[leg.name]["cap_pressure"], legs[leg.name]["rod_pressure"])}
        assert legs[leg.name]["force"] == pytest.approx(hand_leg_force(machine, leg, stroke, charges), rel=1e-9, abs=1e-7)
        along = legs[leg.name]["force"] + (machine.drive.force_amplitude if leg.actuator else 0.0)
        force += along * line / length
        moment += np.cross(arm, along * line / length)
    assert np.max(np.abs(force)) < 1e-6 * weight
    assert np.max(np.abs(moment)) < 1e-6 * weight * machine.platform.length / 2
    assert sorted(result["adjusted"]) == ["leg1", "leg3", "leg4", "leg6"]


def test_a_spatial_machine_saved_for_its_tilts_works_at_them(tmp_path, capsys):
    """The hexapod charged for tilt_x 0.2°, tilt_y −0.5° in operation (the collocation's mean attitude):
    its reduced time simulation (CVODES, an independent integration) keeps those mean tilts within 4e-5
    relative (measured 3e-6); a planar pose's key is refused naming the spatial ones."""
    saved = tmp_path / "tilted.toml"
    result = pose_json(capsys, "--machine", "hexapod", "--pose", "tilt_x=0.2deg,tilt_y=-0.5deg", "--save-machine", str(saved))
    wanted = [math.radians(0.2), math.radians(-0.5)]
    assert [result["mean_pose"]["tilt_x"], result["mean_pose"]["tilt_y"]] == pytest.approx(wanted, abs=1e-7)
    assert main(["simulate", "--machine", str(saved), "--integrator", "reduced", "--json"]) == 0
    mean = json.loads(capsys.readouterr().out)["mean"]
    assert mean["rotation"][:2] == pytest.approx(wanted, rel=4e-5)
    assert mean["tilt"] == pytest.approx(-wanted[1], rel=4e-5)
