"""Design for transport: the conveying velocity's exact derivatives, and ``optimize --problem convey``.

The derivatives (event times as implicit functions of the deck's harmonics) are
checked against central differences of the event-driven model itself, on
seeded random deck motions that cover sliding, hopping, bouncing (e = 0.3)
and period-k regimes on flat and inclined decks; then chained through the
periodic orbit, against central differences of the whole periodic solve and
deck profile. The optimum is confirmed by the independent ODE particle model
(tests/conveying_reference.py) and by probing its neighbourhood.
"""

from __future__ import annotations

import json
import math

import casadi
import numpy as np
import pytest

from conveying_reference import ReferenceParticle
from pneuvib.cli.main import main
from pneuvib.deck import DeckHarmonics, ParticleModel, deck_positions, deck_profile
from pneuvib.deck.conveying_sensitivity import HARMONIC_NAMES, ConveyingSensitivity, ConveyingVelocities
from pneuvib.deck.deck_motion import deck_harmonics_expression
from pneuvib.deck.placement_ensemble import placement_ensemble
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.optimisation.conveying_goal import ConveyingGoal
from pneuvib.linear import LinearModel
from pneuvib.steady_state.periodic_orbit import PeriodicOrbit
from test_cli import run

OMEGA = 2 * math.pi * 16.0


def random_deck(rng) -> tuple[DeckHarmonics, float, float]:
    """A deck motion with Γ in [0.5, 3.2], an elliptic path and a slope of up to ±0.1 rad; μ and e."""
    slope = rng.uniform(-0.1, 0.1)
    normal = rng.uniform(0.5, 3.2) * 9.81 * math.cos(slope) / OMEGA**2
    harmonics = DeckHarmonics(normal * rng.uniform(0.2, 2.0), rng.uniform(-3, 3), normal, rng.uniform(-3, 3), OMEGA, slope)
    return harmonics, rng.uniform(0.2, 1.0), float(rng.choice([0.0, 0.3]))


def central_differences(model: ParticleModel, harmonics: DeckHarmonics) -> np.ndarray:
    """∂v/∂h of the 16-placement ensemble's velocity by central differences."""

    def velocity(values):
        return placement_ensemble(model, DeckHarmonics(*values)).conveying_velocity

    values = np.array([getattr(harmonics, name) for name in HARMONIC_NAMES])
    gradient = []
    for i, name in enumerate(HARMONIC_NAMES):
        step = 1e-6 if "phase" in name or name == "inclination" else 1e-6 * abs(values[i])
        up, down = values.copy(), values.copy()
        up[i] += step
        down[i] -= step
        gradient.append((velocity(up) - velocity(down)) / (2 * step))
    return np.array(gradient)


def test_the_velocitys_derivatives_against_central_differences():
    """Every component of ∂v/∂(A_t, φ_t, A_n, φ_n, ω, α) matches central differences of the event-driven
    model to 1e-5 of the velocity scale A_n ω per unit of each input's scale; the model's events close
    the implicit cycle to 1e-8."""
    rng = np.random.default_rng(20261213)
    regimes, checked = set(), 0
    for _ in range(40):
        harmonics, mu, e = random_deck(rng)
        model = ParticleModel(mu, e)
        found = ConveyingSensitivity(model).gradient(harmonics)
        if found.gradient is None:  # chaotic: averaged, no derivative
            assert found.result.cycle is None
            continue
        reference = central_differences(model, harmonics)
        values = np.array([getattr(harmonics, name) for name in HARMONIC_NAMES])
        scales = np.where([("phase" in n or n == "inclination") for n in HARMONIC_NAMES], 1.0, np.abs(values))
        speed = harmonics.normal_amplitude * harmonics.angular_frequency
        error = np.max(np.abs(found.gradient - reference) * scales) / speed
        assert error < 1e-5, (harmonics, mu, e, found.events, found.gradient, reference)
        assert found.residual < 1e-8
        regimes.add((found.result.regime, found.result.cycle, e > 0))
        checked += 1
    assert checked >= 25
    assert {("slide", 1, True), ("hop", 1, False), ("hop", 1, True)} <= regimes
    assert any(cycle > 1 for _, cycle, _ in regimes)


