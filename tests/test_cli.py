"""The command line: JSON shape, summaries, and bad input (exit 2, no traceback)."""

from __future__ import annotations

import json

import pytest

from command_line import run, run_process  # noqa: F401 - run is imported from here by the other tests
from pneuvib.cli.main import main


def test_simulate_json_and_plot(tmp_path, capsys):
    plot = tmp_path / "cm.png"
    assert main(["simulate", "--json", "--plot", str(plot)]) == 0
    result = json.loads(capsys.readouterr().out)
    assert set(result) >= {"ellipse", "mean", "periods", "max_constraint_violation", "wall_s"}
    assert result["method"] == "time"
    assert set(result["mean"]) == {"x", "z", "tilt"} and abs(result["mean"]["tilt"]) < 1e-4  # level but for the rocking's second order
    assert result["ellipse"]["a"] >= result["ellipse"]["b"] > 0
    assert 0.2 < result["mean"]["z"] < 0.3  # world z-up: the platform rides near its pivot height
    assert plot.stat().st_size > 10_000 and not list(tmp_path.glob(".*"))


def test_simulate_summary(capsys):
    assert main(["simulate", "--set", "drive.force_amplitude=845"]) == 0
    out = capsys.readouterr().out
    assert "z up" in out and "x-z plane" in out
    assert "ellipse" in out and "alpha1" in out and "drive.force_amplitude=845" in out


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["simulate", "--set", "supports.stiffness=-1"], "supports.stiffness"),
        (["simulate", "--set", "supports.stifness=1"], "supports.stiffness"),
        (["simulate", "--set", "leg_masses.piston"], "KEY=VALUE"),
        (["simulate", "--machine", "/nonexistent/machine.toml"], "/nonexistent/machine.toml"),
        (["simulate", "--periods", "x"], "invalid int value"),
        (["simulate", "--plot", "/nonexistent/dir/cm.png"], "does not exist"),
        (["simulate", "--steps-per-period", "4"], "--steps-per-period"),
        (["simulate", "--steps-per-period", "8"], "7.5 %"),  # 8 was accepted, with a 7.5 % error in xa
        (["simulate", "--periods", "1"], "--periods"),
        (["simulate", "--method", "linear", "--tolerance", "1e-3"], "--tolerance"),
        (["simulate", "--method", "periodic", "--steps-per-period", "32"], "--steps-per-period"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_input_exits_2_without_traceback(argv, fragment):
    completed = run(*argv)
    assert completed.returncode == 2, completed.stderr
    assert fragment in completed.stderr
    assert "Traceback" not in completed.stderr


def test_a_failed_computation_exits_1_and_bad_input_2_in_a_new_process():
    """The one subprocess check of the exit codes (the rest run in-process through main): no
    traceback, one line; a computation that fails (no steady state in 2 periods) exits 1, bad input 2."""
    failed = run_process("simulate", "--periods", "2")
    assert failed.returncode == 1 and "no steady state" in failed.stderr, failed.stderr
    bad = run_process("simulate", "--set", "supports.stiffness=-1")
    assert bad.returncode == 2 and "supports.stiffness" in bad.stderr
    for completed in (failed, bad):
        assert "Traceback" not in completed.stderr and len(completed.stderr.strip().splitlines()) == 1, completed.stderr


def test_urdf_command_writes_the_file(tmp_path):
    out = tmp_path / "machine.urdf"
    assert main(["urdf", "--set", "legs.leg1.bore=0.03", "--out", str(out)]) == 0
    text = out.read_text()
    assert "drake:ball_constraint" in text and 'radius="0.015"' in text


def test_few_steps_per_period_warn_with_the_error_they_leave():
    completed = run("simulate", "--steps-per-period", "16", "--json")
    assert completed.returncode == 0
    assert "warning: --steps-per-period 16" in completed.stderr and "%" in completed.stderr


def test_a_tolerance_below_the_floor_stops_early_and_points_to_the_periodic_method():
    completed = run("simulate", "--tolerance", "1e-10")
    assert completed.returncode == 1 and "Traceback" not in completed.stderr
    assert "floor" in completed.stderr and "--method periodic" in completed.stderr
    periods = int(completed.stderr.split("after ")[1].split(" periods")[0])
    assert periods < 60  # not the 200 it ran before


def test_values_that_look_like_options_are_accepted():
    completed = run("pneumatics", "--strokes", "-0.01:0.01:5", "--json")
    assert completed.returncode == 0, completed.stderr
    assert json.loads(completed.stdout)["legs"]["leg1"]["force_stroke"]["stroke"][0] == -0.01


def test_urdf_default_path_outside_the_repository(tmp_path):
    completed = run_process("urdf", cwd=tmp_path)
    assert completed.returncode == 0, completed.stderr
    assert "drake:ball_constraint" in (tmp_path / "urdf" / "pneuvib_planar.urdf").read_text()
