"""Sweeps on Dask: rows to Parquet keyed by design, resume after SIGKILL with each design once,
grids that change between runs, clean interrupts, and bad grids."""

from __future__ import annotations

import hashlib
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("distributed")

from pneuvib.cli.main import main  # noqa: E402
from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics  # noqa: E402
from pneuvib.linear import LinearModel  # noqa: E402
from pneuvib.machine.design_parameters import nominal_vector  # noqa: E402
from pneuvib.machine import load_machine  # noqa: E402
from pneuvib.sweep import ResultStore  # noqa: E402
from test_cli import run  # noqa: E402

GRID = ["--grid", "supports.stiffness=7e4:1.3e5:4", "--grid", "drive.force_amplitude=455:845:3"]
# 120 time simulations (about 60-80 ms each): several seconds of work after the first rows reach the disk
LONG_SWEEP = ["sweep", "--grid", "supports.stiffness=7e4:1.3e5:24", "--grid", "drive.phase_offset=1.1:2.04:5", "--method", "time"]
LONG_SWEEP_DESIGNS = 120


def command(*argv):
    return [sys.executable, "-m", "pneuvib.cli.main", *argv]


def folder_digest(folder):
    """Names and contents of every file in a dataset folder."""
    digest = hashlib.sha256()
    for path in sorted(folder.iterdir()):
        digest.update(path.name.encode() + path.read_bytes())
    return digest.hexdigest()