def test_at_rest_the_derivative_is_zero():
    harmonics = DeckHarmonics(1e-5, 0.3, 1e-5, 0.0, OMEGA, 0.0)  # Γ 0.03, far below sliding
    found = ConveyingSensitivity(ParticleModel(0.5)).gradient(harmonics)
    assert found.result.regime == "rest" and np.all(found.gradient == 0.0)


def test_chained_through_the_periodic_orbit_against_the_whole_solve(reference_machine):
    """∂vᵢ/∂(F0, Δφ, k) by CasADi through a rootfinder on the orbit's collocation (implicit function theorem), the
    deck-point harmonics and the conveying Jacobian, against central differences of the periodic
    solve, the deck profile and the event-driven model, to 1e-4 of the largest velocity."""
    machine = reference_machine
    orbit = PeriodicOrbit(machine)
    design = np.array([370.0, 0.32, 49.0e3, *orbit.solve().parameters[3:]])
    positions = deck_positions(machine, 5)
    velocities = ConveyingVelocities(ConveyingSensitivity(ParticleModel(machine.material.friction, machine.material.restitution)), 5)
    p, x = casadi.MX.sym("p", 5), casadi.MX.sym("x", orbit.state_size)
    solver = casadi.rootfinder("orbit", "newton", casadi.Function("collocation", [x, p], [orbit.collocation(x, p)]), {"abstol": 1e-11})
    y = solver(casadi.DM(orbit.initial_guess(design)), p)
    harmonics, _ = deck_harmonics_expression(machine, y[: 3 * orbit.samples], p[4], positions)
    jacobian = np.array(casadi.Function("dv_dp", [p], [casadi.jacobian(velocities(harmonics), p)])(design))

    def profile_velocities(parameters):
        state = orbit.solve(parameters)
        omega = parameters[4]
        period = PlatformPeriod(2 * np.pi * np.arange(orbit.samples) / (orbit.samples * omega), state.samples, omega)
        profile = deck_profile(machine, period, 5)
        assert all(c.cycle is not None for c in profile.conveying)
        return profile.velocities

    scale = np.max(np.abs(profile_velocities(design)))
    for index, step in ((0, 1e-4 * design[0]), (1, 1e-5), (2, 1e-4 * design[2])):
        up, down = design.copy(), design.copy()
        up[index] += step
        down[index] -= step
        reference = (profile_velocities(up) - profile_velocities(down)) / (2 * step)
        assert np.max(np.abs(jacobian[:, index] - reference)) * abs(design[index] if index != 1 else 1.0) < 1e-4 * scale, index


