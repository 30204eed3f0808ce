"""Design for screening (#26): the screening objective's exact Jacobian by the deck points' harmonics
against central differences of the placement ensemble and the kinetic model, and ``optimize
--problem screen``: better than its start, confirmed, and no better design beside it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pneuvib.deck import ParticleModel, deck_positions, deck_profile
from pneuvib.deck.conveying_sensitivity import HARMONIC_NAMES, ConveyingSensitivity
from pneuvib.deck.deck_motion import deck_motion
from pneuvib.deck.screening import ScreeningModel
from pneuvib.deck.screening_sensitivity import ScreeningObjective
from pneuvib.machine import load_machine
from pneuvib.machine.machine_file import feed_overrides
from pneuvib.optimisation.design_problem import DesignProblem
from pneuvib.optimisation.screening_goal import ScreenGoal
from pneuvib.steady_state.methods import steady_state_of
from test_cli import run

SLOPED = {"deck.inclination": -0.2, "drive.phase_offset": 0.5}  # the reference machine's flow crossing its deck toward +x


@pytest.fixture(scope="module")
def sloped():
    return load_machine(None, {**feed_overrides("gravel"), **SLOPED})


@pytest.mark.parametrize("objective, rate", [("capacity", 0.1), ("efficiency", 2.5)])
def test_the_objectives_jacobian_against_central_differences(sloped, objective, rate):
    """d(capacity or efficiency, and the bed's depth at the discharge end at its feed rate)/dh for
    each point's A_n, φ_n and A_t and for ω, against central
    differences of the whole chain (placement ensembles, landings, kinetic model and its capacity
    search), to 5e-9 of the figure per unit of each input's scale (measured 5e-10)."""
    machine = sloped.with_overrides({"feed.mass_flow": rate})
    positions = deck_positions(machine, 7)
    points = deck_motion(machine, steady_state_of(machine, "periodic").period, positions)
    harmonics = np.concatenate([[getattr(p.harmonics, name) for name in HARMONIC_NAMES] for p in points])
    sensitivity = ConveyingSensitivity(ParticleModel(machine.material.friction, machine.material.restitution), 4)
    function = ScreeningObjective(sensitivity, ScreeningModel(machine), positions, objective, 0.9)
    value, (jacobian,) = function.value_and_jacobians(harmonics)
    assert value[0] > 0.0 and value[1] > 0.0  # the figure, and the bed's depth at the discharge end at its feed rate
    size = len(HARMONIC_NAMES)
    for point in (0, 3, 6):
        for name in ("normal_amplitude", "normal_phase", "tangential_amplitude"):
            i = size * point + HARMONIC_NAMES.index(name)
            step = 1e-6 * (1.0 if "phase" in name else abs(harmonics[i]))
            up, down = harmonics.copy(), harmonics.copy()
            up[i] += step
            down[i] -= step
            reference = (function._evaluate(up)[0] - function._evaluate(down)[0]) / (2 * step)
            scale = 1.0 if "phase" in name else abs(harmonics[i])
            error = np.abs(jacobian[:, i] - reference) * scale / value
            assert np.all(error < 5e-9), (point, name, jacobian[:, i], reference)
    omegas = [size * k + HARMONIC_NAMES.index("angular_frequency") for k in range(len(points))]
    step = 1e-6 * harmonics[omegas[0]]
    up, down = harmonics.copy(), harmonics.copy()
    up[omegas] += step
    down[omegas] -= step
    reference = (function._evaluate(up)[0] - function._evaluate(down)[0]) / (2 * step)
    error = np.abs(jacobian[:, omegas].sum(axis=1) - reference) * harmonics[omegas[0]] / value
    assert np.all(error < 5e-9), (jacobian[:, omegas].sum(axis=1), reference)


def test_the_capacity_optimum(sloped):
    """optimize --problem screen on 11 points: the capacity grows from its start, the confirming
    models agree with IPOPT's objective, and no design beside it (the phase offset, the one variable
    not held by a limit) screens more."""
    goal = ScreenGoal(points=11, placements=4)
    problem = DesignProblem(sloped)
    result = problem.solve_screen(goal, starts=1)
    assert result.success and result.verdict == "one-way"
    start = result.start_screening.capacity
    assert result.screening.capacity > 1.5 * start
    model = ScreeningModel(sloped)
    for delta in (-0.02, 0.02):
        design = result.steady_state.parameters.copy()
        design[1] += delta
        state = problem.orbit.solve(design)
        profile = deck_profile(sloped, state.period, goal.points, goal.placements)
        beside = model.screen_profile(profile)
        assert (
            not beside.crosses
            or beside.capacity <= result.screening.capacity * (1 + 1e-3)
            or min(abs(profile.velocities)) < goal.min_velocity
        )


def test_the_cli(tmp_path):
    argv = ["optimize", "--problem", "screen", "--feed", "gravel", *(f"--set={k}={v}" for k, v in SLOPED.items())]
    report = tmp_path / "report"
    completed = run(
        *argv, "--points", "5", "--placements", "2", "--starts", "1", "--objective", "efficiency", "--json", "--report", str(report)
    )
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert json.loads((report / "result.json").read_text())["screening"] == data["screening"]
    assert (report / "ellipse.png").stat().st_size > 10_000 and (report / "deck.png").stat().st_size > 10_000
    summary = data["screening"]
    assert summary["objective"] == "efficiency" and set(summary["design"]) >= {"capacity", "efficiency", "crosses", "holdup"}
    assert summary["design"]["efficiency"] >= summary["start"]["efficiency"] - 1e-9
    for extra, name in (
        (["--objective", "xa"], "--objective"),
        (["--target-recovery", "1.5"], "--target-recovery"),
        (["--placements", "0"], "--placements"),
    ):
        completed = run(*argv, *extra)
        assert completed.returncode == 2 and name in completed.stderr and "Traceback" not in completed.stderr, (extra, completed.stderr)
    completed = run("optimize", "--problem", "paper", "--target-recovery", "0.8")
    assert completed.returncode == 2 and "--target-recovery" in completed.stderr
    completed = run("optimize", "--problem", "screen")
    assert completed.returncode == 2 and "feed" in completed.stderr and "Traceback" not in completed.stderr
