"""What a new user met: help that crashed, outputs refused only after the work, unstable machines
reported as fine, failures blamed on the wrong cause, unit mistakes, stale messages and gaps.

Each check runs the command line in this process (tests/command_line.py); the physics behind the
verdicts (growth rates, decay rates) is checked against the state matrix built here from the
mass, stiffness and damping matrices that ``pneuvib modes --json`` reports.
"""

from __future__ import annotations

import json
import re
import warnings

import numpy as np
import pytest

from command_line import run
from pneuvib.cli.main import COMMAND_MODULES, build_parser


def subcommands():
    parser = build_parser()
    (action,) = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    return sorted(action.choices)


def test_every_subcommand_has_help_that_names_the_exit_codes():
    names = subcommands()
    assert {*COMMAND_MODULES, "sweep-plot"} <= set(names)
    for name in names:
        completed = run(name, "--help")
        assert completed.returncode == 0, (name, completed.stderr)
        assert "exit codes" in completed.stdout and "130" in completed.stdout, name
    assert run("--help").returncode == 0
    version = run("--version")
    assert version.returncode == 0 and version.stdout.startswith("pneuvib ")


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["simulate", "--plot", "out"], "is not one of .png"),
        (["kinematics", "--plot", "out2"], "is not one of .png"),
        (["convey", "--plot", "deck.txt"], "is not one of .png"),
        (["pneumatics", "--plot", "p"], "is not one of .png"),
        (["sweep-plot", "somewhere", "--x", "a", "--y", "b", "--out", "noext"], "is not one of .png"),
        (["simulate", "--plot", "/nonexistent/dir/cm.png"], "does not exist"),
        (["optimize", "--vary", "legs.leg2.bore", "--save-machine", "/sys/x.toml"], "cannot be written"),
        (["optimize", "--save-machine", "machine.txt"], "is not one of .toml"),
        (["view", "--save", "page.png"], "is not one of .html"),
        (["urdf", "--out", "/sys/a/b.urdf"], "cannot be written"),
    ],
)
def test_an_output_that_cannot_be_written_is_refused_before_any_work(tmp_path, monkeypatch, argv, fragment):
    monkeypatch.chdir(tmp_path)
    completed = run(*argv)
    assert completed.returncode == 2 and fragment in completed.stderr, completed.stderr
    assert "IPOPT iteration" not in completed.stderr and not completed.stdout  # refused as the command line was read
    assert not list(tmp_path.iterdir())


def test_an_output_where_a_folder_is_wanted_and_a_missing_input_folder(tmp_path):
    file = tmp_path / "file"
    file.write_text("")
    assert "is not a folder" in run("sweep", "--grid", "supports.stiffness=7e4:1e5:2", "--out", str(file)).stderr
    assert "is not a folder" in run("optimize", "--report", str(file)).stderr
    missing = run("sweep-plot", str(tmp_path / "nonexist"), "--x", "a", "--y", "b", "--out", str(tmp_path / "m.png"))
    assert missing.returncode == 2 and "cannot read" in missing.stderr and "cannot write" not in missing.stderr


def state_eigenvalues(modes: dict) -> np.ndarray:
    """The damped linear machine's eigenvalues from the reported M, K and C, by hand:
    ẍ = −M⁻¹(K x + C ẋ) as a first-order system."""
    mass, stiffness, damping = (np.array(modes[key]) for key in ("mass_matrix", "stiffness_matrix", "damping_matrix"))
    n = len(mass)
    inverse = np.linalg.inv(mass)
    state = np.block([[np.zeros((n, n)), np.eye(n)], [-inverse @ stiffness, -inverse @ damping]])
    return np.linalg.eigvals(state)


def test_an_unstable_equilibrium_is_named_with_its_growth_rates():
    """Supports of 1 N/m cannot carry the platform: the modes gave 'nan Hz' and called a growing
    mode 'overdamped'. The growth rates are the state matrix's positive eigenvalues."""
    completed = run("modes", "--set", "supports.stiffness=1", "--json")
    assert completed.returncode == 0
    modes = json.loads(completed.stdout)
    assert modes["stable"] is False and modes["regime"] == "unstable"
    assert "NaN" not in completed.stdout and "Infinity" not in completed.stdout
    assert [m["frequency_hz"] for m in modes["modes"] if m["unstable"]] == [None, None]
    expected = np.sort([value.real for value in state_eigenvalues(modes) if value.real > 1e-6])[::-1]
    found = [m["growth_rate_per_s"] for m in modes["growing_modes"]]
    assert len(found) == 2 and np.allclose(found, expected, rtol=1e-9)  # measured 1e-14
    text = run("modes", "--set", "supports.stiffness=1").stdout
    assert not re.search(r"\bnan\b", text) and "UNSTABLE: grows as exp(+15.3 t)" in text and "overdamped: decays as exp(13" not in text
    assert "the equilibrium is UNSTABLE" in text


