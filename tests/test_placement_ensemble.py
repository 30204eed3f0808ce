"""Material placed at every phase (#26): the placement ensemble's motions and shares against the
independent ODE particle model (tests/conveying_reference.py) started at the same phases, the
work shared between placements against placements followed alone, the ensemble's exact gradient
against central differences, and the CLI's keys."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conveying_reference import ReferenceParticle
from pneuvib.deck import DeckHarmonics, ParticleModel
from pneuvib.deck.conveying_sensitivity import HARMONIC_NAMES, ConveyingSensitivity
from pneuvib.deck.placement_ensemble import placement_ensemble
from pneuvib.exceptions import InputError
from test_cli import run

OMEGA = 2.0 * math.pi * 16.0
NORMAL = 2.2 * 9.81 / OMEGA**2  # Γ = 2.2 on a level deck
# a bouncing deck point (e = 0.3) with two period-2 motions: 62.4 mm/s from 7 of 8 phases, 20.8 from 1
MULTISTABLE = DeckHarmonics(0.4 * NORMAL, 2.1, NORMAL, 1.6, OMEGA, 0.05)
MU, E = 0.3, 0.3


def test_a_multistable_point_against_the_independent_model():
    """Each placement phase's motion by the ODE model (DOP853 with event functions, shares no code):
    the same motions, the same phases reaching each, velocities to 2e-9 of the deck's speed
    (measured: 2e-10)."""
    placements = 8
    ensemble = placement_ensemble(ParticleModel(MU, E), MULTISTABLE, placements)
    assert ensemble.multistable and len(ensemble.attractors) == 2
    speed = MULTISTABLE.normal_amplitude * OMEGA
    reference = {}
    for j in range(placements):
        phase = 2.0 * math.pi * j / placements
        velocity, _ = ReferenceParticle(*(getattr(MULTISTABLE, name) for name in HARMONIC_NAMES), MU, E).run(
            periods=30, average=10, start=phase / OMEGA
        )
        reference[phase] = velocity
    for attractor in ensemble.attractors:
        for phase in attractor.placement_phases:
            assert abs(reference[phase] - attractor.conveying_velocity) < 2e-9 * speed, (phase, reference[phase], attractor)
        assert attractor.share == pytest.approx(len(attractor.placement_phases) / placements, abs=1e-15)
    velocities = sorted(a.conveying_velocity for a in ensemble.attractors)
    assert velocities[1] - velocities[0] > 0.1 * speed  # two motions, far apart
    shares = [a.share for a in ensemble.attractors]
    assert shares == [7 / 8, 1 / 8]
    weighted = sum(reference.values()) / placements
    assert ensemble.conveying_velocity == pytest.approx(weighted, abs=2e-9 * speed)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_shared_work_changes_no_placements_motion(seed):
    """A placement that joins a motion at a stick's end or a regime's period-boundary state reaches
    the motion it reaches when followed alone."""
    rng = np.random.default_rng(seed)
    for _ in range(4):
        normal = rng.uniform(0.8, 3.0) * 9.81 / OMEGA**2
        harmonics = DeckHarmonics(
            normal * rng.uniform(0.2, 1.5), rng.uniform(-3, 3), normal, rng.uniform(-3, 3), OMEGA, rng.uniform(-0.1, 0.1)
        )
        model = ParticleModel(rng.uniform(0.2, 0.8), float(rng.choice([0.0, 0.3])), max_periods=200)
        ensemble = placement_ensemble(model, harmonics, 12)
        speed = normal * OMEGA
        for attractor in ensemble.attractors:
            for phase in attractor.placement_phases:
                alone = model.convey(harmonics, start=phase / OMEGA)
                assert alone.regime == attractor.regime and alone.cycle == attractor.cycle
                if alone.cycle is not None:
                    assert alone.conveying_velocity == pytest.approx(attractor.conveying_velocity, abs=1e-6 * speed)


def test_the_ensembles_gradient_holds_the_shares():
    """At the multistable point, Σ share × each motion's exact gradient against central differences of
    the ensemble's velocity (the shares do not change within the steps), to 1e-6 of A_n ω per unit
    of each input's scale (measured: 9e-8)."""
    model = ParticleModel(MU, E)
    found = ConveyingSensitivity(model, placements=8).gradient(MULTISTABLE)
    assert found.result.multistable and found.gradient is not None
    values = np.array([getattr(MULTISTABLE, name) for name in HARMONIC_NAMES])
    reference = []
    for i, name in enumerate(HARMONIC_NAMES):
        step = 1e-6 if "phase" in name or name == "inclination" else 1e-6 * abs(values[i])
        up, down = values.copy(), values.copy()
        up[i] += step
        down[i] -= step
        high, low = (placement_ensemble(model, DeckHarmonics(*v), 8) for v in (up, down))
        assert [a.share for a in high.attractors] == [a.share for a in low.attractors] == [7 / 8, 1 / 8]
        reference.append((high.conveying_velocity - low.conveying_velocity) / (2 * step))
    scales = np.where([("phase" in n or n == "inclination") for n in HARMONIC_NAMES], 1.0, np.abs(values))
    error = np.max(np.abs(found.gradient - np.array(reference)) * scales) / (MULTISTABLE.normal_amplitude * OMEGA)
    assert error < 1e-6, (found.gradient, reference)


def test_one_placement_is_the_particle_placed_at_t0():
    model = ParticleModel(MU, E)
    ensemble = placement_ensemble(model, MULTISTABLE, 1)
    assert not ensemble.multistable and ensemble.conveying_velocity == model.convey(MULTISTABLE).conveying_velocity
    with pytest.raises(InputError, match="placements"):
        placement_ensemble(model, MULTISTABLE, 0)


def test_the_cli():
    completed = run("convey", "--points", "3", "--placements", "4", "--json")
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert data["placements"] == 4 and isinstance(data["multistable_points"], list)
    for point in data["points"]:
        assert isinstance(point["multistable"], bool) and point["multistable"] == (len(point["attractors"]) > 1)
        assert set(point["attractors"][0]) >= {"conveying_velocity", "share", "cycle", "regime"}
        assert sum(a["share"] for a in point["attractors"]) == pytest.approx(1.0, abs=1e-12)
        assert point["conveying_velocity"] == pytest.approx(
            sum(a["share"] * a["conveying_velocity"] for a in point["attractors"]), abs=1e-12
        )
    completed = run("convey", "--placements", "0")
    assert completed.returncode == 2 and "--placements" in completed.stderr and "Traceback" not in completed.stderr
