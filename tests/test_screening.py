"""Screening a feed (#26): the kinetic model's mass balance, its thin-feed limit against Gaudin's
per-landing passage written here from the deck profile's own velocities and landings, the partition
curve, efficiency against feed rate, the capacity at its target, the feed's validation, and the CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pneuvib.deck.deck_profile import deck_profile
from pneuvib.deck.screening import LOAD_TOLERANCE, DeckPath, ScreeningModel, bed_load, screen_loaded
from pneuvib.deck.screening_sensitivity import ScreeningSensitivity
from pneuvib.exceptions import InputError
from pneuvib.machine import load_machine
from pneuvib.machine.machine_file import feed_overrides
from pneuvib.steady_state.methods import steady_state_of
from reduced_platform_model import GRAVITY, ReducedPlatformModel
from test_cli import run

ONE_WAY = {"drive.phase_offset": -0.3}  # the reference machine conveying toward -x over its whole deck, 1-12 mm/s


@pytest.fixture(scope="module")
def screened():
    """The shipped gravel feed on the reference machine conveying one way, and its deck profile (8 placements)."""
    machine = load_machine(None, {**feed_overrides("gravel"), **ONE_WAY})
    profile = deck_profile(machine, steady_state_of(machine, "periodic").period, 21, 8)
    assert np.all(profile.velocities < 0.0)
    return machine, profile


def test_every_class_balances(screened):
    machine, profile = screened
    for rate in (1e-3, 0.1, 3.0, 30.0):
        result = ScreeningModel(machine.with_overrides({"feed.mass_flow": rate})).screen_profile(profile)
        assert result.crosses
        assert np.max(np.abs(result.undersize + result.oversize - result.feed)) <= 1e-9 * rate
        assert np.all(result.undersize >= 0.0) and np.all(result.oversize >= 0.0)
        assert result.feed.sum() == pytest.approx(rate, rel=1e-12)


def test_a_thin_feed_passes_by_gaudins_probability_per_landing(screened):
    """As the feed rate goes to 0 every particle meets the mesh: class j passes 1 - (1 - p_j)^N,
    p_j = ((w - d_j)/(w + c))^2 and N = ∫ landings f / |v| ds over the profile's points
    (trapezoidal, as the model interpolates n linearly): to 1e-9."""
    machine, profile = screened
    thin = machine.with_overrides({"feed.mass_flow": 1e-9})
    result = ScreeningModel(thin).screen_profile(profile)
    w, c = machine.screen.aperture, machine.screen.wire_diameter
    edges = np.array(machine.feed.sizes)
    sizes = np.where(edges[:-1] > 0, np.sqrt(np.maximum(edges[:-1], 1e-300) * edges[1:]), edges[1:] / 2)
    p = np.where(sizes < w, ((w - sizes) / (w + c)) ** 2, 0.0)
    s, v = profile.positions, profile.velocities
    frequency = machine.drive.frequency
    landings = np.array([c.landings_per_period for c in profile.conveying])
    n = landings * frequency / np.abs(v)
    trials = float(np.sum(0.5 * (n[1:] + n[:-1]) * np.diff(s)))
    expected = 1.0 - (1.0 - p) ** abs(trials)
    assert result.trials == pytest.approx(abs(trials), rel=1e-12)
    passed = result.undersize / result.feed
    assert np.max(np.abs(passed - expected)) < 1e-9, (passed, expected)
    assert all(b.regime == "thin" for b in result.bed)


def test_the_partition_curve_rises_and_the_efficiency_falls_with_the_rate(screened):
    machine, profile = screened
    efficiencies = []
    for rate in (0.1, 1.0, 2.0, 4.0, 8.0):
        result = ScreeningModel(machine.with_overrides({"feed.mass_flow": rate})).screen_profile(profile)
        assert np.all(np.diff(result.to_oversize) >= -1e-12)
        efficiencies.append(result.efficiency)
    assert np.all(np.diff(efficiencies) <= 1e-12) and efficiencies[-1] < efficiencies[0] - 0.1, efficiencies
    assert result.d50 is not None and result.d50 < machine.screen.aperture * 1.2


def test_the_capacity_is_where_the_recovery_crosses_its_target(screened):
    machine, profile = screened
    model = ScreeningModel(machine)
    for target in (0.8, 0.9, 0.99):
        result = model.screen_profile(profile, target_recovery=target)
        capacity = result.capacity
        assert capacity > 0 and result.reason == ""
        low, at, high = model.recovery(profile, [0.97 * capacity, capacity, 1.03 * capacity])
        assert low > target > high and at == pytest.approx(target, abs=1e-9)


def test_a_bed_mixed_through_its_depth_screens_worse(screened):
    machine, profile = screened
    crowded = machine.with_overrides({"feed.mass_flow": 2.0})
    stratified = ScreeningModel(crowded).screen_profile(profile)
    mixed = ScreeningModel(crowded, stratification=0.0).screen_profile(profile)
    assert mixed.undersize_recovery < stratified.undersize_recovery


def test_a_flow_that_splits_crosses_nothing():
    machine = load_machine(None, feed_overrides("gravel"))  # the reference machine's halves convey apart
    profile = deck_profile(machine, steady_state_of(machine, "periodic").period, 9, 1)
    result = ScreeningModel(machine).screen_profile(profile)
    assert not result.crosses and result.capacity is None and result.undersize is None and "split" in result.reason


def test_the_feed_is_validated():
    feed = feed_overrides("gravel")
    for key, value, words in (
        ("feed.passing", [0.0, 0.5, 0.4, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0], "rise from 0"),
        ("feed.passing", [0.1] + [1.0] * 10, "rise from 0"),
        ("feed.sizes", [0.0, 0.002, 0.001] + [0.01 + 0.001 * i for i in range(8)], "increase"),
        ("feed.passing", [0.0, 1.0], "one fraction per size"),
        ("feed.bulk_density", 3000.0, "below the particles"),
        ("screen.open_area", 1.2, "(0, 1)"),
    ):
        with pytest.raises(InputError, match=key.replace(".", r"\.")) as raised:
            load_machine(None, {**feed, key: value})
        assert words in str(raised.value)
    with pytest.raises(InputError, match="feed"):
        ScreeningModel(load_machine(None, {"screen.aperture": 0.005, "screen.wire_diameter": 0.001}))


def test_the_cli(tmp_path):
    argv = ["screen", "--feed", "gravel", "--points", "7", "--placements", "2"]
    completed = run(*argv, *[f"--set={k}={v}" for k, v in ONE_WAY.items()], "--json", "--plot", str(tmp_path / "screen.png"))
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert set(data) >= {"feed", "undersize", "oversize", "partition", "d50", "efficiency", "capacity", "bed", "holdup"}
    assert set(data["partition"][0]) == {"size", "to_oversize"}
    assert set(data["bed"][0]) >= {"position", "depth", "mass_flow", "conveying_velocity"}
    assert data["feed"]["mass_flow"] == pytest.approx(data["undersize"]["mass_flow"] + data["oversize"]["mass_flow"], rel=1e-9)
    assert (tmp_path / "screen.png").stat().st_size > 0
    completed = run(*argv, "--json")  # the nominal reference machine splits its flow
    data = json.loads(completed.stdout)
    assert completed.returncode == 0 and data["crosses"] is False and data["capacity"] is None and data["partition"] is None
    for extra, name in ((["--target-recovery", "1.5"], "--target-recovery"), (["--stratification", "2"], "--stratification")):
        completed = run(*argv, *extra)
        assert completed.returncode == 2 and name in completed.stderr and "Traceback" not in completed.stderr
    completed = run("screen", "--points", "3")
    assert completed.returncode == 2 and "feed" in completed.stderr and "Traceback" not in completed.stderr
    planar = json.loads(run("screen", "--feed", "gravel", "--points", "3", "--placements", "2", "--json").stdout)
    argv = ["screen", "--machine", "hexapod", "--feed", "gravel", "--points", "3", "--across", "2", "--placements", "2", "--json"]
    completed = run(*argv, "--set", "deck.inclination=-0.15")
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert set(data) >= set(planar) and data["crosses"] and len(data["lanes"]["residence_times"]) == 2
    assert (
        max(
            abs(u["mass_flow"] + o["mass_flow"] - f["mass_flow"])
            for u, o, f in zip(data["undersize"]["classes"], data["oversize"]["classes"], data["feed"]["classes"])
        )
        < 1e-12
    )
    for extra, name in ((["--loaded"], "--loaded"), (["--across", "0"], "--across")):
        completed = run(*argv, *extra)
        assert completed.returncode == 2 and name in completed.stderr and "Traceback" not in completed.stderr
    completed = run("screen", "--feed", "gravel", "--across", "2")
    assert completed.returncode == 2 and "--across" in completed.stderr


def test_lanes_of_a_thin_feed_pass_by_gaudins_probability_each(screened):
    """A spatial deck's lanes (streamlines of a field written here: v₁ and the landings constant along
    each lane, nothing across), a thin feed in equal shares: each class passes the lanes' mean of
    1 − (1 − p_j)^N_k, N_k = f L_k ℓ / v_k, to 1e-9."""
    from pneuvib.deck.surface_transport import surface_transport

    machine, _ = screened
    thin = machine.with_overrides({"feed.mass_flow": 1e-9})
    model = ScreeningModel(thin)
    along, across = np.linspace(-0.4, 0.4, 5), np.array([-0.1, 0.0, 0.1])
    speeds, rates = np.array([0.05, 0.1, 0.2]), np.array([1.0, 0.5, 1.0])
    velocities = np.zeros((5, 3, 2))
    velocities[..., 0] = -speeds  # toward -x: fed at the +x end
    transport = surface_transport(along, across, velocities, np.tile(rates, (5, 1)), machine.drive.frequency)
    result = model.screen_surface(transport, along)
    trials = machine.drive.frequency * rates * 0.8 / speeds
    expected = np.mean(1.0 - (1.0 - model.probability[:, None]) ** trials[None, :], axis=1)
    assert result.crosses and result.trials == pytest.approx(trials.mean(), rel=1e-12)
    assert np.max(np.abs(result.undersize / result.feed - expected)) < 1e-9
    assert [b.position for b in result.bed] == pytest.approx(along[::-1])


# The VSMA method's basic capacity A: the undersize one square foot of a top deck passes, in short
# tons an hour, with 25 % oversize and 40 % half-size in the feed (factors B = C = 1), at 95 %
# efficiency, for square openings of 3/16" and 1/4" with 45 % and 46 % open area (the VSMA table
# as reproduced in screen-sizing notes, e.g. https://smartdogmining.com/notebook/Size%20Vibratory%20Screen.html).
VSMA_BASIC = ((0.1875 * 0.0254, 1.27, 0.45), (0.25 * 0.0254, 1.60, 0.46))  # (opening [m], A [st/h/ft^2], open area [-])
SHORT_TON_PER_FT2 = 907.18474 / 0.09290304  # [kg/m^2] in a short ton per square foot


def test_against_the_vsma_basic_capacity(screened):
    """A feed of the VSMA's reference condition on the 5 mm mesh: the kinetic model's capacity at 95 %
    recovery passes 0.59 of VSMA's A (interpolated to 5 mm, 12.9 t/h m^2, and scaled to this mesh's
    57 % open area, 16.3 t/h m^2) per square metre of deck: the same order without a fitted
    constant, on a deck that lands the material once a period at 16 Hz."""
    machine, profile = screened
    feed = machine.with_overrides(
        {
            "feed.sizes": [0.0, 0.00125, 0.0025, 0.00375, 0.005, 0.0075, 0.010],
            "feed.passing": [0.0, 0.2, 0.4, 0.575, 0.75, 0.875, 1.0],  # 40 % below half the aperture, 25 % above it
        }
    )
    result = ScreeningModel(feed).screen_profile(profile, target_recovery=0.95)
    undersize = result.capacity * 0.75 * 0.95 / (machine.deck_length * machine.deck_width)  # [kg/s per m^2]
    (d1, a1, o1), (d2, a2, o2) = VSMA_BASIC
    w = machine.screen.aperture
    basic = (a1 + (w - d1) / (d2 - d1) * (a2 - a1)) * SHORT_TON_PER_FT2 / 3600.0  # [kg/s per m^2]
    open_area = o1 + (w - d1) / (d2 - d1) * (o2 - o1)
    ratio = undersize / (basic * machine.screen.open_fraction / open_area)
    assert 0.45 < ratio < 0.75, ratio


class LoadedPlatformModel(ReducedPlatformModel):
    """The hand model with a load off the platform's origin, written here: the state is the platform
    origin O (x, z, γ); the body's centre of mass sits at r_c = R(γ) c from O, so
    m (a_O + γ̈ J r_c − γ̇² r_c) = ΣF + m g and I_c γ̈ = Σ (r_i − r_c) × F_i about it."""

    def __init__(self, machine):
        super().__init__(machine)
        plate, load = self.mass, machine.load
        self.mass = plate + load.mass
        self.centre = np.array([load.x, load.z]) * load.mass / self.mass
        offset = np.array([load.x, load.z]) - self.centre
        self.inertia = self.inertia + plate * self.centre @ self.centre + load.inertia + load.mass * offset @ offset

    def rhs(self, t, state, sinusoid=True):
        unit, length, rate, arm = self.leg_state(state)
        wave = np.sin(self.omega * t - self.lag) if sinusoid else 0.0
        drive = np.where(self.driven, self.force_amplitude * (wave + 1.0), 0.0)
        f = (-self.stiffness * (length - self.rest_length) - self.damping * rate + drive)[:, None] * unit
        c, s = math.cos(state[2]), math.sin(state[2])
        centre = np.array([c * self.centre[0] - s * self.centre[1], s * self.centre[0] + c * self.centre[1]])
        lever = arm - centre
        angular = np.sum(lever[:, 0] * f[:, 1] - lever[:, 1] * f[:, 0]) / self.inertia
        linear = f.sum(axis=0) / self.mass + np.array([0.0, -GRAVITY])
        origin = linear - angular * np.array([-centre[1], centre[0]]) + state[5] ** 2 * centre
        return np.concatenate([state[3:], origin, [angular]])


def test_a_load_at_the_origin_is_platform_mass(reference_machine):
    """A load at the platform's origin with the plate's own inertia per kilogram is that much more
    platform (to 1e-12; measured: equal)."""
    plate = reference_machine.platform
    added = 12.0
    loaded = reference_machine.with_overrides({"load.mass": added, "load.inertia": added * (plate.length**2 + plate.thickness**2) / 12.0})
    heavier = reference_machine.with_overrides({"platform.mass": plate.mass + added})
    a, b = steady_state_of(loaded, "periodic").ellipse, steady_state_of(heavier, "periodic").ellipse
    for key in ("xa", "za", "a", "b", "alpha_deg"):
        assert getattr(a, key) == pytest.approx(getattr(b, key), rel=1e-12), key


def test_an_offset_load_against_the_hand_model(massless_legs_machine):
    """12 kg at 0.2 m from the platform's origin and 25 mm above it: the compiled collocation (its
    lever in the parametric inverse dynamics) against the hand model with the offset centre of mass
    written above (measured 3e-8)."""
    machine = massless_legs_machine.with_overrides({"load.mass": 12.0, "load.x": -0.2, "load.z": 0.025, "load.inertia": 0.3})
    xa, _, za, _ = LoadedPlatformModel(machine).steady_harmonics(periods=14, samples=256)
    ellipse = steady_state_of(machine, "periodic").ellipse
    assert ellipse.xa == pytest.approx(xa, rel=3e-7) and ellipse.za == pytest.approx(za, rel=3e-7)
    empty = steady_state_of(massless_legs_machine, "periodic").ellipse
    assert abs(ellipse.xa / empty.xa - 1.0) > 0.05  # the load matters


def test_the_loaded_machine_carries_its_own_bed():
    """screen --loaded's fixed point: the bed on the loaded machine's deck is the load it carries
    (to the tolerance), and the loaded ellipse differs from the empty one."""
    machine = load_machine(None, {**feed_overrides("gravel"), "deck.inclination": -0.2, "drive.phase_offset": 0.5, "feed.mass_flow": 0.5})
    found = screen_loaded(machine, "periodic", 11, 4)
    (result, profile), load = found.loaded, found.machine.load
    carried = bed_load(machine, profile, result)
    assert carried.mass == pytest.approx(load.mass, rel=2 * LOAD_TOLERANCE) and carried.x == pytest.approx(load.x, rel=1e-2)
    assert found.iterations <= 10
    assert abs(found.loaded_steady.ellipse.a / found.empty_steady.ellipse.a - 1.0) > 0.01


def test_the_cli_loaded():
    argv = ["screen", "--feed", "gravel", "--points", "7", "--placements", "2", "--loaded", "--json"]
    completed = run(*argv, "--set", "deck.inclination=-0.2", "--set", "drive.phase_offset=0.5")
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    loaded = data["loaded"]
    assert set(loaded) >= {"load", "ellipse", "change", "iterations", "empty"} and loaded["load"]["mass"] > 0
    assert loaded["change"]["a"] == pytest.approx(loaded["ellipse"]["a"] / data["ellipse"]["a"] - 1.0, rel=1e-12)
    completed = run(*argv)  # nothing crosses: nothing loads
    data = json.loads(completed.stdout)
    assert completed.returncode == 0 and data["loaded"]["load"] is None


@pytest.mark.parametrize("objective, rate", [("capacity", 0.1), ("efficiency", 2.0)])
def test_the_screening_derivatives_against_central_differences(screened, objective, rate):
    """∂(capacity or efficiency)/∂vᵢ and ∂/∂f, by AD of the march and the implicit function theorem
    for the capacity, against central differences of the whole model (its capacity search included),
    to 5e-9 of the figure per unit of each input's scale (measured 4e-10). The capacity goes with f
    (its elasticity is 1: one layer at the mesh, landing once a period) far more than with v."""
    machine, profile = screened
    model = ScreeningModel(machine.with_overrides({"feed.mass_flow": rate}))
    path = DeckPath.of_profile(profile)
    positions, velocities = profile.positions, profile.velocities
    landings = np.array([c.landings_per_period for c in profile.conveying])
    value, by_velocity, by_frequency = ScreeningSensitivity(model, len(positions)).gradient(path, objective, 0.9)

    def figure(v, f):
        moved = DeckPath.of(positions, v, landings, f)
        if objective == "capacity":
            return model.capacity(moved, 0.9)[0]
        return model.recovery(moved, [rate])[0] * _oversize_recovery(model, moved, rate)

    scale = abs(value) or 1.0
    for i in (0, 5, 10, 20):
        step = 1e-6 * abs(velocities[i])
        up, down = velocities.copy(), velocities.copy()
        up[i] += step
        down[i] -= step
        reference = (figure(up, path.frequency) - figure(down, path.frequency)) / (2 * step)
        assert abs(by_velocity[i] - reference) * abs(velocities[i]) < 5e-9 * scale, (i, by_velocity[i], reference)
    step = 1e-6 * path.frequency
    reference = (figure(velocities, path.frequency + step) - figure(velocities, path.frequency - step)) / (2 * step)
    assert abs(by_frequency - reference) * path.frequency < 5e-9 * scale, (by_frequency, reference)
    assert value == pytest.approx(figure(velocities, path.frequency), rel=1e-12)


def _oversize_recovery(model, path, rate):
    """R_o at the feed rate, from the march: the coarse feed's share in the oversize."""
    oversize = model._march(path, np.array([rate]))[-1, 0]
    coarser = 1.0 - model.classes.finer(model.screen.aperture)
    return float(oversize @ coarser / (rate * model.classes.shares @ coarser))


