"""Material on the deck: the particle model against closed forms and an independent event-driven
model, the deck-point motion against a hand-written platform model, and the convey command."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from conveying_reference import ReferenceParticle
from pneuvib.cli.main import main
from pneuvib.deck import DeckHarmonics, ParticleModel
from reduced_platform_model import ReducedPlatformModel
from test_cli import run

OMEGA = 2 * math.pi * 16
G = 9.81


def straight_line(throw, angle=math.radians(30), phase=0.4, slope=0.0):
    """A deck point moving on a straight line at ``angle`` to the deck with throw number ``throw``."""
    normal = throw * G * math.cos(slope) / OMEGA**2
    return DeckHarmonics(normal / math.tan(angle), phase, normal, phase, OMEGA, slope)


def flight_equation(throw):
    """(φ0, φ1): take-off where sin φ0 = 1/Γ and landing at the first root φ1 > φ0 of the gap
    sin φ0 − sin φ + (φ − φ0) cos φ0 − (φ − φ0)² / (2Γ), φ from the normal displacement's upward zero."""
    start = math.asin(1.0 / throw)

    def gap(phi):
        return math.sin(start) - math.sin(phi) + (phi - start) * math.cos(start) - (phi - start) ** 2 / (2 * throw)

    grid = start + 1e-6 + np.arange(4000) * 0.005
    a, b = next((a, b) for a, b in zip(grid, grid[1:]) if gap(a) > 0 >= gap(b))
    return start, brentq(gap, a, b, xtol=1e-14)


@pytest.mark.parametrize("throw", [0.3, 0.6, 0.95])
def test_no_flight_below_throw_number_one(throw):
    for mu in (0.2, 1.0):
        result = ParticleModel(mu).convey(straight_line(throw))
        assert result.flight_fraction == 0.0 and result.regime in ("rest", "slide") and result.takeoff_phase is None


@pytest.mark.parametrize("throw", [1.2, 1.8, 2.5, 3.2])
def test_straight_line_drive_against_the_closed_forms(throw):
    """Take-off where sin φ0 = 1/Γ; with e = 0 the flight fraction (φ1 − φ0)/2π; at μ = 1e4 the
    throw regime's velocity v / (a ω cos β) = (φ1 − φ0)² / (4πΓ) (0.1 %)."""
    harmonics = straight_line(throw)
    result = ParticleModel(1e4).convey(harmonics)
    start, landing = flight_equation(throw)
    phi0 = result.takeoff_phase + harmonics.normal_phase + math.pi / 2  # φ from the upward zero of u_n
    assert math.sin(phi0) == pytest.approx(1.0 / throw, abs=1e-9)
    assert result.flight_fraction == pytest.approx((landing - start) / (2 * math.pi), rel=1e-7)
    amplitude = math.hypot(harmonics.tangential_amplitude, harmonics.normal_amplitude)
    beta = math.atan2(harmonics.normal_amplitude, harmonics.tangential_amplitude)
    expected = (landing - start) ** 2 / (4 * math.pi * throw) * amplitude * OMEGA * math.cos(beta)
    assert result.conveying_velocity == pytest.approx(expected, rel=1e-3)
    assert result.regime == "hop" and result.cycle == 1


CASES = [
    (throw, mu, e, slope)
    for throw in (0.5, 1.5, 2.5, 3.2)
    for mu in (0.2, 0.5, 1.0)
    for e in (0.0, 0.3)
    for slope in (0.0, math.radians(5))
]


