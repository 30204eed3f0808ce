"""What the viewer plays: legs drawn assembled at any length, and magnification capped where the
picture stops being readable (no browser needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pneuvib.model import MachineModel
from pneuvib.model.assembly import closure_violation
from pneuvib.viewer.leg_drawing import LegDrawing
from pneuvib.viewer.playback import MAX_SHOWN_DISPLACEMENT, MAX_SHOWN_TILT, Playback


@pytest.fixture(scope="module")
def model(reference_machine):
    return MachineModel(reference_machine)


@pytest.mark.parametrize("fraction", [-0.5, -0.05, 0.0, 0.05, 0.3, 1.0, 3.0])
def test_a_leg_is_drawn_assembled_at_any_stroke(model, fraction):
    """Barrel from the base pivot, rod to the platform pivot, overlapping, whatever the stroke."""
    leg = model.layout.legs[0]
    stroke = fraction * leg.reference_length
    drawing = LegDrawing.at_stroke(leg, stroke)
    length = leg.reference_length + stroke
    barrel = (drawing.barrel_centre - drawing.scale * leg.barrel_length / 2, drawing.barrel_centre + drawing.scale * leg.barrel_length / 2)
    rod_length = drawing.scale * (leg.reference_length - leg.rod_start)
    rod = (stroke + drawing.rod_centre - rod_length / 2, stroke + drawing.rod_centre + rod_length / 2)  # along the leg from its base pivot
    assert barrel[0] == pytest.approx(0.0, abs=1e-12)  # on the base pivot
    assert rod[1] == pytest.approx(length)  # on the platform pivot
    assert barrel[1] - rod[0] == pytest.approx(0.1 * length)  # they overlap by a tenth of the leg
    assert stroke + drawing.head_position == pytest.approx(rod[0])


def test_a_large_magnification_is_capped_with_notes_and_stays_assembled(model):
    period = np.linspace(0.0, 1.0 / 16, 16, endpoint=False)
    theta = 2 * math.pi * 16 * period
    poses = np.column_stack([0.9e-3 * np.cos(theta), 0.25 + 1.4e-3 * np.sin(theta), 8e-3 * np.cos(theta + 0.3)])
    playback = Playback.from_poses(model, period, poses, centre=np.array([0.0, 0.25, 0.0]), magnification=1000)
    swing = playback.cm_path - [0.0, 0.25]
    assert np.max(np.linalg.norm(swing, axis=1)) == pytest.approx(MAX_SHOWN_DISPLACEMENT * 0.25)
    tilts = np.array([model.platform_pose(q)[2] for q in playback.configurations])
    assert np.max(np.abs(tilts)) == pytest.approx(MAX_SHOWN_TILT)
    assert len(playback.notes) == 2 and "tilt" in playback.notes[0] and "×1000" in playback.notes[0]
    assert "tilt ×" in playback.caption(1 / 20)
    data = model.model.createData()
    assert max(np.max(np.abs(closure_violation(model.chain, data, q))) for q in playback.configurations) < 1e-9


def test_a_small_magnification_is_not_capped(model):
    period = np.linspace(0.0, 1.0 / 16, 8, endpoint=False)
    poses = np.column_stack([1e-3 * np.cos(2 * math.pi * 16 * period), np.full(8, 0.25), np.zeros(8)])
    playback = Playback.from_poses(model, period, poses, magnification=10)
    assert playback.notes == () and playback.tilt_magnification == playback.translation_magnification == 10
    assert "displacements ×10" in playback.caption(1.0)


def test_particles_ride_on_the_deck_with_the_particle_models_own_motion(reference_machine, model):
    from pneuvib.deck import DeckHarmonics, ParticleModel, deck_motion
    from pneuvib.steady_state import steady_state_of

    steady = steady_state_of(reference_machine, "periodic")
    period = steady.period
    playback = Playback.from_poses(model, period.times, period.poses, magnification=20).with_particles(reference_machine, period, 3)
    assert playback.particles.shape == (len(period.times), 3, 2)
    positions = np.array([-0.2125, 0.0, 0.2125])  # three particles between the deck's ends
    point = deck_motion(reference_machine, period, positions)[2]
    along, gap, result = ParticleModel(0.5).trajectory(point.harmonics, period.times)
    assert isinstance(point.harmonics, DeckHarmonics) and result.regime == "hop"
    height, slope = reference_machine.platform.thickness / 2, point.harmonics.inclination
    poses = playback.poses
    deck = np.column_stack(
        [
            poses[:, 0] + 0.2125 * np.cos(poses[:, 2]) - height * np.sin(poses[:, 2]),
            poses[:, 1] + 0.2125 * np.sin(poses[:, 2]) + height * np.cos(poses[:, 2]),
        ]
    )
    expected = deck + 20 * (np.outer(along, [math.cos(slope), math.sin(slope)]) + np.outer(gap, [-math.sin(slope), math.cos(slope)]))
    assert playback.particles[:, 2] == pytest.approx(expected, abs=1e-12)
    assert np.any(gap > 0) and np.any(gap == 0)  # it flies and lands within the period
    assert Playback.from_poses(model, period.times, period.poses).with_particles(reference_machine, period, 0).particles is None


def test_particles_ride_on_a_spatial_deck_with_the_surface_models_own_motion():
    """The hexapod: each particle, taken back into the magnified platform's frame by Rodrigues' formula
    written here, sits at its deck point plus the magnified travel and gap of the surface particle
    model's trajectory there; the travel over the period is the regime's mean velocity times the
    period; the +x end hops (a gap above 0 and at 0 within the period)."""
    from pneuvib.deck.surface_motion import surface_harmonics, surface_positions
    from pneuvib.deck.surface_particle_model import SurfaceParticleModel
    from pneuvib.machine import load_machine
    from pneuvib.model.spatial_machine_model import SpatialMachineModel
    from pneuvib.steady_state import steady_state_of
    from test_working_pose import rodrigues

    machine = load_machine("hexapod")
    steady = steady_state_of(machine, "periodic")
    playback = Playback.from_steady_state(SpatialMachineModel(machine), steady).with_surface_particles(machine, steady.period, 3)
    assert playback.particles.shape == (64, 3, 3)
    positions = surface_positions(machine, 5, 1)[1:-1]
    model = SurfaceParticleModel(machine.material.friction, machine.material.restitution)
    beta, height, scale = machine.deck.inclination, machine.deck_height, playback.translation_magnification
    axes = np.array([[math.cos(beta), 0.0, math.sin(beta)], [0.0, 1.0, 0.0], [-math.sin(beta), 0.0, math.cos(beta)]])
    for j, harmonics in enumerate(surface_harmonics(machine, steady.period.poses, steady.period.angular_frequency, positions)):
        travel, gap, regime = model.trajectory(harmonics, playback.time)
        period = 2 * math.pi / harmonics.angular_frequency
        ends = model.trajectory(harmonics, [0.0, period * (1 - 1e-12)])[0]
        assert (ends[1] - ends[0]) / period == pytest.approx(regime.velocity, rel=1e-9, abs=1e-12)
        for k, pose in enumerate(playback.poses):
            local = rodrigues(pose[3:]).T @ (playback.particles[k, j] - pose[:3])
            expected = (
                positions[j, 0] * axes[0]
                + [0.0, 0.0, height]
                + scale * (travel[k, 0] * axes[0] + travel[k, 1] * axes[1] + gap[k] * axes[2])
            )
            assert local == pytest.approx(expected, abs=1e-12)
    assert regime.regime == "hop" and np.any(gap > 0) and np.any(gap == 0)
