"""A spatial machine's reduced dynamics in six coordinates (#16): the closed-form chart against
Pinocchio's own kinematics, the compiled dynamics' modes and steady state against an independent
6-DOF rigid-platform model on massless spring-damper legs, the reduced time simulation against the
full chain's, and the routes the CLI gives."""

from __future__ import annotations

import json
import math

import casadi
import numpy as np
import pinocchio as pin
import pytest

from pneuvib.ellipse import Ellipse
from pneuvib.machine import load_machine
from pneuvib.model.assembly import closure_jacobian, closure_violation
from pneuvib.model.spatial_machine_model import SpatialMachineModel
from pneuvib.model.spatial_pose_chart import SpatialPoseChart, quaternion, rotation_matrix
from pneuvib.simulation import SimulationSettings
from pneuvib.linear import LinearModel
from pneuvib.steady_state.time_domain import simulate_machine
from pneuvib.steady_state.methods import steady_state_of
from spatial_platform_model import SpatialPlatformModel
from test_cli import run
from test_spatial_machine import EXAMPLE

MASSLESS_LEGS = ["leg_masses.cylinder=1e-6", "leg_masses.piston=1e-6"]
REDUCED = SimulationSettings(integrator="reduced")


@pytest.fixture(scope="module")
def massless():
    return load_machine(EXAMPLE, MASSLESS_LEGS)


def test_the_spatial_chart_is_pinoccios_kinematics():
    """Rodrigues' series against pin.exp3, and at random poses: every loop closed, the pose read
    back by Pinocchio, Q against central differences of q(y) in Pinocchio's tangent space (pin.difference),
    and v = Q ẏ keeping the loops closed."""
    r = casadi.SX.sym("r", 3)
    series = casadi.Function("series", [r], [rotation_matrix(r), quaternion(r)])
    machine_model = SpatialMachineModel(load_machine(EXAMPLE))
    chart, data, rng = SpatialPoseChart(machine_model), machine_model.model.createData(), np.random.default_rng(11)
    reference = np.r_[machine_model.layout.platform_origin_in_world, np.zeros(3)]
    for vector in [np.zeros(3), *rng.uniform(-0.9, 0.9, (5, 3))]:
        matrix, coefficients = (np.array(value) for value in series(vector))
        assert np.max(np.abs(matrix - pin.exp3(vector))) < 1e-15
        assert np.max(np.abs(coefficients.ravel() - pin.Quaternion(pin.exp3(vector)).coeffs())) < 1e-15
    for _ in range(5):
        pose, rate = reference + rng.uniform(-1, 1, 6) * [5e-3, 5e-3, 5e-3, 0.05, 0.05, 0.05], rng.normal(size=6)
        q, v = (value[0] for value in chart.states(pose[None], rate[None]))
        assert np.max(np.abs(closure_violation(machine_model.chain, data, q))) < 1e-14
        assert np.max(np.abs(closure_jacobian(machine_model.chain, data, q) @ v)) < 1e-12
        assert np.allclose(machine_model.platform_poses(q)[0], pose, rtol=0, atol=1e-14)
        numeric = np.column_stack(
            [
                pin.difference(
                    machine_model.model,
                    chart.states((pose - step)[None], rate[None])[0][0],
                    chart.states((pose + step)[None], rate[None])[0][0],
                )
                / 2e-6
                for step in 1e-6 * np.eye(6)
            ]
        )
        assert np.allclose(chart.tangent(pose), numeric, rtol=0, atol=1e-8)


def test_modes_against_the_independent_six_dof_model(massless):
    """The issue's check: natural frequencies within 0.5 % (measured 1e-7)."""
    ours = LinearModel(massless).modes().frequencies
    assert np.allclose(ours, SpatialPlatformModel(massless).natural_frequencies(), rtol=1e-5)


def test_steady_state_against_the_independent_six_dof_model(massless):
    """The issue's check: the CM's amplitudes and phases within 0.5 % (measured 3e-7 for the reduced
    time simulation and the periodic orbit; the linear model's own nonlinearity error, 3e-5, for the
    linear steady state)."""
    expected = SpatialPlatformModel(massless).steady_harmonics(periods=40)
    reduced = simulate_machine(massless, REDUCED, tolerance=1e-8)
    periodic = steady_state_of(massless, "periodic")
    linear = steady_state_of(massless, "linear")
    for result, tolerance in ((reduced, 1e-5), (periodic, 1e-5), (linear, 3e-4)):
        assert np.allclose(result.cm_amplitude, np.abs(expected), rtol=tolerance)
        assert np.allclose(result.cm_phase, np.angle(expected), rtol=0, atol=tolerance)
    assert reduced.a >= reduced.b > 0.1 * reduced.a and np.linalg.norm(reduced.normal) == pytest.approx(1.0)