def start_and_wait_for_rows(argv, out):
    """Start a sweep in its own session; return it once its first rows are on disk."""
    process = subprocess.Popen(command(*argv), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 120
    while not list(out.glob("part-*.parquet")):
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline, "no rows after 120 s"
        time.sleep(0.02)
    return process


@pytest.mark.parametrize("workers", [1, 2])
def test_sweep_rows_match_direct_evaluation(tmp_path, capsys, workers):
    out = tmp_path / "new" / "folder" / "results.parquet"  # parents are created
    assert main(["sweep", *GRID, "--out", str(out), "--workers", str(workers)]) == 0
    table = ResultStore(out).read()
    assert len(table) == 12 and table["design_key"].is_unique and not table["error"].any()
    assert {"feasible", "strokes_ok", "strokes_margin", "actuator_force_ok", "clearance_margin"} <= set(table.columns)
    assert (table["actuator_force_ok"] == (table["drive.force_amplitude"] <= 377.0)).all()  # 2 F0 against 6 bar on Ø40
    assert list(table["supports.stiffness"]) == sorted(table["supports.stiffness"])  # sorted by the swept inputs
    row = table.iloc[5]
    machine = load_machine(
        overrides={"supports.stiffness": row["supports.stiffness"], "drive.force_amplitude": row["drive.force_amplitude"]}
    )
    # the sweep's batched row against the design's own linear model (checked against the full chain in test_linear_batch)
    dynamics = ReducedMachineDynamics(machine)
    assert row["a"] == pytest.approx(LinearModel(machine, dynamics=dynamics).response().ellipse.a, rel=1e-10)
    assert f"by {workers} worker{'s' if workers > 1 else ''} in" in capsys.readouterr().out
    plot = tmp_path / "map.png"
    assert main(["sweep-plot", str(out), "--x", "supports.stiffness", "--y", "drive.force_amplitude", "--out", str(plot)]) == 0
    assert plot.stat().st_size > 10_000


def test_sweep_resumes_after_sigkill_with_every_design_once(tmp_path):
    """Killed as soon as its first rows are on disk, with most designs still to go."""
    out = tmp_path / "results.parquet"
    argv = [*LONG_SWEEP, "--out", str(out), "--workers", "2"]
    process = start_and_wait_for_rows(argv, out)
    os.killpg(process.pid, signal.SIGKILL)  # the sweep and its Dask workers, mid-run
    process.communicate()
    stored = ResultStore(out).done_keys()
    assert 0 < len(stored) < LONG_SWEEP_DESIGNS - 20, "the kill must land mid-sweep"
    completed = subprocess.run(command(*argv), capture_output=True, text=True, timeout=600)
    assert completed.returncode == 0, completed.stderr
    table = ResultStore(out).read()
    assert len(table) == LONG_SWEEP_DESIGNS and table["design_key"].is_unique  # every design, each once
    assert set(stored) <= set(table["design_key"])
    assert f"{len(stored)} already in" in completed.stdout


def test_a_finer_grid_adds_only_the_missing_designs(tmp_path):
    """The new user's case: 5 stiffnesses, then 6 over the same range, into the same folder."""
    out = tmp_path / "g.parquet"
    phases = ["--grid", "drive.phase_offset=1.1:2.04:5"]
    assert run("sweep", "--grid", "supports.stiffness=7e4:1.3e5:5", *phases, "--out", str(out)).returncode == 0
    second = run("sweep", "--grid", "supports.stiffness=7e4:1.3e5:6", *phases, "--out", str(out))
    assert second.returncode == 0, second.stderr
    assert "30 designs, 10 already in" in second.stdout and "20 evaluated" in second.stdout  # the ends 70 and 130 kN/m are shared
    table = ResultStore(out).read()
    expected = np.union1d(np.linspace(7e4, 1.3e5, 5), np.linspace(7e4, 1.3e5, 6))
    assert len(table) == 45 and table["design_key"].is_unique
    assert np.unique(table["supports.stiffness"]) == pytest.approx(expected)
    assert (table.groupby("supports.stiffness").size() == 5).all()
    row = table[np.isclose(table["supports.stiffness"], 8.2e4)].iloc[0]  # a new design, evaluated as itself
    machine = load_machine(overrides={"supports.stiffness": row["supports.stiffness"], "drive.phase_offset": row["drive.phase_offset"]})
    # the sweep's batched row against the design's own linear model (checked against the full chain in test_linear_batch)
    dynamics = ReducedMachineDynamics(machine)
    assert row["a"] == pytest.approx(LinearModel(machine, dynamics=dynamics).response().ellipse.a, rel=1e-10)
    assert len(ResultStore(out).manifest()["runs"]) == 2


@pytest.mark.parametrize(
    "change, fragment",
    [
        (["--method", "periodic"], "method"),
        (["--set", "supports.damping=1000"], "supports.damping"),
        (["--grid", "drive.force_amplitude=400:600:2"], "swept keys"),
    ],
)
def test_a_different_sweep_is_refused_and_the_dataset_left_alone(tmp_path, change, fragment):
    out = tmp_path / "r.parquet"
    assert run("sweep", "--grid", "supports.stiffness=7e4:1.3e5:3", "--out", str(out)).returncode == 0
    before = folder_digest(out)
    completed = run("sweep", "--grid", "supports.stiffness=7e4:1.3e5:3", *change, "--out", str(out))
    assert completed.returncode == 2 and fragment in completed.stderr and "Traceback" not in completed.stderr
    assert folder_digest(out) == before


def test_rows_without_a_definition_are_refused(tmp_path):
    out = tmp_path / "r.parquet"
    out.mkdir()
    ResultStore(out).append([{"row_id": 0, "supports.stiffness": 1e5, "a": 1e-3}])  # as an older pneuvib wrote it
    before = folder_digest(out)
    completed = run("sweep", "--grid", "supports.stiffness=7e4:1.3e5:3", "--out", str(out))
    assert completed.returncode == 2 and "no sweep definition" in completed.stderr
    assert folder_digest(out) == before


@pytest.mark.parametrize("name, group, code", [("SIGINT", True, 130), ("SIGTERM", False, 143)])
def test_an_interrupted_sweep_says_one_line_and_keeps_its_rows(tmp_path, name, group, code):
    """Ctrl-C reaches the terminal's whole process group; a plain kill reaches the sweep alone."""
    out = tmp_path / "results.parquet"
    process = start_and_wait_for_rows([*LONG_SWEEP, "--out", str(out)], out)
    number = getattr(signal, name)
    os.killpg(process.pid, number) if group else os.kill(process.pid, number)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == code, stderr
    assert "Traceback" not in stderr and "leaked" not in stderr and "\r" not in stderr
    lines = [line for line in stderr.splitlines() if line.startswith("pneuvib:")]
    assert len(lines) == 1 and lines == stderr.splitlines()[-1:], stderr
    match = re.fullmatch(rf"pneuvib: interrupted after (\d+) of {LONG_SWEEP_DESIGNS} designs; run the same command to resume", lines[0])
    assert match, lines
    assert int(match.group(1)) == len(ResultStore(out).done_keys()) > 0
    progress = [line for line in stderr.splitlines() if line.endswith("designs stored")]  # a plain line on a non-terminal
    assert progress and all(re.fullmatch(rf"\d+/{LONG_SWEEP_DESIGNS} designs stored", line) for line in progress)


@pytest.mark.parametrize(
    "grid, fragment",
    [
        ("supports.stiffness=2e5:1e5:3", "above"),
        ("supports.stiffness=1e5:2e5:0", "positive"),
        ("supports.stifness=1e5:2e5:3", "unknown key"),
        ("supports.stiffness=1e5:2e5", "KEY=lo:hi:n"),
        ("supports.stiffness=-1:2e5:3", "supports.stiffness"),
    ],
)
def test_bad_grids_exit_2(tmp_path, grid, fragment):
    completed = run("sweep", "--grid", grid, "--out", str(tmp_path / "r.parquet"))
    assert completed.returncode == 2 and fragment in completed.stderr and "Traceback" not in completed.stderr


def test_sweep_plot_shows_one_slice_of_a_third_input_with_units(tmp_path):
    out = tmp_path / "three.parquet"
    assert main(["sweep", *GRID, "--grid", "drive.phase_offset=1.1:2.0:3", "--out", str(out), "--workers", "1"]) == 0
    axes = ["--x", "supports.stiffness", "--y", "drive.force_amplitude"]
    refused = run("sweep-plot", str(out), *axes, "--out", str(tmp_path / "mean.png"))  # it averaged over the phases
    assert refused.returncode == 2 and "drive.phase_offset: 1.1, 1.55, 2" in refused.stderr and "--at" in refused.stderr
    from pneuvib.plotting.sweep_plot import sweep_figure

    table = ResultStore(out).read()
    cut = table[table["drive.phase_offset"] == 1.55]
    figure = sweep_figure(
        cut,
        "supports.stiffness",
        "drive.force_amplitude",
        "a",
        units={"supports.stiffness": "N/m", "drive.force_amplitude": "N", "drive.phase_offset": "rad"},
        fixed={"drive.phase_offset": 1.55},
    )
    axis = figure.axes[0]
    assert axis.get_xlabel() == "supports.stiffness [N/m]" and axis.get_ylabel() == "drive.force_amplitude [N]"
    assert "at drive.phase_offset = 1.55 rad" in axis.get_title() and "over 12 designs" in axis.get_title()
    assert figure.axes[1].get_ylabel() == "a [m]"
    plot = tmp_path / "slice.png"
    assert main(["sweep-plot", str(out), *axes, "--at", "drive.phase_offset=1.5", "--out", str(plot)]) == 0
    assert plot.stat().st_size > 10_000


@pytest.mark.parametrize("method", ["periodic", "time"])
def test_every_method_gives_its_rows_feasibility_columns(reference_machine, method):
    """In the worker's own function (no cluster): the periodic orbit and the reduced dynamics of one
    geometry live side by side in the evaluator's cache."""
    from pneuvib.sweep import evaluate_designs

    points = [("a", {"supports.stiffness": 9e4}), ("b", {"supports.stiffness": 1.1e5})]
    rows = evaluate_designs(points, reference_machine.to_dict(), method, {} if method == "periodic" else {"max_periods": 50}).to_pylist()
    assert [row["error"] for row in rows] == ["", ""]
    for row in rows:
        assert row["resonance_ok"] and row["foundation_force_z_mean"] == pytest.approx(-145.0, rel=1e-3)
        assert row["actuator_force_ok"] is False  # 650 N needs 10.35 bar


def test_design_parameter_chunks_are_validated_once_and_agree_with_each_design_built_alone(reference_machine):
    """A chunk that sets design parameters only is validated at its extremes and made without
    validating each design: its rows equal those of designs built and validated one by one; a
    chunk with a bad value falls back to that, so the bad design alone gets its error."""
    from pneuvib.sweep.design_evaluation import evaluate_designs

    data = reference_machine.to_dict()
    good = [(f"d{i}", {"supports.stiffness": 6e4 + 1e4 * i, "drive.force_amplitude": 250.0 + 10 * i}) for i in range(4)]
    chunk = evaluate_designs(good, data, "linear", {}).to_pylist()
    alone = [evaluate_designs([point], data, "linear", {}).to_pylist()[0] for point in good]
    for row, single in zip(chunk, alone):
        assert row["error"] == "" and row["a"] == pytest.approx(single["a"], rel=1e-12) and row["feasible"] == single["feasible"]
    bad = good[:2] + [("bad", {"supports.stiffness": -1.0, "drive.force_amplitude": 250.0})]
    rows = evaluate_designs(bad, data, "linear", {}).to_pylist()
    assert [bool(row["error"]) for row in rows] == [False, False, True] and "supports.stiffness" in rows[2]["error"]
    assert rows[0]["a"] == pytest.approx(alone[0]["a"], rel=1e-12)


def test_an_unstable_design_in_a_linear_sweep_is_refused_by_name(reference_machine):
    """A chunk with a design whose equilibrium is unstable (1 N/m supports) leaves the compiled
    batch for the design-by-design route, which gives that design an error naming the instability
    and no ellipse; the stable designs' rows are the batch's."""
    from pneuvib.linear.linear_batch import LinearBatch
    from pneuvib.sweep import evaluate_designs

    dynamics = ReducedMachineDynamics(reference_machine)
    designs = np.array([nominal_vector(reference_machine)] * 2)
    designs[1, 2] = 1.0  # [N/m]
    assert LinearBatch(dynamics, designs).stable.tolist() == [True, False]
    points = [("a", {"supports.stiffness": 9e4}), ("b", {"supports.stiffness": 1.0})]
    rows = evaluate_designs(points, reference_machine.to_dict(), "linear", {}).to_pylist()
    assert rows[0]["error"] == "" and rows[0]["a"] > 0
    assert "unstable" in rows[1]["error"] and not np.isfinite(rows[1]["a"])  # an error row: its outputs NaN


def test_a_spatial_sweep_has_the_planar_columns_with_y_beside_them(tmp_path):
    """The hexapod over k and Δφ, one linear batch: each row's in-plane ellipse, mean and feasibility
    columns are those of the design's own steady state by the linear model (x, z and y of its CM),
    and the heat map draws it; a geometry sweep (the pivot height, a pivot's y component) is
    batched too, through the parametric Functions fed each design's geometry, with the same columns,
    each row its design's own linear steady state (the machine built from its overrides)."""
    from pneuvib.feasibility.feasibility_report import feasibility_report
    from pneuvib.steady_state import steady_state_of

    out = tmp_path / "hexapod.parquet"
    grid = ["--grid", "supports.stiffness=8e4:1.2e5:2", "--grid", "drive.phase_offset=1.2:2.0:2"]
    assert main(["sweep", "--machine", "hexapod", *grid, "--out", str(out), "--workers", "1"]) == 0
    table = ResultStore(out).read()
    assert len(table) == 4 and not table["error"].any() and {"mean_y", "feasible", "foundation_moment_y_peak"} <= set(table.columns)
    for _, row in table.iterrows():
        machine = load_machine(
            "hexapod", {"supports.stiffness": row["supports.stiffness"], "drive.phase_offset": row["drive.phase_offset"]}
        )
        steady = steady_state_of(machine, "linear")
        assert row["a"] == pytest.approx(steady.ellipse.a, rel=1e-10) and row["za"] == pytest.approx(steady.ellipse.za, rel=1e-10)
        assert [row["mean_x"], row["mean_y"], row["mean_z"]] == pytest.approx(steady.cm_mean, rel=1e-10)
        report = feasibility_report(machine, steady.period)
        assert row["clearance_margin"] == pytest.approx(report.check("clearance").margin, rel=1e-9)
        assert row["strokes_margin"] == pytest.approx(report.check("strokes").margin, rel=1e-9)
        assert not row["actuator_force_ok"]  # 2 F0 = 1300 N against 754 N
    plot = tmp_path / "map.png"
    assert main(["sweep-plot", str(out), "--x", "supports.stiffness", "--y", "drive.phase_offset", "--out", str(plot)]) == 0
    assert plot.stat().st_size > 10_000
    heights = tmp_path / "heights.parquet"
    geometry = ["--grid", "geometry.pivot_height=0.24:0.26:2", "--grid", "legs.leg1.base_y=0.16:0.18:2"]
    assert main(["sweep", "--machine", "hexapod", *geometry, "--out", str(heights), "--workers", "1"]) == 0
    rows = ResultStore(heights).read()
    assert not rows["error"].any() and set(table.columns) - {"supports.stiffness", "drive.phase_offset"} <= set(rows.columns)
    assert len(set(rows["wall_s"])) < len(rows)  # batched: each row its batch's share
    for _, row in rows.iterrows():
        keys = ("geometry.pivot_height", "legs.leg1.base_y")
        steady = steady_state_of(load_machine("hexapod", {key: row[key] for key in keys}), "linear")
        assert row["a"] == pytest.approx(steady.ellipse.a, rel=1e-10) and row["mean_y"] == pytest.approx(steady.cm_mean[1], rel=1e-10)
