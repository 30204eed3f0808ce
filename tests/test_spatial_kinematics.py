"""A spatial machine's inverse kinematics and workspace (#16): the chart's strokes, rates,
accelerations and universal angles against vector loops written here (Rodrigues' formula and
central differences in time), the condition number against an SVD of the Jacobian by finite
differences (in the CM's position and a small turn about the world axes), the workspace map against the same loops, the path against the planar one, and the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pneuvib.exceptions import HardwareLimitError, InputError
from pneuvib.kinematics.inverse_kinematics import SINGULAR_CONDITION
from pneuvib.kinematics.platform_motion import PlatformMotion
from pneuvib.kinematics.spatial_inverse_kinematics import SpatialInverseKinematics
from pneuvib.kinematics.workspace import workspace_map
from pneuvib.machine import load_machine
from pneuvib.machine.spatial_layout import SpatialLayout, condition_numbers
from spatial_platform_model import _rotation
from test_cli import run


@pytest.fixture(scope="module")
def hexapod():
    return load_machine("hexapod")


def loops(machine, pose):
    """Each leg's base pivot → platform pivot at one pose, by hand, shape (legs, 3)."""
    rotation = _rotation(np.asarray(pose[3:]))
    return np.array([np.asarray(pose[:3]) + rotation @ np.asarray(leg.platform) - np.asarray(leg.base) for leg in machine.legs])


def path(frequency, centre, t):
    """A 3-D CM path and attitude written here: y(t)."""
    omega = 2 * math.pi * frequency
    return np.r_[
        np.asarray(centre) + [2e-3 * math.cos(omega * t), 1e-3 * math.sin(omega * t), 1.5e-3 * math.cos(omega * t + 0.4)],
        [0.01 * math.cos(omega * t + 1.0), 0.004 * math.cos(omega * t), 0.02 * math.cos(omega * t - 0.5)],
    ]


def test_the_legs_against_vector_loops(hexapod):
    frequency, centre = 16.0, (0.0, 0.0, hexapod.geometry.pivot_height)
    times = np.arange(64) / (64 * frequency)
    step = 1e-6
    poses = np.array([path(frequency, centre, t) for t in times])
    rates = np.array([(path(frequency, centre, t + step) - path(frequency, centre, t - step)) / (2 * step) for t in times])
    accelerations = np.array(
        [(path(frequency, centre, t + step) - 2 * path(frequency, centre, t) + path(frequency, centre, t - step)) / step**2 for t in times]
    )
    motion = PlatformMotion(time=times, pose=poses, rate=rates, acceleration=accelerations)
    kinematics = SpatialInverseKinematics(hexapod)
    result = kinematics.solve(motion)
    layout = SpatialLayout.from_machine(hexapod)
    reference = np.array([leg.reference_length for leg in layout.legs])

    def strokes(t):
        return np.linalg.norm(loops(hexapod, path(frequency, centre, t)), axis=1) - reference

    h = 1e-5
    for k, t in enumerate(times[::8]):
        index = 8 * k
        by_hand = strokes(t)
        rate = (strokes(t + h) - strokes(t - h)) / (2 * h)
        acceleration = (strokes(t + h) - 2 * by_hand + strokes(t - h)) / h**2
        for i, leg in enumerate(result.legs):
            assert leg.stroke[index] == pytest.approx(by_hand[i], abs=1e-13)
            assert leg.velocity[index] == pytest.approx(rate[i], rel=1e-5, abs=1e-7)
            assert leg.acceleration[index] == pytest.approx(acceleration[i], rel=1e-3, abs=1e-3)
            unit = layout.legs[i].orientation.T @ loops(hexapod, poses[index])[i]
            unit /= np.linalg.norm(unit)
            assert leg.angles[index] == pytest.approx([math.atan2(-unit[1], unit[2]), math.asin(unit[0])], abs=1e-12)

        def lengths(shift, turn):  # the CM moved by shift, the attitude turned by turn about the world axes
            rotation = _rotation(turn) @ _rotation(poses[index][3:])
            return np.linalg.norm(
                [poses[index][:3] + shift + rotation @ np.asarray(leg.platform) - np.asarray(leg.base) for leg in hexapod.legs], axis=1
            )

        jacobian = np.column_stack([(lengths(e[:3], e[3:]) - lengths(-e[:3], -e[3:])) / 2e-7 for e in 1e-7 * np.eye(6)])
        scaled = jacobian * np.r_[np.ones(3), np.full(3, 2.0 / hexapod.platform.length)]
        assert result.condition[index] == pytest.approx(np.linalg.cond(scaled), rel=1e-5)


