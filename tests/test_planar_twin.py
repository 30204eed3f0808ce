"""The reference machine written as a spatial one with its lateral direction held (``--machine
planar-twin``) gives the planar machine's results through every command.

The twin runs through the other half of every mobility-specific piece: the spatial machine file,
its URDF (universal-prismatic-spherical legs, the platform on a chain of two slides and a hinge),
its Pinocchio model and the spatial chart with y, rx and rz held. Above the chart the code is one.
So each command's JSON is compared key by key with the planar machine's, to 1e-9 of the figure or
of the largest figure beside it (a mean that is round-off of an amplitude passes), measured below
1e-11 but for the time route. The twin's third coordinate is ry = −tilt (a turn about +y), and
its legs' universal joints have a second angle, so those keys are read under their planar names.
"""

from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

from command_line import run
from pneuvib.machine import load_machine
from pneuvib.machine.machine_file import shipped_machine_path
from pneuvib.machine.spatial_machine import spatial_twin_data

TOLERANCE = 1e-9
SKIPPED = {  # the solvers' own paths: round-off decides them, not the machine (IPOPT may stop at its acceptable level)
    "wall_s",
    "engine_wall_s",
    "collocation_residual",
    "constraint_violation",
    "kkt_residual",
    "iterations",
    "newton_iterations",
    "status",
    "success",
}
STARTS = "start"  # keys of the design problems' start (the linear screen's best): candidates tie on its score, and
# round-off picks one (the symmetric machine's ±Δφ); both reach the one optimum, which is compared
RENAMED = {"ry": "tilt", "tilt_y": "tilt", "angle_x": "angle"}  # the twin's key → the planar one
TWIN_ONLY = {"angle_y", "tilt_y"}  # the universal joint's second angle (0 here); the pose's own key beside "tilt"


def compare(reference, twin, path="", scale=0.0, worst=None):
    """Every figure of ``reference`` in ``twin`` to TOLERANCE of itself or of ``scale`` (the largest
    figure beside it); returns the worst difference met, relative to that size."""
    worst = [0.0] if worst is None else worst
    if isinstance(reference, dict):
        assert isinstance(twin, dict), path
        twin = {RENAMED.get(key, key): value for key, value in twin.items() if not (key in TWIN_ONLY and RENAMED.get(key, key) in twin)}
        assert set(reference) <= set(twin), f"{path}: {sorted(set(reference) - set(twin))}"
        beside = max([abs(v) for v in reference.values() if isinstance(v, (int, float)) and not isinstance(v, bool)] or [0.0])
        for key, value in reference.items():
            if key not in SKIPPED and not key.startswith(STARTS):
                compare(value, twin[key], f"{path}.{key}", beside, worst)
    elif isinstance(reference, list):
        assert isinstance(twin, list) and len(twin) == len(reference), path
        beside = max([abs(v) for v in reference if isinstance(v, (int, float)) and not isinstance(v, bool)] or [0.0])
        for i, (a, b) in enumerate(zip(reference, twin)):
            compare(a, b, f"{path}[{i}]", beside, worst)
    elif isinstance(reference, (int, float)) and not isinstance(reference, bool):
        a, b = (abs(reference), abs(twin)) if path.endswith(".peak") else (reference, twin)  # a zero-mean wave's peak: either sign
        if math.isnan(a):
            assert math.isnan(b), f"{path}: NaN against {twin}"
            return worst[0]
        assert abs(a - b) <= TOLERANCE * max(abs(a), scale), f"{path}: {reference} against {twin}"
        if max(abs(a), scale) > 0.0:
            worst[0] = max(worst[0], abs(a - b) / max(abs(a), scale))
    else:
        assert reference == twin, f"{path}: {reference!r} against {twin!r}"
    return worst[0]


def both(*argv) -> tuple[dict, dict]:
    """The JSON of ``pneuvib ARGV --json`` on the reference machine and on its twin."""
    found = []
    for machine in ("reference", "planar-twin"):
        completed = run(*argv, "--machine", machine, "--json")
        assert completed.returncode == 0, completed.stderr
        found.append(json.loads(completed.stdout))
    return tuple(found)


def test_the_shipped_twin_is_the_reference_machine_written_as_a_spatial_one():
    """reference_planar_twin.toml is what spatial_twin_data() makes of reference_machine.toml (a
    generated file kept up to date)."""
    shipped = tomllib.loads(shipped_machine_path("planar-twin").read_text(encoding="utf-8"))
    reference = tomllib.loads(shipped_machine_path("reference").read_text(encoding="utf-8"))
    assert shipped == spatial_twin_data(reference), "regenerate pneuvib/machine/reference_planar_twin.toml from spatial_twin_data()"
    twin = load_machine("planar-twin")
    assert twin.held == ("y", "rx", "rz") and twin.free_coordinates == (0, 2, 4)