@pytest.mark.parametrize("throw, mu, e, slope", CASES[::3] + [CASES[-1]])
def test_the_particle_model_against_an_independent_one(throw, mu, e, slope):
    """An elliptic deck motion on flat and inclined decks: the independent ODE-and-events model
    reproduces the velocity within 2 %, or 1 mm/s below 50 mm/s (periodic regimes; a chaotic one
    is averaged, and its mean scatters by a few per cent between windows)."""
    normal = throw * G * math.cos(slope) / OMEGA**2
    harmonics = DeckHarmonics(0.6 * normal, 0.3, normal, 1.9, OMEGA, slope)
    result = ParticleModel(mu, e).convey(harmonics)
    if result.cycle is None:
        pytest.skip("chaotic: averages of two models over finite windows differ by their scatter")
    reference, _ = ReferenceParticle(0.6 * normal, 0.3, normal, 1.9, OMEGA, slope, mu, e).run(periods=40, average=20)
    v = result.conveying_velocity
    assert abs(v - reference) <= (0.02 * abs(reference) if abs(reference) >= 0.05 else 1e-3), (v, reference)


def test_deck_points_against_a_hand_written_platform(massless_legs_machine, capsys):
    """The deck-point harmonics that convey --json reports, against the hand-written rigid platform
    on massless legs, its deck points worked out by hand (0.5 %)."""
    from scipy.integrate import solve_ivp

    machine = massless_legs_machine
    hand = ReducedPlatformModel(machine)
    period = 2 * math.pi / hand.omega
    times = 13 * period + period * np.arange(256) / 256
    solution = solve_ivp(hand.rhs, (0, 14 * period), [0, hand.height, 0, 0, 0, 0], method="DOP853", t_eval=times, rtol=1e-11, atol=1e-13)
    x, z, tilt = solution.y[:3]
    height = machine.platform.thickness / 2  # the deck: the platform's top face, level on it
    slope = tilt.mean()
    tangent, normal = np.array([math.cos(slope), math.sin(slope)]), np.array([-math.sin(slope), math.cos(slope)])
    assert main(["convey", "--json", "--points", "5", "--set", "leg_masses.cylinder=1e-6", "--set", "leg_masses.piston=1e-6"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [p["position"] for p in data["points"]] == pytest.approx(np.linspace(-0.425, 0.425, 5))
    for point in data["points"]:
        s = point["position"]
        world = np.column_stack([x + s * np.cos(tilt) - height * np.sin(tilt), z + s * np.sin(tilt) + height * np.cos(tilt)])
        for axis, key in ((tangent, "tangential"), (normal, "normal")):
            coefficient = 2 * np.mean((world @ axis) * np.exp(-1j * hand.omega * solution.t))
            assert point[key]["amplitude"] == pytest.approx(abs(coefficient), rel=5e-3)
            assert math.remainder(point[key]["phase"] - np.angle(coefficient), 2 * math.pi) == pytest.approx(0.0, abs=5e-3)
        throw = point["normal"]["amplitude"] * hand.omega**2 / (G * math.cos(data["deck"]["working_slope"]))
        assert point["throw_number"] == pytest.approx(throw, rel=1e-9)


def test_convey_json_and_the_reference_machines_deck(capsys, tmp_path):
    """The reference machine's ends move about 2.6 times as much normal to the deck as its centre,
    and its two halves convey in opposite directions: one split near the middle."""
    plot = tmp_path / "deck.png"
    assert main(["convey", "--json", "--plot", str(plot)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) >= {
        "deck",
        "material",
        "frequency",
        "points",
        "mean_conveying_velocity",
        "splits",
        "residence_time",
        "screening",
        "wall_s",
    }
    assert set(data["deck"]) >= {"inclination", "height", "length"} and set(data["material"]) == {
        "friction",
        "restitution",
        "particle_size",
    }
    points = data["points"]
    assert len(points) == 21
    for point in points:
        assert set(point) >= {"position", "tangential", "normal", "throw_number", "regime", "flight_fraction", "conveying_velocity"}
        assert point["regime"] in ("rest", "slide", "hop", "multi-period")
    normal = [p["normal"]["amplitude"] for p in points]
    assert normal[0] / normal[10] > 2 and normal[-1] / normal[10] > 2
    assert points[0]["conveying_velocity"] < 0 < points[-1]["conveying_velocity"]
    assert len(data["splits"]) == 1 and data["splits"][0]["kind"] == "split" and abs(data["splits"][0]["position"]) < 0.1
    assert data["residence_time"] is None and data["screening"] is None
    assert plot.stat().st_size > 20_000


def test_a_one_way_deck_gives_a_residence_time_and_screening(capsys):
    """Actuators nearly in phase (little rocking) and the deck's +x end lower: everything flows toward +x,
    with a residence time ∫ ds/|v| and Gaudin's screening."""
    overrides = [
        "--set",
        "drive.phase_offset=0.3",
        "--set",
        "deck.inclination=-0.15",
        "--set",
        "screen.aperture=0.004",
        "--set",
        "screen.wire_diameter=0.001",
        "--points",
        "11",
        "--json",
    ]
    assert main(["convey", *overrides]) == 0
    data = json.loads(capsys.readouterr().out)
    v = np.array([p["conveying_velocity"] for p in data["points"]])
    s = np.array([p["position"] for p in data["points"]])
    assert np.all(v > 0) and not data["splits"]
    assert data["residence_time"] == pytest.approx(np.trapezoid(1 / np.abs(v), s), rel=1e-12)
    screening = data["screening"]
    assert screening["passage_probability"] == pytest.approx(((0.004 - 0.002) / (0.004 + 0.001)) ** 2)
    landings = np.trapezoid(np.array([p["landings_per_period"] for p in data["points"]]) * 16 / np.abs(v), s)
    assert screening["landings"] == pytest.approx(landings, rel=1e-12)
    assert screening["passing_fraction"] == pytest.approx(1 - (1 - screening["passage_probability"]) ** landings, rel=1e-12)


@pytest.mark.parametrize(
    "override, key",
    [
        ("material.friction=0", "material.friction"),
        ("material.friction=-0.3", "material.friction"),
        ("material.restitution=1", "material.restitution"),
        ("material.restitution=-0.1", "material.restitution"),
        ("deck.length=1.2", "deck.length"),
    ],
)
def test_bad_material_and_deck_exit_2(override, key):
    completed = run("convey", "--set", override)
    assert completed.returncode == 2 and key in completed.stderr and "Traceback" not in completed.stderr
    assert "expected" in completed.stderr


def test_an_aperture_not_larger_than_the_particle_exits_2():
    completed = run("convey", "--set", "screen.aperture=0.002", "--set", "screen.wire_diameter=0.001")
    assert completed.returncode == 2 and "screen.aperture" in completed.stderr and "material.particle_size" in completed.stderr


@pytest.mark.parametrize(
    "overrides",
    [
        ["--set", "drive.force_amplitude=420"],
        [
            "--set",
            "drive.force_amplitude=300",
            "--set",
            "deck.inclination=0.05",
            "--set",
            "material.friction=0.3",
            "--set",
            "material.restitution=0.3",
        ],
    ],
)
def test_every_reported_point_against_the_independent_model(capsys, overrides):
    """From the deck motion convey --json reports (Γ up to 3.2): every point's conveying velocity
    within 2 %, or 1 mm/s below 50 mm/s, by the independent model (chaotic points aside)."""
    assert main(["convey", "--json", "--points", "7", *overrides]) == 0
    data = json.loads(capsys.readouterr().out)
    material, slope = data["material"], data["deck"]["working_slope"]
    checked = 0
    for point in data["points"]:
        if point["cycle"] is None or not point["throw_number"] <= 3.2:
            continue
        t, n = point["tangential"], point["normal"]
        reference, _ = ReferenceParticle(
            t["amplitude"],
            t["phase"],
            n["amplitude"],
            n["phase"],
            2 * math.pi * data["frequency"],
            slope,
            material["friction"],
            material["restitution"],
        ).run(periods=40, average=20)
        v = point["conveying_velocity"]
        assert abs(v - reference) <= (0.02 * abs(reference) if abs(reference) >= 0.05 else 1e-3), (point["position"], v, reference)
        checked += 1
    assert checked >= 5
