"""Sweeps on Dask: rows to Parquet, resume after SIGKILL with each row exactly once, bad grids."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("distributed")

from pneuvib.cli.main import main  # noqa: E402
from pneuvib.linear import LinearModel  # noqa: E402
from pneuvib.machine import load_machine  # noqa: E402
from pneuvib.sweep import ResultStore  # noqa: E402
from test_cli import run  # noqa: E402

GRID = ["--grid", "supports.stiffness=7e4:1.3e5:4", "--grid", "drive.force_amplitude=455:845:3"]


@pytest.mark.parametrize("workers", [1, 2])
def test_sweep_rows_match_direct_evaluation(tmp_path, capsys, workers):
    out = tmp_path / "results.parquet"
    assert main(["sweep", *GRID, "--out", str(out), "--workers", str(workers)]) == 0
    table = ResultStore(out).read()
    assert list(table["row_id"]) == list(range(12)) and not table["error"].any()
    row = table.iloc[5]
    machine = load_machine(overrides={"supports.stiffness": row["supports.stiffness"], "drive.force_amplitude": row["drive.force_amplitude"]})
    assert row["a"] == pytest.approx(LinearModel(machine).response().ellipse.a, rel=1e-12)
    assert f"by {workers} workers" in capsys.readouterr().out
    plot = tmp_path / "map.png"
    assert main(["sweep-plot", str(out), "--x", "supports.stiffness", "--y", "drive.force_amplitude", "--out", str(plot)]) == 0
    assert plot.stat().st_size > 10_000


def test_sweep_resumes_after_sigkill_with_every_row_once(tmp_path):
    out = tmp_path / "results.parquet"
    argv = [sys.executable, "-m", "pneuvib.cli.main", "sweep", "--grid", "supports.stiffness=7e4:1.3e5:8",
            "--grid", "drive.phase_offset=1.1:2.04:5", "--method", "time", "--out", str(out), "--workers", "2"]
    process = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list(out.glob("part-*.parquet")):
        time.sleep(0.1)
    time.sleep(0.5)
    os.killpg(process.pid, signal.SIGKILL)  # the sweep and its Dask workers, mid-run
    process.wait()
    stored = ResultStore(out).done_ids()
    assert 0 < len(stored) < 40, "the kill must land mid-sweep"
    completed = subprocess.run(argv, capture_output=True, text=True, timeout=600)
    assert completed.returncode == 0, completed.stderr
    table = ResultStore(out).read()
    assert sorted(table["row_id"]) == list(range(40))  # every row, each once
    assert f"{len(stored)} already in" in completed.stdout


@pytest.mark.parametrize(
    "grid, fragment",
    [("supports.stiffness=2e5:1e5:3", "above"), ("supports.stiffness=1e5:2e5:0", "positive"),
     ("supports.stifness=1e5:2e5:3", "unknown key"), ("supports.stiffness=1e5:2e5", "KEY=lo:hi:n"),
     ("supports.stiffness=-1:2e5:3", "supports.stiffness")],
)
def test_bad_grids_exit_2(tmp_path, grid, fragment):
    completed = run("sweep", "--grid", grid, "--out", str(tmp_path / "r.parquet"))
    assert completed.returncode == 2 and fragment in completed.stderr and "Traceback" not in completed.stderr
