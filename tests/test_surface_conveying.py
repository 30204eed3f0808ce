"""Conveying on a spatial machine's deck surface (#16): the 2-D particle model against the planar
closed-form model where nothing moves across the deck, its isotropy on a level deck, the deck
points' motion against the planar deck's, and the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pneuvib.deck.deck_motion import deck_motion
from pneuvib.deck.particle_model import GRAVITY, DeckHarmonics, ParticleModel
from pneuvib.deck.surface_motion import surface_harmonics
from pneuvib.deck.placement_ensemble import placement_ensemble
from pneuvib.deck.surface_particle_model import SurfaceHarmonics, SurfaceParticleModel
from pneuvib.deck.surface_transport import surface_transport
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.exceptions import InputError
from pneuvib.linear import LinearModel
from test_cli import run

OMEGA = 2.0 * math.pi * 16.0
CASES = [  # A_t, φ_t, A_n, φ_n, α, e: a hop, a slide on a slope, a 4-period bouncing regime, rest
    (1e-3, 0.0, 1.2e-3, 1.2, 0.0, 0.0),
    (1.5e-3, 0.3, 0.5e-3, -0.8, 0.05, 0.0),
    (1e-3, 0.0, 2.0e-3, 1.0, 0.0, 0.3),
    (0.2e-3, 0.0, 0.1e-3, 0.5, 0.0, 0.0),
]


@pytest.mark.parametrize("case", CASES)
def test_the_planar_closed_form_model_where_nothing_moves_across(case):
    """Slides integrated numerically, flights and sticks in closed form: the planar model's regime,
    cycle, flight fraction and velocity (measured: 1e-12 for hops, 2e-6 for slides)."""
    at, pt, an, pn, slope, e = case
    planar = ParticleModel(0.5, e).convey(DeckHarmonics(at, pt, an, pn, OMEGA, slope))
    surface = SurfaceParticleModel(0.5, e).convey(
        SurfaceHarmonics(
            np.array([at * np.exp(1j * pt), 0.0, an * np.exp(1j * pn)]),
            OMEGA,
            np.array([-GRAVITY * math.sin(slope), 0.0, -GRAVITY * math.cos(slope)]),
        )
    )
    assert surface.regime == planar.regime and surface.cycle == planar.cycle
    assert surface.flight_fraction == pytest.approx(planar.flight_fraction, abs=1e-9)
    assert surface.velocity[0] == pytest.approx(planar.conveying_velocity, rel=2e-5, abs=1e-9) and surface.velocity[1] == 0.0
    assert surface.landings_per_period == planar.landings_per_period


@pytest.mark.parametrize("case", CASES[:3])
def test_placements_reach_the_planar_models_motions_where_nothing_moves_across(case):
    """Placed at rest at 8 phases: the planar ensemble's attractors (regime, cycle, share) and its
    share-weighted velocity, flight fraction and landings."""
    at, pt, an, pn, slope, e = case
    planar = placement_ensemble(ParticleModel(0.5, e), DeckHarmonics(at, pt, an, pn, OMEGA, slope), 8)
    harmonics = SurfaceHarmonics(
        np.array([at * np.exp(1j * pt), 0.0, an * np.exp(1j * pn)]),
        OMEGA,
        np.array([-GRAVITY * math.sin(slope), 0.0, -GRAVITY * math.cos(slope)]),
    )
    surface = placement_ensemble(SurfaceParticleModel(0.5, e), harmonics, 8)
    assert [(a.regime, a.cycle, a.share) for a in surface.attractors] == [(a.regime, a.cycle, a.share) for a in planar.attractors]
    assert surface.conveying_velocity[0] == pytest.approx(planar.conveying_velocity, rel=2e-5, abs=1e-9)
    assert surface.conveying_velocity[1] == 0.0
    assert surface.flight_fraction == pytest.approx(planar.flight_fraction, abs=1e-9)
    assert surface.landings_per_period == pytest.approx(planar.landings_per_period, abs=1e-12)


def test_placements_that_share_a_stick_end_reach_what_each_reaches_alone():
    """The ensemble's shared stick ends (junctions) against each placement followed in full on its
    own, on decks that move across too: the same regime, cycle and figures for every placement."""
    model = SurfaceParticleModel(0.5, 0.3)
    for coefficients in ([1e-3, 0.5e-3 * np.exp(0.7j), 1.2e-3 * np.exp(1.2j)], [1.5e-3 * np.exp(0.3j), 0.8e-3, 0.5e-3 * np.exp(-0.8j)]):
        harmonics = SurfaceHarmonics(np.array(coefficients), OMEGA, np.array([-0.5, 0.0, -GRAVITY]))
        ensemble = placement_ensemble(model, harmonics, 8)
        for attractor in ensemble.attractors:
            for phase in attractor.placement_phases:
                alone = model.convey(harmonics, start=phase / OMEGA)
                assert (alone.regime, alone.cycle) == (attractor.regime, attractor.cycle)
                assert np.allclose(alone.velocity, attractor.conveying_velocity, rtol=0.0, atol=model.same_velocity * harmonics.speed)
                assert alone.landings_per_period == attractor.result.landings_per_period


def test_transport_over_a_deck_against_closed_forms():
    """Streamlines of fields written here: v₁ = a + b s along the deck, τ = ln((a + b s₁)/(a + b s₀))/b
    in every lane; a drift across, v₂ = c, carrying the lanes into the side (w = min(w₀ + c (s − s₀)/v₁,
    W)), with landings L = λ (w + W) growing across, n = ∫ f L/v₁ ds piecewise; a field whose v₁ changes
    sign has no crossing, and its split where the across-mean passes zero."""
    along, across = np.linspace(-0.4, 0.4, 9), np.linspace(-0.2, 0.2, 5)
    a, b, frequency = 0.1, 0.05, 16.0
    velocities = np.zeros((9, 5, 2))
    velocities[..., 0] = (a + b * along)[:, None]
    found = surface_transport(along, across, velocities, np.ones((9, 5)), frequency, 0.2)
    expected = math.log((a + 0.4 * b) / (a - 0.4 * b)) / b
    assert found.residence_times == pytest.approx(np.full(5, expected), rel=1e-6)
    assert found.screening.landings == pytest.approx(frequency * expected, rel=1e-6)
    assert found.screening.passing_fraction == pytest.approx(1.0 - 0.8 ** (frequency * expected), rel=1e-6)
    assert found.exits == pytest.approx(across) and found.splits == ()

    v1, c, rate = 0.1, 0.02, 5.0
    velocities = np.zeros((9, 5, 2))
    velocities[..., 0], velocities[..., 1] = v1, c
    landings = rate * (across + 0.2)[None, :].repeat(9, axis=0)
    found = surface_transport(along, across, velocities, landings, frequency, 0.1)

    def landings_by_hand(w0):  # ∫ f λ (w(s) + W) / v₁ ds with w reaching the side W = 0.2 at s_hit
        hit = min(-0.4 + (0.2 - w0) * v1 / c, 0.4)
        drifting = (w0 + 0.2) * (hit + 0.4) + 0.5 * c / v1 * (hit + 0.4) ** 2
        return frequency * rate / v1 * (drifting + 0.4 * (0.4 - hit))

    assert found.residence_times == pytest.approx(np.full(5, 0.8 / v1), rel=1e-12)
    assert found.exits == pytest.approx([-0.2 + 0.8 * c / v1, -0.1 + 0.8 * c / v1, 0.8 * c / v1, 0.2, 0.2], abs=1e-12)
    passing = [1.0 - 0.9 ** landings_by_hand(w0) for w0 in across]
    assert found.screening.passing_fraction == pytest.approx(np.mean(passing), rel=1e-4)

    velocities[..., 0] = along[:, None] - 0.1
    found = surface_transport(along, across, velocities, landings, frequency, 0.1)
    assert found.residence_time is None and found.screening is None
    assert [(split.position, split.kind) for split in found.splits] == [(pytest.approx(0.1), "split")]


def test_coulomb_friction_is_isotropic_on_a_level_deck():
    """The deck's tangential motion turned by θ in its plane turns the conveying velocity by θ."""
    coefficients = np.array([1e-3 * np.exp(0.2j), 0.4e-3 * np.exp(1.1j), 1.1e-3 * np.exp(1.3j)])
    gravity = np.array([0.0, 0.0, -GRAVITY])
    model = SurfaceParticleModel(0.4, 0.2)
    first = model.convey(SurfaceHarmonics(coefficients, OMEGA, gravity))
    turn = 0.7
    rotation = np.array([[math.cos(turn), -math.sin(turn)], [math.sin(turn), math.cos(turn)]])
    turned = model.convey(SurfaceHarmonics(np.r_[rotation @ coefficients[:2], coefficients[2]], OMEGA, gravity))
    assert first.regime == turned.regime == "hop" and first.speed > 1e-3
    assert np.allclose(turned.velocity, rotation @ first.velocity, rtol=1e-7, atol=1e-10)
    with pytest.raises(InputError, match="material.friction"):
        SurfaceParticleModel(0.0)