def test_the_hexapods_periodic_orbit_is_its_reduced_time_simulation():
    """The one collocation on the hexapod (six coordinates, gas springs): its closures exact and its
    harmonics the reduced time simulation's (CVODES, an independent integration of the same
    compiled dynamics, to 1e-9)."""
    hexapod = load_machine("hexapod")
    periodic, reduced = steady_state_of(hexapod, "periodic"), simulate_machine(hexapod, REDUCED, tolerance=1e-9)
    model = SpatialMachineModel(hexapod)
    q, _ = SpatialPoseChart(model).states(periodic.period.poses, np.zeros((7, 6)))
    data = model.chain.model.createData()
    assert max(np.max(np.abs(closure_violation(model.chain, data, c))) for c in q) < 1e-13
    assert np.allclose(periodic.cm_amplitude, reduced.cm_amplitude, rtol=1e-6)
    assert np.allclose(periodic.rotation_amplitude, reduced.rotation_amplitude, rtol=1e-6)


def test_the_reduced_time_simulation_is_the_full_chains():
    """With the legs' real masses (the full chain's RK4 at 64 steps a period, 1e-6 tolerance)."""
    machine = load_machine(EXAMPLE)
    full = simulate_machine(machine)
    reduced = simulate_machine(machine, REDUCED)
    assert np.allclose(reduced.cm_amplitude, full.cm_amplitude, rtol=3e-5)
    assert np.allclose(reduced.rotation_amplitude, full.rotation_amplitude, rtol=3e-5)
    assert np.allclose(reduced.cm_phase, full.cm_phase, rtol=0, atol=3e-5)
    assert reduced.max_constraint_violation < 1e-12 and full.max_constraint_violation < 1e-8


def test_the_hexapods_chamber_drive_on_the_compiled_route_is_the_full_chains():
    """The valve-fed chamber drive in six coordinates: the reduced time simulation (CVODES, BDF, the
    chambers' pressures among its states) against the full chain's (the same law on Pinocchio's
    constraint dynamics, RK4 at 512 steps a period): measured 8.6e-7 (3.7e-5 at 128 steps, 7.5e-6 at
    256: the full chain's step error, falling as h⁴)."""
    machine = load_machine("hexapod", {"drive.model": "chamber"})
    reduced = simulate_machine(machine, SimulationSettings(integrator="reduced", steps_per_period=64))
    full = simulate_machine(machine, SimulationSettings(steps_per_period=512))
    assert reduced.trajectory.auxiliary.shape[1] == 2
    assert np.allclose(reduced.cm_amplitude, full.cm_amplitude, rtol=1e-5)
    assert np.allclose(reduced.rotation_amplitude, full.rotation_amplitude, rtol=1e-5)


def test_the_spatial_routes_of_the_cli():
    outputs = {}
    for argv in (["--method", "linear"], ["--integrator", "reduced"]):
        completed = run("simulate", "--machine", str(EXAMPLE), "--json", *argv)
        assert completed.returncode == 0, completed.stderr
        outputs[argv[1]] = json.loads(completed.stdout)
    linear, reduced = outputs["linear"], outputs["reduced"]
    assert linear["method"] == "linear" and linear["periods"] is None and set(linear) >= {"cm", "rotation", "ellipse", "mean", "wall_s"}
    assert np.allclose(linear["cm"]["amplitude"], reduced["cm"]["amplitude"], rtol=1e-3)
    assert all(math.isclose(a, b, abs_tol=1e-3) for a, b in zip(linear["cm"]["phase"], reduced["cm"]["phase"]))
    completed = run("simulate", "--machine", str(EXAMPLE), "--method", "periodic", "--json")
    assert completed.returncode == 0, completed.stderr
    periodic = json.loads(completed.stdout)
    assert periodic["method"] == "periodic" and np.allclose(periodic["cm"]["amplitude"], reduced["cm"]["amplitude"], rtol=1e-4)
    # every planar key, top level, ellipse and mean, with the 3-D ones beside them; the in-plane ellipse is the CM's x, z harmonics
    for method, spatial in (("linear", linear), ("periodic", periodic), ("time", reduced)):
        completed = run("simulate", "--method", method, "--json")
        assert completed.returncode == 0, completed.stderr
        planar = json.loads(completed.stdout)
        assert set(planar) - {"method_note"} <= set(spatial), (method, set(planar) - set(spatial))
        assert set(planar["ellipse"]) <= set(spatial["ellipse"]) and set(planar["mean"]) <= set(spatial["mean"]), method
        expected = Ellipse.from_harmonics(
            spatial["cm"]["amplitude"][0], spatial["cm"]["phase"][0], spatial["cm"]["amplitude"][2], spatial["cm"]["phase"][2]
        )
        assert spatial["ellipse"]["alpha_deg"] == pytest.approx(expected.alpha_deg, abs=1e-9)
        assert spatial["ellipse"]["xa"] == spatial["cm"]["amplitude"][0] and spatial["ellipse"]["za"] == spatial["cm"]["amplitude"][2]


