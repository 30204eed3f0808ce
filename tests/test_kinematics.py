"""Inverse kinematics against independent computations, finite differences and the Pinocchio closures."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pneuvib.cli.main import main
from pneuvib.exceptions import ComputationError, HardwareLimitError, InputError
from pneuvib.kinematics import InverseKinematics, PlatformMotion, forward_kinematics, joint_motion, workspace_map
from pneuvib.machine import load_machine
from pneuvib.model import MachineModel
from test_cli import run


def hand_lengths(machine, time):
    """Leg lengths for x = x_a cos wt, z = H0 + z_a sin wt, from the pivot coordinates alone."""
    omega = 2 * math.pi * machine.drive.frequency
    x = machine.kinematics.semi_axis_x * np.cos(omega * time)
    z = machine.geometry.pivot_height + machine.kinematics.semi_axis_z * np.sin(omega * time)
    return {
        leg.name: np.hypot(x + leg.platform_x - leg.base_x, z) - math.hypot(leg.platform_x - leg.base_x, machine.geometry.pivot_height)
        for leg in machine.legs
    }


def test_json_strokes_match_an_independent_computation(capsys, reference_machine):
    assert main(["kinematics", "--json", "--samples", "512"]) == 0
    result = json.loads(capsys.readouterr().out)
    strokes = hand_lengths(reference_machine, np.arange(512) / 512 / reference_machine.drive.frequency)
    assert set(result["legs"]) == set(strokes)
    for name, stroke in strokes.items():
        ranges = result["legs"][name]
        assert set(ranges) >= {"stroke", "angle", "velocity", "acceleration"}
        assert ranges["stroke"]["min"] == pytest.approx(stroke.min(), abs=1e-6)
        assert ranges["stroke"]["max"] == pytest.approx(stroke.max(), abs=1e-6)


def general_motion(machine, time=None):
    return PlatformMotion.ellipse(
        a=2e-3,
        b=0.8e-3,
        alpha=0.4,
        frequency=16.0,
        centre=(1e-3, machine.geometry.pivot_height + 2e-3),
        tilt=0.01,
        tilt_amplitude=3e-3,
        tilt_phase=0.7,
        samples=64,
        time=time,
    )


def test_derivatives_match_finite_differences(reference_machine):
    kinematics = InverseKinematics(reference_machine)
    motion = general_motion(reference_machine)
    result = kinematics.solve(motion)
    h = 1e-5
    shifted = {s: kinematics.solve(general_motion(reference_machine, motion.time + s * h)) for s in (-2, -1, 1, 2)}
    for i, leg in enumerate(result.legs):

        def fd(field, order):
            f = {s: getattr(shifted[s].legs[i], field) for s in shifted}
            centre = getattr(leg, field)
            if order == 1:
                return (-f[2] + 8 * f[1] - 8 * f[-1] + f[-2]) / (12 * h)
            return (-f[2] + 16 * f[1] - 30 * centre + 16 * f[-1] - f[-2]) / (12 * h**2)

        scale_v = np.max(np.abs(leg.velocity))
        scale_a = np.max(np.abs(leg.acceleration))
        assert np.max(np.abs(fd("length", 1) - leg.velocity)) < 1e-6 * scale_v
        assert np.max(np.abs(fd("length", 2) - leg.acceleration)) < 1e-6 * scale_a
        assert np.max(np.abs(fd("angle", 1) - leg.angular_velocity)) < 1e-6 * np.max(np.abs(leg.angular_velocity))
        assert np.max(np.abs(fd("angle", 2) - leg.angular_acceleration)) < 1e-5 * np.max(np.abs(leg.angular_acceleration))


def test_paper_relations(reference_machine):
    """Raised platform: H = sqrt(l0^2 - (p - p0)^2); tilted: x_I = p cos g, z_I = H +- p sin g."""
    kinematics = InverseKinematics(reference_machine)
    H, gamma = 0.262, 0.05
    lengths = kinematics.lengths(np.array([0.0, H, 0.0]))[0]
    for leg, length in zip(reference_machine.legs, lengths):
        assert math.sqrt(length**2 - (leg.platform_x - leg.base_x) ** 2) == pytest.approx(H, abs=1e-14)
    motion = PlatformMotion.from_samples(np.arange(4.0), np.tile([0.0, H, gamma], (4, 1)))
    result = kinematics.solve(motion, check_limits=False)  # a 12 mm lift and 3 degrees exceed the strokes
    for leg in reference_machine.legs:
        p = leg.platform_x
        pivot = result.leg(leg.name).platform_pivot[0]
        assert pivot == pytest.approx([p * math.cos(gamma), H + p * math.sin(gamma)], abs=1e-15)
        assert result.leg(leg.name).length[0] == pytest.approx(
            math.hypot(p * math.cos(gamma) - leg.base_x, H + p * math.sin(gamma)), abs=1e-15
        )


@pytest.fixture(scope="module")
def machine_model(reference_machine):
    return MachineModel(reference_machine)


def test_closed_form_agrees_with_newton_on_the_closures(machine_model, reference_machine):
    kinematics = InverseKinematics(reference_machine)
    motion = general_motion(reference_machine)
    result = kinematics.solve(motion)
    layout = {leg.name: leg for leg in machine_model.layout.legs}
    for k in range(0, len(motion), 8):
        q = machine_model.configuration_at_pose(*motion.pose[k])
        v, a = joint_motion(machine_model, q, motion.rate[k], motion.acceleration[k])
        for joints in machine_model.legs:
            leg = result.leg(joints.name)
            # the revolute angle turns the leg about +y; its inclination from +x falls as it rises
            inclination = math.pi / 2 - layout[joints.name].pitch - q[joints.pivot_q]
            assert q[joints.slide_q] == pytest.approx(leg.stroke[k], abs=1e-9)
            assert math.remainder(inclination - leg.angle[k], 2 * math.pi) == pytest.approx(0.0, abs=1e-9)
            assert v[joints.slide_v] == pytest.approx(leg.velocity[k], abs=1e-9)
            assert -v[joints.pivot_v] == pytest.approx(leg.angular_velocity[k], abs=1e-9)
            assert a[joints.slide_v] == pytest.approx(leg.acceleration[k], rel=1e-8, abs=1e-8)
            assert -a[joints.pivot_v] == pytest.approx(leg.angular_acceleration[k], rel=1e-8, abs=1e-8)


def test_forward_kinematics_round_trip(machine_model, reference_machine):
    kinematics = InverseKinematics(reference_machine)
    rng = np.random.default_rng(3)
    for _ in range(5):
        pose = np.array([0.0, reference_machine.geometry.pivot_height, 0.0]) + rng.uniform(-1, 1, 3) * [4e-3, 4e-3, 0.01]
        lengths = dict(zip(kinematics.names, kinematics.lengths(pose)[0]))
        assert forward_kinematics(machine_model, lengths) == pytest.approx(pose, abs=1e-11)
        three = {name: lengths[name] for name in ("leg3", "leg2", "leg5")}  # leg1 pairs with leg3
        assert forward_kinematics(machine_model, three) == pytest.approx(pose, abs=1e-11)
    lengths["leg4"] += 1e-3  # no longer consistent with the others
    with pytest.raises(ComputationError, match="does not assemble"):
        forward_kinematics(machine_model, lengths)
    with pytest.raises(InputError, match="3 distinct lines"):
        forward_kinematics(machine_model, {"leg1": 0.36, "leg3": 0.36, "leg2": 0.37})


def test_velocity_jacobian_matches_finite_differences(reference_machine):
    kinematics = InverseKinematics(reference_machine)
    pose = np.array([1e-3, 0.251, 0.02])
    jacobian = kinematics.velocity_jacobian(pose)[0]
    h = 1e-7
    for j in range(3):
        step = np.zeros(3)
        step[j] = h
        fd = (kinematics.lengths(pose + step) - kinematics.lengths(pose - step))[0] / (2 * h)
        assert jacobian[:, j] == pytest.approx(fd, rel=1e-7, abs=1e-9)


def test_stroke_limit_error_names_leg_time_and_excess(reference_machine):
    motion = PlatformMotion.ellipse(a=0.03, b=0.0, frequency=16.0, centre=(0.0, 0.25))
    with pytest.raises(HardwareLimitError) as caught:
        InverseKinematics(reference_machine).solve(motion)
    error = caught.value
    assert error.leg in {leg.name for leg in reference_machine.legs}
    assert error.time == 0.0 and abs(error.excess) > 0
    assert error.leg in str(error) and "t = 0 s" in str(error)


def test_workspace_map(reference_machine):
    wide = workspace_map(reference_machine, ("x", "z"), ((-0.3, 0.3), (0.0, 0.5)), points=51)
    assert wide.singular[0].all()  # z = 0: every leg horizontal, nothing holds the platform up
    near = workspace_map(reference_machine, ("x", "z"), ((-0.03, 0.03), (0.22, 0.28)), points=41)
    held = near.pose.copy()
    assert near.condition[20, 20] == pytest.approx(InverseKinematics(reference_machine).condition(held)[0], rel=1e-12)
    with pytest.raises(InputError, match="axes"):
        workspace_map(reference_machine, ("x", "rz"))  # a spatial machine's coordinate
    with pytest.raises(InputError, match="pose"):
        workspace_map(reference_machine, pose=np.zeros(6))  # a spatial machine's pose
    centre = near.reachable[20, 20]
    assert centre and not near.singular.any()
    assert near.reachable.sum() < near.reachable.size  # the stroke limits bound the region


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--ellipse", "a=-0.001"], "ellipse.a"),
        (["--ellipse", "b=-0.001"], "ellipse.b"),
        (["--ellipse", "a=0.05"], "stroke"),
        (["--ellipse", "c=1"], "--ellipse"),
        (["--legs", "leg7"], "legs.leg7"),
        (["--samples", "2"], "samples"),
    ],
)
def test_bad_input_exits_2(argv, fragment):
    completed = run("kinematics", *argv)
    assert completed.returncode == 2
    assert fragment in completed.stderr and "Traceback" not in completed.stderr


def test_csv_and_plot(tmp_path, capsys):
    csv_path, plot = tmp_path / "legs.csv", tmp_path / "legs.png"
    assert main(["kinematics", "--csv", str(csv_path), "--plot", str(plot), "--tilt", "1", "--samples", "32"]) == 0
    rows = csv_path.read_text().splitlines()
    assert rows[0].startswith("time_s,leg1_stroke_m") and len(rows) == 33
    assert plot.stat().st_size > 10_000


def test_the_plot_merges_legs_that_move_alike(reference_machine):
    from pneuvib.plotting.kinematics_plot import kinematics_figure, same_motion_groups

    result = InverseKinematics(reference_machine).solve(PlatformMotion.paper_lissajous(reference_machine, samples=64))
    groups = [[leg.name for leg in group] for group in same_motion_groups(result)]
    assert groups == [["leg1", "leg3"], ["leg2"], ["leg5"], ["leg4", "leg6"]]
    labels = [text.get_text() for text in kinematics_figure(result).legends[0].get_texts()]
    assert len(labels) == 4 and labels[0].startswith("leg1 = leg3 (same motion)")


def test_a_spatial_machines_kinematics_plot_draws_its_legs_motions(tmp_path):
    """The hexapod over a tilted ellipse with a rocking attitude: one curve per leg and panel, the
    strokes and rates the solved legs' own, the universal joint's two angles about their means."""
    from pneuvib.kinematics.spatial_inverse_kinematics import SpatialInverseKinematics
    from pneuvib.kinematics.platform_motion import PlatformMotion
    from pneuvib.plotting.kinematics_plot import kinematics_figure

    machine = load_machine("hexapod")
    motion = PlatformMotion.spatial_ellipse(
        2e-3, 0.5e-3, alpha=0.5, frequency=16.0, centre=(0.0, 0.0, 0.25), rotation_amplitude=(2e-3, 1e-3, 0.0), samples=32
    )
    result = SpatialInverseKinematics(machine).solve(motion)
    figure = kinematics_figure(result)
    strokes, angles, rates, _ = figure.axes[:4]
    assert len(strokes.lines) == 6 and len(angles.lines) == 12  # no two legs of the hexapod move alike
    for line, leg in zip(strokes.lines, result.legs):
        assert np.allclose(line.get_ydata(), leg.stroke * 1e3, rtol=0, atol=1e-12)
    for line, leg in zip(rates.lines, result.legs):
        assert np.allclose(line.get_ydata(), leg.velocity, rtol=0, atol=1e-12)
    assert np.allclose(angles.lines[1].get_ydata(), np.degrees(result.legs[0].angle_y - np.mean(result.legs[0].angle_y)), atol=1e-12)
    plot = tmp_path / "legs.png"
    completed = run("kinematics", "--machine", "hexapod", "--ellipse", "a=2e-3,b=0.5e-3,alpha=30", "--plot", str(plot))
    assert completed.returncode == 0 and plot.stat().st_size > 10_000, completed.stderr
