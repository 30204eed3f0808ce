"""Ctrl-C and SIGTERM: a solver that caught the interrupt never yields a result, and no file is written.

The library's guarantee (an interrupt that reached a CasADi solve is raised when the solve
returns; a latched interrupt renames no result into place) is checked in this process; the
command line's (exit 130 or 143, one line, no result file, at any moment of a run) in new
processes, each interrupted once its work is under way.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time

import casadi
import numpy as np
import pytest

from pneuvib.atomic_file import atomic_path
from pneuvib.interruption import Interrupted, interruptible, latched_signals


def interrupt_this_process_in(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def long_ipopt_solve():
    """An IPOPT solve of several seconds (a tolerance it cannot reach)."""
    x = casadi.SX.sym("x", 200)
    solver = casadi.nlpsol(
        "long",
        "ipopt",
        {"x": x, "f": casadi.sumsqr(casadi.sin(x) * x - 0.3)},
        {"ipopt.print_level": 0, "print_time": 0, "ipopt.max_iter": 10**6, "ipopt.tol": 1e-300},
    )
    return lambda: [solver(x0=np.ones(200)) for _ in range(200)]


def test_ipopt_that_caught_the_interrupt_does_not_return_a_result():
    """CasADi's IPOPT turns Ctrl-C into a warning and goes on (the new user's optimize reported a
    result and wrote its file); inside interruptible() the interrupt is raised once it returns."""
    solve = long_ipopt_solve()
    timer = interrupt_this_process_in(0.3)
    try:
        with pytest.raises(Interrupted) as raised:
            with interruptible():
                solve()
    finally:
        timer.cancel()
    assert raised.value.signal_number == signal.SIGINT and raised.value.exit_code == 130


def test_a_rootfinder_interrupt_is_an_interrupt_not_a_runtime_error():
    x = casadi.SX.sym("x", 200)
    residual = casadi.Function("f", [x], [casadi.sin(x) * casadi.exp(casadi.cos(x)) + x - 0.5])
    solver = casadi.rootfinder("r", "newton", residual, {"max_iter": 10**7, "abstol": 1e-300})
    timer = interrupt_this_process_in(0.3)
    try:
        with pytest.raises(Interrupted):
            with interruptible():
                for _ in range(10**5):
                    solver(np.full(200, 50.0))
    finally:
        timer.cancel()


def test_a_latched_interrupt_renames_no_result_into_place(tmp_path):
    target = tmp_path / "result.json"
    with latched_signals():
        with pytest.raises(Interrupted):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)  # the handler raises here
        with pytest.raises(Interrupted):
            with atomic_path(target) as temporary:
                temporary.write_text("computed after the interrupt")
    assert not target.exists() and not list(tmp_path.iterdir())
    with atomic_path(target) as temporary:  # a new run starts clean
        temporary.write_text("ok")
    assert target.read_text() == "ok"


OPTIMIZE = [
    "optimize",
    "--problem",
    "target",
    "--vary",
    "drive.force_amplitude,drive.phase_offset,supports.stiffness,legs.leg2.bore,"
    "legs.leg5.bore,legs.leg2.base_x,legs.leg2.platform_x,geometry.pivot_height",
    "--mirror",
    "--objective",
    "bore",
]


def interrupted_run(argv, *, wait_for=None, after: float = 0.0, number=signal.SIGINT, cwd=None):
    """Start ``pneuvib ARGV``, send ``number`` once ``wait_for`` shows on stderr (then ``after`` more
    seconds), and return (exit code, stdout, stderr)."""
    process = subprocess.Popen(
        [sys.executable, "-m", "pneuvib.cli.main", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd
    )
    if wait_for is not None:
        seen = ""
        deadline = time.monotonic() + 120
        while wait_for not in seen:
            line = process.stderr.readline()
            assert line or process.poll() is None, f"finished before {wait_for!r}: {seen}"
            assert time.monotonic() < deadline
            seen += line
    time.sleep(after)
    process.send_signal(number)
    stdout, stderr = process.communicate(timeout=120)
    return process.returncode, stdout, stderr


def assert_one_interrupt_line(code, stderr, expected):
    assert code == expected, stderr
    assert "Traceback" not in stderr
    lines = [line for line in stderr.splitlines() if line.startswith("pneuvib:") and "warning" not in line]
    assert len(lines) == 1 and "interrupted" in lines[0] and "no result written" in lines[0], stderr


@pytest.mark.parametrize(
    "moment, wait_for, after, number, code",
    [
        ("while importing", None, 0.15, signal.SIGINT, 130),
        ("in IPOPT", "IPOPT iteration 2", 0.0, signal.SIGINT, 130),
        ("in IPOPT, SIGTERM", "IPOPT iteration 2", 0.0, signal.SIGTERM, 143),
    ],
)
def test_an_interrupted_optimize_writes_no_machine_and_exits_130(tmp_path, moment, wait_for, after, number, code):
    """The new user's command: interrupted, it reported "unreachable", wrote m.toml and exited 0."""
    saved = tmp_path / "m.toml"
    status, _, stderr = interrupted_run(
        [*OPTIMIZE, "--save-machine", str(saved), "--report", str(tmp_path / "report")], wait_for=wait_for, after=after, number=number
    )
    assert_one_interrupt_line(status, stderr, code)
    assert not saved.exists() and not (tmp_path / "report" / "result.json").exists()
    assert "unreachable" not in stderr and "target a =" not in stderr


@pytest.mark.parametrize(
    "argv, after",
    [
        (["simulate", "--steps-per-period", "2048", "--tolerance", "1e-9"], 0.6),  # while importing (past Python's own start, 0.26 s here)
        (["simulate", "--steps-per-period", "2048", "--tolerance", "1e-9"], 3.0),  # in the time simulation
        (["convey", "--method", "time", "--points", "4001"], 0.5),
        (["convey", "--method", "time", "--points", "4001"], 3.0),  # in the particle model (about 10 s of it)
    ],
)
def test_an_interrupted_simulate_or_convey_writes_no_plot(tmp_path, argv, after):
    """The work stops where it is (even where a library caught the interrupt: trimesh's imports catch
    everything): no summary is printed and no plot written."""
    plot = tmp_path / "out.png"
    status, stdout, stderr = interrupted_run([*argv, "--plot", str(plot)], after=after)
    assert_one_interrupt_line(status, stderr, 130)
    assert not plot.exists() and not list(tmp_path.iterdir())
    assert "ellipse" not in stdout and "mean conveying velocity" not in stdout


def test_a_sweep_interrupted_before_its_first_design_leaves_no_dataset(tmp_path):
    """Mid-sweep interrupts keep their rows (tests/test_sweep.py); one while the sweep starts up
    leaves no folder that a corrected command would then be refused by."""
    out = tmp_path / "results.parquet"
    status, _, stderr = interrupted_run(["sweep", "--grid", "supports.stiffness=7e4:1e5:3", "--out", str(out)], after=0.2)
    assert_one_interrupt_line(status, stderr, 130)
    assert not out.exists()