def test_optimize_convey_on_the_reference_machine(capsys, reference_machine):
    """The convey problem's optimum: converged, inside the throw window and the supply limit; better
    than its start; its deck velocities reproduced by the independent ODE model; the drive 10 % from
    every natural frequency (the default resonance margin); no better design within ±2 % of Δφ and k
    that keeps that margin and the throw window, by the event-driven model (F0 stays at its supply limit)."""
    assert main(["optimize", "--problem", "convey", "--target-velocity", "0.005", "--points", "7", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    conveying = data["conveying"]
    assert data["success"] and data["problem"] == "convey"
    low, high = conveying["throw_window"]
    assert (low, high) == (1.2, 3.0)
    assert low - 1e-6 <= conveying["throw_range"][0] and conveying["throw_range"][1] <= high + 1e-6
    assert data["design"]["force_amplitude"] <= data["bounds"]["force_amplitude"][1] * (1 + 1e-9)
    assert conveying["squared_error"] < conveying["start_squared_error"]
    velocities = np.array([p["conveying_velocity"] for p in data["profile"]["points"]])
    one_way = bool(np.all(velocities > 0))  # the target is positive: toward +x
    uniform = one_way and np.max(np.abs(velocities - 0.005)) <= 0.1 * 0.005
    assert conveying["verdict"] == ("uniform" if uniform else "one-way" if one_way else "split")
    assert conveying["averaged_points"] == sum(p["cycle"] is None for p in data["profile"]["points"])
    material, slope = data["profile"]["material"], data["profile"]["deck"]["working_slope"]
    for point, v in zip(data["profile"]["points"], np.array([p["conveying_velocity"] for p in data["profile"]["points"]])):
        t, n = point["tangential"], point["normal"]
        reference, _ = ReferenceParticle(
            t["amplitude"],
            t["phase"],
            n["amplitude"],
            n["phase"],
            2 * math.pi * data["profile"]["frequency"],
            slope,
            material["friction"],
            material["restitution"],
        ).run(periods=40, average=20)
        assert abs(v - reference) <= (0.02 * abs(reference) if abs(reference) >= 0.05 else 1e-3), (point["position"], v, reference)
    # the neighbourhood: the objective by the event-driven model on the periodic orbit
    machine = reference_machine
    goal = ConveyingGoal(0.005, points=7)
    orbit = PeriodicOrbit(machine)
    optimum = np.array([data["design"][name] for name in ("force_amplitude", "phase_offset", "stiffness")])
    rest = orbit.solve().parameters[3:]

    def objective(design):  # (the squared error, whether every throw number is inside the window)
        state = orbit.solve(np.r_[design, rest])
        omega = rest[1]
        period = PlatformPeriod(2 * np.pi * np.arange(orbit.samples) / (orbit.samples * omega), state.samples, omega)
        profile = deck_profile(machine, period, goal.points)
        throws = np.array([point.throw_number for point in profile.points])
        return goal.squared_error(profile.velocities, profile.positions), bool(np.all((low <= throws) & (throws <= high)))

    def resonance_margin(design):  # the drive's distance from the nearest natural frequency, scipy's generalised eigh
        modes = LinearModel(machine, np.r_[design, rest]).modes()
        return float(np.min(np.abs(modes.drive_frequency - modes.frequencies) / modes.frequencies))

    best, _ = objective(optimum)
    assert best == pytest.approx(conveying["squared_error"], rel=1e-6)
    assert resonance_margin(optimum) >= 0.1 - 1e-6  # the default margin, held
    probes = [optimum * np.where(np.arange(3) == index, 1 + sign * 0.02, 1.0) for index in (1, 2) for sign in (-1, 1)]
    probes.append(optimum * [0.98, 1.0, 1.0])
    compared = 0
    for probe in probes:  # no better design that keeps the margin and the throw window
        error, inside = objective(probe)
        if inside and resonance_margin(probe) >= 0.1:
            assert error >= best - 1e-6, probe
            compared += 1
    assert compared >= 1  # the margin and the throw window both bind: half the probes leave one of them


@pytest.mark.parametrize(
    "arguments, key",
    [
        (["--problem", "convey", "--throw-window", "3:1"], "--throw-window"),
        (["--problem", "convey", "--throw-window", "high"], "--throw-window"),
        (["--problem", "convey", "--target-velocity", "0"], "--target-velocity"),
        (["--problem", "convey", "--points", "1"], "--points"),
        (["--problem", "paper", "--target-velocity", "0.1"], "--target-velocity"),
        (["--problem", "target", "--throw-window", "1:2"], "--throw-window"),
        (["--problem", "convey", "--verify-grid", "3"], "--verify-grid"),
    ],
)
def test_bad_convey_options_exit_2(arguments, key):
    completed = run("optimize", *arguments)
    assert completed.returncode == 2 and key in completed.stderr and "Traceback" not in completed.stderr, completed.stderr


def test_optimize_convey_with_a_machine_value(capsys):
    """The convey problem takes the machine's own values too: a mirrored platform pivot."""
    assert (
        main(
            [
                "optimize",
                "--problem",
                "convey",
                "--points",
                "5",
                "--target-velocity",
                "0.005",
                "--starts",
                "1",
                "--mirror",
                "--vary",
                "drive.force_amplitude,drive.phase_offset,supports.stiffness,legs.leg2.platform_x",
                "--json",
            ]
        )
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert data["success"] and set(data["machine_values"]) == {"legs.leg2.platform_x"}
    assert data["overrides"]["legs.leg5.platform_x"] == -data["overrides"]["legs.leg2.platform_x"]
    assert data["conveying"]["throw_range"][0] >= 1.2 - 1e-6