def test_the_reference_machine_is_stable_and_its_decay_rates_are_the_state_matrix_eigenvalues():
    modes = json.loads(run("modes", "--json").stdout)
    assert modes["stable"] is True and modes["growing_modes"] == []
    eigenvalues = state_eigenvalues(modes)
    found = sorted(complex(m["eigenvalue"]["real"], m["eigenvalue"]["imag"]).real for m in modes["damped_modes"])
    assert np.allclose(found, sorted(eigenvalues.real[eigenvalues.imag >= 0]), rtol=1e-6)  # the reported matrices are rounded to JSON


def test_no_steady_state_is_given_about_an_unstable_equilibrium():
    for method in ("linear", "periodic", "auto"):
        completed = run("simulate", "--set", "supports.stiffness=1", "--method", method)
        assert completed.returncode == 2 and "unstable" in completed.stderr and "growing mode" in completed.stderr, method
        assert "ellipse" not in completed.stdout


def test_a_linear_result_beyond_the_cylinders_is_flagged():
    """F0 = 30 kN: the linear model's strokes pass ±12.5 mm many times over."""
    completed = run("simulate", "--method", "linear", "--set", "drive.force_amplitude=3e4", "--json")
    assert completed.returncode == 0
    reach = json.loads(completed.stdout)["linear_range"]
    assert reach["within_strokes"] is False and reach["within_validated_range"] is False
    assert reach["stroke_range"][1] > 0.1 and "far outside the linear model's range" in completed.stderr
    nominal = json.loads(run("simulate", "--method", "linear", "--json").stdout)["linear_range"]
    assert nominal["within_strokes"] and nominal["within_validated_range"]
    # the linear model's strokes scale with F0 but for the equilibrium's shift under the mean force F0:
    # doubling F0 doubles them to 0.15 % (measured), which is how far a linear result stays linear
    doubled = json.loads(run("simulate", "--method", "linear", "--set", "drive.force_amplitude=1300", "--json").stdout)["linear_range"]
    assert doubled["largest_stroke_amplitude"] == pytest.approx(2 * nominal["largest_stroke_amplitude"], rel=1.5e-2)