def test_the_shipped_hexapod_is_its_search_result_and_meets_what_it_says():
    """reference_hexapod.toml is, but for its pivots, what hexapod_structure() gives (a generated
    file kept up to date), and by the full linear model its pivots meet the aims its header says they
    meet, miss the two it says they miss, keep 10 % from the drive's frequency, and move in 3-D. (The
    pivots themselves came from the seeded layout search, whose Powell refinement differs between
    processors in round-off: they are checked by their figures, not against a rerun.)"""
    import tomllib

    from pneuvib.machine.machine_file import machine_from_dict, shipped_machine_path
    from pneuvib.optimisation.spatial_layout_search import check_layout, hexapod_structure

    shipped = tomllib.loads(shipped_machine_path("hexapod").read_text(encoding="utf-8"))
    structure = hexapod_structure()
    without_pivots = [{k: v for k, v in leg.items() if k not in ("base", "platform")} for leg in shipped["legs"]]
    assert without_pivots == [{k: v for k, v in leg.items() if k not in ("base", "platform")} for leg in structure["legs"]]
    assert {k: v for k, v in shipped.items() if k != "legs"} == {k: v for k, v in structure.items() if k != "legs"}, (
        "regenerate pneuvib/machine/reference_hexapod.toml from reference_hexapod_data()"
    )
    machine = machine_from_dict(shipped)
    candidate = check_layout(machine)
    assert set(candidate.misses) == {"frequency", "tilt"}
    assert candidate.condition <= 15 and candidate.offset <= 2e-3 and candidate.stroke <= 12.5e-3 and candidate.lateral > 1.0
    assert np.min(np.abs(candidate.frequencies / 16.0 - 1.0)) >= 0.10
    assert load_machine("hexapod").legs == machine.legs  # --machine hexapod


def test_singular_layouts_and_bad_search_input_exit_2(reference_machine, tmp_path):
    import tomli_w

    from pneuvib.exceptions import InputError
    from pneuvib.optimisation.spatial_layout_search import search_layouts
    from test_spatial_machine import spatial_twin

    twin = tmp_path / "twin.toml"
    twin.write_text(tomli_w.dumps(spatial_twin(reference_machine)), encoding="utf-8")
    for command in ("simulate", "modes"):
        completed = run(command, "--machine", str(twin))
        assert completed.returncode == 2 and "legs" in completed.stderr and "(y +1.000)" in completed.stderr, completed.stderr
    example = load_machine(EXAMPLE)
    for options, name in (({"samples": 0}, "samples"), ({"inclination": (60.0, 30.0)}, "inclination"), ({"margin": 1.0}, "margin")):
        with pytest.raises(InputError) as error:
            search_layouts(example, **options)
        assert error.value.key == name