def test_condition_numbers_are_an_svds_to_round_off_up_to_the_singular_bound():
    """From JᵀJ's extreme eigenvalues, against the singular values the Jacobians are built with
    (J = U diag(σ) Vᵀ, random U, V), the rotation columns scaled back first: to 1e-9 relative up to a
    condition number of SINGULAR_CONDITION (measured 1e-10); a rank-deficient J far above it."""
    rng = np.random.default_rng(3)
    length = 0.3
    built = 10.0 ** rng.uniform(0.0, 3.0, size=(40, 1))
    singular_values = np.sort(np.exp(rng.uniform(0.0, 1.0, size=(40, 6))), axis=1)
    singular_values[:, 0] = singular_values[:, -1] / built.ravel()
    orthogonal = [np.linalg.qr(rng.normal(size=(6, 6)))[0] for _ in range(80)]
    jacobians = np.array([orthogonal[2 * k] @ np.diag(singular_values[k]) @ orthogonal[2 * k + 1] for k in range(40)])
    unscaled = jacobians * np.r_[np.ones(3), np.full(3, length)]
    expected = singular_values.max(axis=1) / singular_values.min(axis=1)
    found = condition_numbers(unscaled.reshape(4, 10, 6, 6), length).ravel()
    assert np.max(np.abs(found / expected - 1.0)) < 1e-9
    deficient = jacobians[0].copy()
    deficient[5] = deficient[4]  # two legs alike: a direction the legs do not see
    assert condition_numbers(deficient, length) > 1e4 * SINGULAR_CONDITION


def test_many_poses_in_c_against_svds_of_jacobians_built_here(hexapod):
    """The compiled route (Newton's method on det(JᵀJ − λI), many poses at once) against the SVD of
    each leg-rate Jacobian written here (rows (u, a × u), rotation columns over the half-length):
    near the orbit to 1e-12 (measured 2e-14); 0.2 from the reference pose, where some poses fall
    back to LAPACK, to 1e-8 (measured 1.5e-10, conditions up to the thousands). Its strokes and
    lowest corners against the loops and corners written here to 1e-12 m (measured 1e-16 m)."""
    kinematics = SpatialInverseKinematics(hexapod)
    rng = np.random.default_rng(5)
    half = hexapod.platform.length / 2.0
    plate = hexapod.platform
    corners = [np.array([sx * plate.length / 2, sy * plate.width / 2, -plate.thickness / 2]) for sx in (-1, 1) for sy in (-1, 1)]
    for spread, tolerance in ((1e-3, 1e-12), (0.2, 1e-8)):
        poses = kinematics.reference_pose + spread * rng.standard_normal((1500, 6))
        expected, strokes, lowest = [], [], []
        for pose in poses:
            legs = loops(hexapod, pose)
            rotation = _rotation(pose[3:])
            arms = np.array([rotation @ np.asarray(leg.platform) for leg in hexapod.legs])
            units = legs / np.linalg.norm(legs, axis=1, keepdims=True)
            singular = np.linalg.svd(np.hstack([units, np.cross(arms, units) / half]), compute_uv=False)
            expected.append(singular[0] / singular[-1])
            strokes.append(
                np.linalg.norm(legs, axis=1)
                - [np.linalg.norm(np.subtract(leg.platform, leg.base) + [0, 0, hexapod.geometry.pivot_height]) for leg in hexapod.legs]
            )
            lowest.append(min(pose[2] + rotation[2] @ corner for corner in corners))
        found = kinematics.condition(poses)
        assert np.max(np.abs(found / np.array(expected) - 1.0)) < tolerance
        assert np.max(np.abs(kinematics.strokes(poses) - np.array(strokes))) < 1e-12
        kinematics.strokes(poses)[:] = 0.0  # a caller's own copy: the figures kept for the next call stay
        assert np.max(np.abs(kinematics.strokes(poses) - np.array(strokes))) < 1e-12
        assert np.max(np.abs(kinematics.lowest_point(poses[:, None, :]) - np.array(lowest))) < 1e-12
        if spread > 0.1:
            assert np.max(found) > 100.0 and np.any(kinematics._compiled.figures(poses)[:, 1] > 1e-12)  # some fell back