@pytest.mark.parametrize(
    "argv",
    [
        ("simulate", "--method", "periodic"),
        ("simulate", "--method", "linear"),
        ("pneumatics",),
        ("convey", "--points", "7", "--placements", "4"),
        ("screen", "--feed", "gravel", "--points", "7", "--placements", "4"),
        ("screen", "--feed", "gravel", "--points", "5", "--placements", "2", "--loaded"),
        ("optimize", "--problem", "target"),
    ],
    ids=lambda argv: " ".join(argv),
)
def test_every_figure_is_the_planar_machines(argv):
    reference, twin = both(*argv)
    assert compare(reference, twin) < TOLERANCE


def test_the_time_route_through_the_twins_own_full_chain():
    """The time route integrates each machine's own full chain (Pinocchio's constraint dynamics):
    a planar joint and revolute-prismatic legs against a chain of three joints and universal legs,
    so the two integration errors differ: to 1e-6 (measured 3e-7 on the ellipse)."""
    reference, twin = both("simulate", "--method", "time")
    for key in ("a", "b", "xa", "za", "phase_x", "phase_z"):
        assert twin["ellipse"][key] == pytest.approx(reference["ellipse"][key], rel=1e-6)


def test_modes_in_the_twins_coordinates():
    """The twin's coordinates are (x, z, ry) with ry = −tilt: its matrices are S M S and its mode
    shapes ±S φ with S = diag(1, 1, −1); frequencies and damping as they are."""
    reference, twin = both("modes")
    flip = np.diag([1.0, 1.0, -1.0])
    for key in ("mass_matrix", "stiffness_matrix", "damping_matrix"):
        expected = flip @ np.array(reference[key]) @ flip
        assert np.allclose(twin[key], expected, rtol=0.0, atol=TOLERANCE * np.abs(expected).max())
    for key in ("frequencies_hz", "damping_ratios", "stable", "regime", "drive_frequency_hz"):
        compare(reference[key], twin[key])
    for ours, theirs in zip(reference["modes"], twin["modes"]):
        assert theirs["frequency_hz"] == pytest.approx(ours["frequency_hz"], rel=TOLERANCE)
        assert theirs["damping_ratio"] == pytest.approx(ours["damping_ratio"], rel=TOLERANCE)
        shape, twin_shape = (
            np.array([ours["shape"][k] for k in ("x", "z", "tilt")]),
            np.array([theirs["shape"][k] for k in ("x", "z", "ry")]),
        )
        sign = math.copysign(1.0, float(twin_shape @ flip @ shape))
        assert np.allclose(twin_shape, sign * flip @ shape, rtol=0.0, atol=TOLERANCE)


def test_the_legs_kinematics_of_the_twin():
    """Strokes, rates and accelerations as the planar legs'; a leg in its own x–z plane turns its
    universal joint about its first axis (along ±y) by the planar pivot's angle, its second not at all."""
    reference, twin = both("kinematics")
    for name, leg in reference["legs"].items():
        theirs = twin["legs"][name]
        for key in ("stroke", "velocity", "acceleration"):
            assert compare(leg[key], theirs[key]) < TOLERANCE
        assert max(abs(theirs["angle_y"]["min"]), abs(theirs["angle_y"]["max"])) < 1e-12
        planar, universal = leg["angle"], theirs["angle_x"]
        assert abs(planar["max"] - planar["min"]) == pytest.approx(abs(universal["max"] - universal["min"]), rel=1e-9)


def test_a_pose_of_the_twin_is_charged_as_the_planar_one():
    completed = [
        run("pneumatics", "--machine", m, "--pose", pose, "--json")
        for m, pose in (("reference", "tilt=0.3deg"), ("planar-twin", "tilt_y=-0.3deg"))
    ]
    assert all(c.returncode == 0 for c in completed), [c.stderr for c in completed]
    reference, twin = (json.loads(c.stdout) for c in completed)
    assert compare(reference["legs"], twin["legs"]) < TOLERANCE
    assert twin["pose"]["tilt"] == pytest.approx(reference["pose"]["tilt"], rel=TOLERANCE)


def test_the_twins_held_coordinates_refuse_a_motion_that_moves_them():
    completed = run("kinematics", "--machine", "planar-twin", "--normal", "0,0,1")
    assert completed.returncode == 2 and "moves y" in completed.stderr and "Traceback" not in completed.stderr