@pytest.mark.parametrize(
    "override, cause, advice",
    [
        ("supports.damping=0", "undamped", "--method periodic"),
        ("geometry.pivot_height=250", "too slowly", "--method periodic"),
        ("drive.frequency=1e6", "too slowly", "--method periodic"),
        ("supports.stiffness=1", "unstable", "growing modes"),
    ],
)
def test_a_time_simulation_that_does_not_settle_names_its_cause(override, cause, advice):
    """All four said "the change has stopped falling: that is the accuracy floor"."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        completed = run("simulate", "--set", override)
    assert completed.returncode == 1, completed.stderr
    assert cause in completed.stderr and advice in completed.stderr and "accuracy floor" not in completed.stderr


def test_a_stalled_change_at_the_floor_is_still_called_the_floor():
    completed = run("simulate", "--tolerance", "1e-10")
    assert completed.returncode == 1 and "accuracy floor" in completed.stderr


def test_the_undamped_machine_has_its_steady_state_by_collocation():
    """What the message suggests works: the periodic orbit of the undamped machine."""
    completed = run("simulate", "--set", "supports.damping=0", "--method", "periodic", "--json")
    assert completed.returncode == 0, completed.stderr
    assert json.loads(completed.stdout)["ellipse"]["a"] > 0


@pytest.mark.parametrize(
    "override, key, unit",
    [
        ("drive.phase_offset=90", "drive.phase_offset", "rad"),
        ("legs.leg1.bore=32", "legs.leg1.bore", "m"),
        ("geometry.pivot_height=250", "geometry.pivot_height", "m"),
        ("drive.frequency=2000", "drive.frequency", "Hz"),
        ("pneumatics.supply_pressure=6", "pneumatics.supply_pressure", "Pa"),
    ],
)
def test_a_likely_unit_mistake_is_warned_naming_key_value_and_unit(override, key, unit):
    completed = run("urdf", "--set", override, "--out", "/dev/null")
    warning = [line for line in completed.stderr.splitlines() if line.startswith("pneuvib: warning:")]
    assert len(warning) == 1 and key in warning[0] and f"read in {unit}" in warning[0], completed.stderr
    assert override.split("=")[1] in warning[0].replace(".0 ", " ")


def test_the_shipped_machines_raise_no_plausibility_warning():
    from pneuvib.machine import load_machine

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_machine("reference")
        load_machine("hexapod")


def test_rejected_sweeps_write_nothing(tmp_path):
    """A refused definition left a _sweep.json that then refused the corrected command."""
    for argv in (
        ["--grid", "supports.stiffness=7e4:1e5:3", "--grid", "supports.stiffness=8e4:9e4:2"],
        ["--grid", "supports.stiffness=7e4:1e5:3", "--latin-hypercube", "0"],
    ):
        out = tmp_path / "results.parquet"
        completed = run("sweep", *argv, "--out", str(out))
        assert completed.returncode == 2 and not out.exists(), completed.stderr


def test_a_scheduler_with_workers_is_refused():
    completed = run("sweep", "--grid", "supports.stiffness=7e4:1e5:3", "--scheduler", "tcp://127.0.0.1:1", "--workers", "4")
    assert completed.returncode == 2 and "--workers" in completed.stderr and "--scheduler" in completed.stderr


def test_messages_say_what_spatial_machines_do_today():
    import pneuvib

    completed = run(
        "optimize", "--problem", "screen", "--machine", "hexapod", "--feed", "gravel"
    )  # what a machine whose deck leaves the x-z plane refuses names what it runs, and why
    assert completed.returncode == 2 and "paper or target" in completed.stderr and "x-z plane" in completed.stderr
    assert "description, URDF" not in completed.stderr
    assert "spatial" in pneuvib.__doc__


def test_text_outputs_carry_the_mean_tilt_the_centre_and_units(tmp_path):
    assert "mean tilt" in run("simulate").stdout
    assert "mean tilt" in run("simulate", "--method", "periodic").stdout
    hexapod = run("simulate", "--machine", "hexapod", "--method", "linear").stdout
    assert "centre of oscillation  x =" in hexapod and " mm " in hexapod and "mean attitude (rotation vector) [mrad]" in hexapod


def test_the_spatial_optimum_is_printed_with_units():
    completed = run("optimize", "--machine", "hexapod")
    assert completed.returncode == 0, completed.stderr
    design = next(line for line in completed.stdout.splitlines() if line.startswith("design:"))
    assert "N/mm" in design and " N," in design and "rad" in design


def test_the_convey_report_shows_the_convey_problem(tmp_path, monkeypatch):
    """Its ellipse.png was titled "Paper problem: maximise xa"."""
    from pneuvib.plotting import design_plot

    titles = []
    original = design_plot.design_figure

    def recording(*args, **kwargs):
        figure = original(*args, **kwargs)
        titles.append(figure.axes[0].get_title())
        titles.extend(text.get_text() for text in figure.axes[0].get_legend().get_texts())
        return figure

    monkeypatch.setattr(design_plot, "design_figure", recording)
    completed = run("optimize", "--problem", "convey", "--starts", "1", "--points", "5", "--report", str(tmp_path / "report"))
    assert completed.returncode in (0, 1), completed.stderr
    assert (tmp_path / "report" / "ellipse.png").is_file()
    title = titles[0]
    assert title.startswith("Convey problem") and "mm/s" in title and "Paper problem" not in title
    assert all("xa =" not in text for text in titles[1:])


def test_a_default_view_warns_of_nothing_it_was_not_asked_for(tmp_path):
    for machine in ("reference", "hexapod"):
        completed = run("view", "--machine", machine, "--save", str(tmp_path / f"{machine}.html"), "--no-browser")
        assert completed.returncode == 0, completed.stderr
        assert "capped" not in completed.stderr and "--particles" not in completed.stderr, completed.stderr
    asked = run("view", "--machine", "hexapod", "--from", "optimum", "--particles", "3", "--save", str(tmp_path / "p.html"), "--no-browser")
    assert asked.returncode == 0 and "--particles" not in asked.stderr, asked.stderr  # a spatial deck's particles are drawn too
    assert "optimum of the paper's problem" in asked.stdout


def test_a_failed_solve_is_exit_1_and_a_strict_refusal_exit_2():
    from pneuvib.exceptions import ComputationError, HardwareLimitError, InputError

    assert ComputationError.no_convergence("periodic orbit", 3, 1.0, "x").exit_code == 1
    assert HardwareLimitError.infeasible(["strokes: too far"]).exit_code == 2
    strict = run("simulate", "--strict")  # the reference machine's 2 F0 needs more than the 6 bar supply
    assert strict.returncode == 2 and "--strict" in strict.stderr
    assert InputError.exit_code == 2 and not issubclass(InputError, ComputationError)