def test_generalised_forces_are_the_virtual_power_of_a_wrench(reference_machine):
    """A force F and a moment M on the platform (about its origin, world axes) do F·ċ + M·ω work per
    coordinate rate: ω_i = vee(∂R/∂y_i Rᵀ) by central differences of Rodrigues' formula, against the
    charts' (F, Jᵀ M) to 1e-9 (measured 1e-11), at turns from 1e-6 rad (the series) to 0.8 rad; the
    planar chart's (F_x, F_z, −M_y) from a tilt that lifts +x, a turn about −y."""
    from pneuvib.machine.spatial_layout import attitudes
    from pneuvib.model.mobility import chart_of, machine_model_of
    from pneuvib.model.pose_chart import PoseChart

    chart = chart_of(machine_model_of(load_machine("hexapod")))
    rng = np.random.default_rng(5)
    for scale in (1e-6, 0.05, 0.8):
        poses = np.hstack([rng.normal(size=(4, 3)), rng.normal(size=(4, 3)) * scale])
        wrenches = rng.normal(size=(4, 6))
        found = chart.generalised_forces(poses, wrenches)
        for pose, wrench, ours in zip(poses, wrenches, found):
            rotation = attitudes(pose)[0]
            by_hand = list(wrench[:3])
            for i in range(3, 6):
                step = np.zeros(6)
                step[i] = 1e-6
                turn = (attitudes(pose + step)[0] - attitudes(pose - step)[0]) / 2e-6 @ rotation.T
                by_hand.append(wrench[3:] @ [turn[2, 1], turn[0, 2], turn[1, 0]])
            assert np.max(np.abs(ours - by_hand)) < 1e-9 * np.max(np.abs(wrench))
    tilt = 0.01
    turn = (attitudes([0, 0, 0, 0, -tilt, 0])[0] - attitudes([0, 0, 0, 0, tilt, 0])[0]) / (2 * tilt)  # d R / d γ at 0: about −y
    wrench = rng.normal(size=6)
    planar = PoseChart.generalised_forces(np.zeros((1, 3)), wrench[None, :])[0]
    assert planar == pytest.approx([wrench[0], wrench[2], wrench[3:] @ [turn[2, 1], turn[0, 2], turn[1, 0]]], rel=1e-4)


def test_the_path_is_the_planar_one_in_the_x_z_plane(hexapod, reference_machine):
    spatial = PlatformMotion.spatial_ellipse(2.5e-3, 0.5e-3, alpha=0.4, frequency=16.0, centre=(0.0, 0.0, 0.25), samples=32)
    planar = PlatformMotion.ellipse(a=2.5e-3, b=0.5e-3, alpha=0.4, frequency=16.0, centre=(0.0, 0.25), samples=32)
    assert np.allclose(spatial.pose[:, [0, 2]], planar.pose[:, :2], rtol=0, atol=1e-15)
    assert np.allclose(spatial.rate[:, [0, 2]], planar.rate[:, :2], rtol=1e-12, atol=1e-15)
    assert np.all(spatial.pose[:, 1] == 0.0)
    tilted = PlatformMotion.spatial_ellipse(2e-3, 1e-3, frequency=10.0, centre=(0, 0, 0), normal=(1.0, 2.0, 3.0))
    assert np.allclose(tilted.pose[:, :3] @ np.array([1.0, 2.0, 3.0]), 0.0, atol=1e-18)  # in the plane
    with pytest.raises(InputError, match="normal"):
        PlatformMotion.spatial_ellipse(1e-3, 1e-3, frequency=10.0, centre=(0, 0, 0), normal=(0, 0, 0))