def test_a_small_restitution_lands_once_a_hop():
    """On the reference deck's high end (Γ 3.0-3.5), a particle with e = 0.06 rebounds at every landing
    into the next hop: each of those landings is a trial at the mesh, as a particle's that does not
    rebound (e = 0) is, so the landings and the passage through the 5 mm mesh tend to e = 0's as e
    does (landings equal; passage to 2 %, measured 1.5 %). Counting only the first landing of a bounce
    sequence that never ends gave none."""
    from pneuvib.deck.deck_motion import deck_motion
    from pneuvib.deck.particle_model import ParticleModel
    from pneuvib.deck.placement_ensemble import placement_ensemble
    from pneuvib.deck.screening import DeckPath, ScreeningModel
    from pneuvib.machine.machine_file import feed_overrides
    from pneuvib.steady_state.methods import steady_state_of

    machine = load_machine(None, feed_overrides("gravel"))
    period = steady_state_of(machine, "linear").period
    positions = np.linspace(0.3, 0.4, 5)
    found = {}
    for e in (0.0, 0.06):
        ensembles = [placement_ensemble(ParticleModel(0.5, e), p.harmonics) for p in deck_motion(machine, period, positions)]
        landings = [x.landings_per_period for x in ensembles]
        path = DeckPath.of(positions, [x.conveying_velocity for x in ensembles], landings, machine.drive.frequency)
        found[e] = (np.array(landings), ScreeningModel(machine).passage(path, machine.feed.mass_flow))
    assert np.array_equal(found[0.06][0], found[0.0][0]) and np.all(found[0.0][0] == 1.0)
    assert np.allclose(found[0.06][1], found[0.0][1], atol=0.02)