def test_the_spatial_feasibility_report(tmp_path):
    """On the hexapod's steady state: the strokes are the chart's slide coordinates over the last
    period, the clearance the lowest underside corner by hand (Rodrigues' formula written in the
    test model), the resonance margin the modes' own, and the 2 F0 = 1300 N the 6 bar supply cannot
    give on Ø40; at F0 = 300 N every item is within its limit. The CLI reports it and --strict refuses."""
    from pneuvib.feasibility.feasibility_report import feasibility_report
    from spatial_platform_model import _rotation

    machine = load_machine("hexapod")
    steady = simulate_machine(machine, REDUCED)
    poses = steady.period_poses()
    report = feasibility_report(machine, steady.period)
    assert [check.name for check in report.checks] == [
        "strokes",
        "actuator_force",
        "clearance",
        "leg_geometry",
        "resonance",
        "foundation_loads",
    ]
    assert [check.name for check in report.violations] == ["actuator_force"]
    machine_model = SpatialMachineModel(machine)
    q = steady.trajectory.q[-65:-1]
    slides = np.array([leg.slide_q for leg in machine_model.legs])
    for i, leg in enumerate(machine.legs):
        figures = report.check("strokes").details["legs"][leg.name]
        assert figures["min"] == pytest.approx(q[:, slides[i]].min(), abs=1e-12) and figures["max"] == pytest.approx(
            q[:, slides[i]].max(), abs=1e-12
        )
    plate = machine.platform
    corners = [(sx * plate.length / 2, sy * plate.width / 2, -plate.thickness / 2) for sx in (-1, 1) for sy in (-1, 1)]
    lowest = min(pose[2] + (_rotation(pose[3:]) @ corner)[2] for pose in poses for corner in corners)
    assert report.check("clearance").value == pytest.approx(lowest, abs=1e-12)
    frequencies = LinearModel(machine).modes().frequencies
    assert report.check("resonance").value == pytest.approx(np.min(np.abs(frequencies - 16.0) / frequencies), rel=1e-9)
    assert feasibility_report(load_machine("hexapod", {"drive.force_amplitude": 300.0}), steady.period).ok
    completed = run("simulate", "--machine", "hexapod", "--method", "linear", "--json", "--plot", str(tmp_path / "cm.png"))
    assert completed.returncode == 0 and set(json.loads(completed.stdout)["feasibility"]["items"]) == {
        check.name for check in report.checks
    }
    assert (tmp_path / "cm.png").stat().st_size > 10_000  # the CM path in the three planes and the rotation over a period
    completed = run("simulate", "--machine", "hexapod", "--method", "linear", "--strict")
    assert completed.returncode == 2 and "actuator_force" in completed.stderr and "Traceback" not in completed.stderr


def test_the_spatial_foundation_loads_by_hand(massless):
    """With massless legs the foundation carries the platform's inertia and weight: −m (r̈ − g), whose
    first harmonics are m ω² times the CM's amplitudes; about the world origin its mean moment is
    r̄ × m g (the momentum's rate averages to nothing over a period); with the legs' masses the mean
    vertical load is the whole machine's weight."""
    from pneuvib.feasibility.feasibility_report import foundation_loads

    steady = steady_state_of(massless, "periodic")
    loads = foundation_loads(massless, steady.period).details
    mass, omega, gravity = massless.platform.mass + 12e-6, massless.drive.angular_frequency, 9.81
    for axis, name in enumerate(("force_x", "force_y", "force_z")):
        assert loads[name]["amplitude"] == pytest.approx(mass * omega**2 * steady.cm_amplitude[axis], rel=3e-6)  # the legs' 1e-6 kg: 4e-7
    assert loads["force_z"]["mean"] == pytest.approx(-mass * gravity, rel=1e-12)
    legs = 12e-6 * gravity * 0.45  # [N m] at most, the legs' weight off the origin (measured 1.6e-6)
    assert loads["moment_x"]["mean"] == pytest.approx(-mass * gravity * steady.mean_pose[1], abs=legs)
    assert loads["moment_y"]["mean"] == pytest.approx(mass * gravity * steady.mean_pose[0], abs=legs)
    machine = load_machine("hexapod")
    weight = (machine.platform.mass + len(machine.legs) * (machine.leg_masses.cylinder + machine.leg_masses.piston)) * gravity
    assert foundation_loads(machine, steady_state_of(machine, "linear").period).details["force_z"]["mean"] == pytest.approx(
        -weight, rel=1e-12
    )


def test_the_spatial_modes_are_the_planar_modes_type_with_damped_modes():
    """One Modes for both mobilities: the hexapod's damped modes are the eigenvalues of the state
    matrix built here from the reported M, K, C (measured to round-off; asserted 1e-6, the JSON's
    rounding of the matrices), and its modes JSON carries every planar key."""
    import json

    from command_line import run

    completed = run("modes", "--machine", "hexapod", "--json")
    assert completed.returncode == 0, completed.stderr
    spatial = json.loads(completed.stdout)
    planar = json.loads(run("modes", "--json").stdout)
    assert set(planar) <= set(spatial) and spatial["stable"] is True and len(spatial["modes"]) == 6
    mass, stiffness, damping = (np.array(spatial[key]) for key in ("mass_matrix", "stiffness_matrix", "damping_matrix"))
    inverse = np.linalg.inv(mass)
    eigenvalues = np.linalg.eigvals(np.block([[np.zeros((6, 6)), np.eye(6)], [-inverse @ stiffness, -inverse @ damping]]))
    reported = sorted(mode["eigenvalue"]["real"] for mode in spatial["damped_modes"])
    assert np.allclose(reported, sorted(eigenvalues.real[eigenvalues.imag >= 0]), rtol=1e-6)