def test_the_workspace_map(hexapod):
    kinematics = SpatialInverseKinematics(hexapod)
    workspace = workspace_map(hexapod, ("x", "rz"), ((-0.03, 0.03), (-0.1, 0.1)), points=9)
    limits = hexapod.stroke_limits
    reference = np.array([leg.reference_length for leg in SpatialLayout.from_machine(hexapod).legs])
    for j, rz in enumerate(workspace.second):
        for i, x in enumerate(workspace.first):
            pose = workspace.pose.copy()
            pose[0], pose[5] = x, rz
            strokes = np.linalg.norm(loops(hexapod, pose), axis=1) - reference
            assert workspace.reachable[j, i] == bool(np.all((strokes >= limits.shortest) & (strokes <= limits.longest)))
    assert workspace.reachable[4, 4] and not workspace.reachable.all()
    assert workspace.condition[4, 4] == pytest.approx(kinematics.condition(workspace.pose)[0], rel=1e-12) and not workspace.singular.any()
    with pytest.raises(InputError, match="axes"):
        workspace_map(hexapod, ("x", "x"))
    with pytest.raises(InputError, match="axes"):
        workspace_map(hexapod, ("x", "tilt"))  # a planar machine's coordinate


def test_the_cli(hexapod, tmp_path):
    path = ["kinematics", "--machine", "hexapod", "--ellipse", "a=2.5e-3,b=0.5e-3", "--rotation-amplitude", "0.5,0,1"]
    completed = run(*path, "--json")
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert set(data["legs"]) == {leg.name for leg in hexapod.legs} and set(data["legs"]["leg1"]) == {
        "stroke",
        "velocity",
        "acceleration",
        "angle_x",
        "angle_y",
    }
    completed = run(*path, "--csv", str(tmp_path / "legs.csv"))
    assert completed.returncode == 0, completed.stderr
    table = np.genfromtxt(tmp_path / "legs.csv", delimiter=",", names=True)
    assert table["leg3_stroke_m"].max() == pytest.approx(data["legs"]["leg3"]["stroke"]["max"], rel=1e-12)
    assert table["leg5_angle_y_rad"].min() == pytest.approx(data["legs"]["leg5"]["angle_y"]["min"], rel=1e-12)
    for argv, name in (
        (["--machine", "hexapod"], "--ellipse"),
        (["--normal", "0,1,0"], "--normal"),
        (["--machine", "hexapod", "--ellipse", "a=1e-3,b=1e-3", "--tilt", "1"], "--tilt"),
        (["--machine", "hexapod", "--ellipse", "a=0.03,b=0.01"], "stroke"),
    ):
        completed = run("kinematics", *argv)
        assert completed.returncode == 2 and name in completed.stderr and "Traceback" not in completed.stderr, argv
    with pytest.raises(HardwareLimitError):
        SpatialInverseKinematics(hexapod).solve(
            PlatformMotion.spatial_ellipse(0.03, 0.01, frequency=16.0, centre=(0, 0, hexapod.geometry.pivot_height))
        )


def test_the_attitudes_are_pinocchios_exponential_map():
    """Rodrigues' formula for every pose at once against Pinocchio's exp3, pose by pose: to 2e-15 from
    1e-7 rad (the series) to 3 rad."""
    import pinocchio as pin

    from pneuvib.machine.spatial_layout import attitudes

    rng = np.random.default_rng(3)
    for scale in (1e-7, 5e-5, 1e-3, 0.1, 3.0):
        vectors = rng.normal(size=(50, 3)) * scale
        ours = attitudes(np.hstack([np.zeros((50, 3)), vectors]))
        assert np.max(np.abs(ours - np.array([pin.exp3(vector) for vector in vectors]))) < 2e-15