@pytest.mark.parametrize("method", ["linear", "periodic"])
def test_a_sweeps_rows_are_the_planar_machines(method):
    """The sweep's evaluator (what each Dask worker runs) on a grid of k and F0, row by row; a
    foundation load's peak is the sample of largest magnitude, either sign for a zero-mean wave."""
    from pneuvib.machine.machine_file import machine_data
    from pneuvib.sweep.design_evaluation import evaluate_designs

    points = [(f"{k}-{f}", {"supports.stiffness": k, "drive.force_amplitude": f}) for k in (7e4, 1.3e5) for f in (500.0, 800.0)]
    options = {} if method == "linear" else {"harmonics": None}
    reference, twin = (evaluate_designs(points, machine_data(name), method, options).to_pylist() for name in ("reference", "planar-twin"))
    for ours, theirs in zip(reference, twin):
        ours, theirs = ({k: (abs(v) if k.endswith("_peak") else v) for k, v in row.items()} for row in (ours, theirs))
        assert compare(ours, theirs) < TOLERANCE


def test_the_convey_design_problem_is_the_planar_machines():
    reference, twin = both("optimize", "--problem", "convey", "--points", "7", "--placements", "8")
    assert compare(reference, twin) < TOLERANCE


def test_the_dem_cells_of_the_twin_are_the_planar_machines():
    """LIGGGHTS is deterministic on one input: the twin's deck moves as the planar one's, so its
    cells are the same runs. (Skipped where LIGGGHTS is not installed, as in tests/test_dem.py.)"""
    import shutil

    if shutil.which("liggghts") is None:
        pytest.skip("LIGGGHTS is not installed (apt-get install liggghts)")
    reference, twin = both("dem", "--particles", "40", "--duration", "0.1", "--points", "2")
    assert compare(reference, twin) < TOLERANCE


@pytest.mark.parametrize("held", [("rx", "rz"), ("rx", "ry", "rz"), ("y", "rx", "rz")])
def test_a_held_chart_is_the_free_chart_restricted(held):
    """The hexapod with coordinates held: its reduced inverse dynamics at any state is the free
    hexapod's at the same world state, rows and columns of the free coordinates only (the held ones
    at the reference pose, at rest): r_held(y, ẏ, ÿ) = Sᵀ r(ref + S y, S ẏ, S ÿ), to 1e-9 of the
    force (measured 1e-16). Its own URDF (a chain of slides and a hinge) and chart give it."""
    from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
    from pneuvib.machine.design_parameters import nominal_vector

    free_machine = load_machine("hexapod")
    machine = free_machine.with_overrides({"held": list(held)})
    free, restricted = ReducedMachineDynamics(free_machine), ReducedMachineDynamics(machine)
    select = np.eye(6)[:, list(machine.free_coordinates)]
    assert restricted.coordinates == select.shape[1] and np.allclose(restricted.reference_pose, select.T @ free.reference_pose)
    rng = np.random.default_rng(3)
    p = nominal_vector(machine)
    for t in (0.0, 0.011):
        pose = restricted.reference_pose + rng.normal(scale=2e-3, size=select.shape[1])
        rate, acceleration = rng.normal(scale=0.1, size=select.shape[1]), rng.normal(scale=5.0, size=select.shape[1])
        world = free.reference_pose + select @ (pose - restricted.reference_pose)
        ours = np.asarray(restricted.inverse_dynamics(np.r_[pose, rate], acceleration, t, p)[0]).ravel()
        theirs = select.T @ np.asarray(free.inverse_dynamics(np.r_[world, select @ rate], select @ acceleration, t, p)[0]).ravel()
        assert np.max(np.abs(ours - theirs)) < TOLERANCE * np.max(np.abs(theirs))


@pytest.mark.parametrize(
    "machine, held, says",
    [
        ("hexapod", '["x"]', "x and z stay free"),  # the CM's ellipse is in the x-z plane
        ("hexapod", '["rx"]', "at least two of the turns"),  # a held platform turns about one axis at most
        ("hexapod", '["q"]', "names from"),
        ("reference", '["y"]', "unknown key 'held'"),  # a planar machine holds them already
    ],
)
def test_held_coordinates_that_are_not_allowed_exit_2(machine, held, says):
    completed = run("simulate", "--machine", machine, "--set", f"held={held}", "--method", "linear")
    assert completed.returncode == 2 and says in completed.stderr and "Traceback" not in completed.stderr, completed.stderr


def test_a_held_turn_reads_zero_per_world_axis():
    """With rx and rz held the hexapod turns about y alone: simulate's rotation (amplitude, phase
    and mean, per world axis) is zero about x and z, and its y is the chart's ry's."""
    completed = run("simulate", "--machine", "hexapod", "--set", 'held=["rx", "rz"]', "--method", "linear", "--json")
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    amplitude, mean = data["rotation"]["amplitude"], data["mean"]["rotation"]
    assert amplitude[0] == amplitude[2] == mean[0] == mean[2] == 0.0 and amplitude[1] > 0.0
    assert mean[1] == pytest.approx(-data["mean"]["tilt"], rel=1e-12)  # ry = −tilt