def test_the_deck_points_move_as_the_planar_decks(reference_machine):
    """The planar machine's steady poses (x, z, γ), which the surface model reads in the world as
    (x, 0, z, 0, −γ, 0) (its layout's world map): on the deck's centre line the spatial deck's
    motion is the planar deck's, nothing across it, and gravity's components are the planar slope's."""
    machine = reference_machine.with_overrides({"deck.inclination": 0.1})
    response = LinearModel(machine).response()
    period = PlatformPeriod.from_harmonics(response.equilibrium, response.amplitudes, machine.drive.angular_frequency, samples=32)
    positions = np.array([-0.4, -0.1, 0.3])
    planar = deck_motion(machine, period, positions)
    spatial = surface_harmonics(machine, period.poses, machine.drive.angular_frequency, np.column_stack([positions, np.zeros(3)]))
    for ours, theirs in zip(spatial, planar):
        h = theirs.harmonics
        assert abs(ours.coefficients[0]) == pytest.approx(h.tangential_amplitude, rel=1e-12)
        assert abs(ours.coefficients[2]) == pytest.approx(h.normal_amplitude, rel=1e-12)
        assert np.angle(ours.coefficients[[0, 2]]) == pytest.approx([h.tangential_phase, h.normal_phase], abs=1e-10)
        assert abs(ours.coefficients[1]) < 1e-15
        assert ours.gravity == pytest.approx([-GRAVITY * math.sin(h.inclination), 0.0, -GRAVITY * math.cos(h.inclination)], abs=1e-12)
        assert ours.throw_number == pytest.approx(h.throw_number, rel=1e-12)


def test_the_cli(tmp_path):
    plot = tmp_path / "deck.png"
    completed = run("convey", "--machine", "hexapod", "--points", "2", "--across", "1", "--json", "--plot", str(plot))
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert data["method"] == "periodic" and len(data["points"]) == 2
    assert set(data["points"][0]) >= {"position", "amplitude", "throw_number", "regime", "conveying_velocity"}
    assert len(data["points"][0]["conveying_velocity"]) == 2 and len(data["mean_conveying_velocity"]) == 2
    planar = json.loads(run("convey", "--points", "2", "--placements", "2", "--json").stdout)
    assert set(data) >= set(planar) and set(data["deck"]) >= set(planar["deck"])
    assert data["placements"] == 16 and all(len(point["attractors"]) >= 1 for point in data["points"])
    assert plot.stat().st_size > 10_000  # the deck's plan with the velocities, and along the deck per row
    for argv, name in (
        (["--machine", "hexapod", "--plot", "x.txt"], "--plot"),
        (["--across", "2"], "--across"),
        (["--machine", "hexapod", "--across", "0"], "--across"),
    ):
        completed = run("convey", *argv)
        assert completed.returncode == 2 and name in completed.stderr and "Traceback" not in completed.stderr, argv
