"""Screening a feed (#26): the kinetic model's mass balance, its thin-feed limit against Gaudin's
per-landing passage written here from the deck profile's own velocities and landings, the partition
curve, efficiency against feed rate, the capacity at its target, the feed's validation, and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pneuvib.deck.deck_profile import deck_profile
from pneuvib.deck.screening import ScreeningModel
from pneuvib.exceptions import InvalidParameterError
from pneuvib.machine import load_machine
from pneuvib.machine.machine_file import feed_overrides
from pneuvib.steady_state.methods import steady_ellipse
from test_cli import run

ONE_WAY = {"drive.phase_offset": -0.3}  # the reference machine conveying toward -x over its whole deck, 1-12 mm/s


@pytest.fixture(scope="module")
def screened():
    """The shipped gravel feed on the reference machine conveying one way, and its deck profile (8 placements)."""
    machine = load_machine(None, {**feed_overrides("gravel"), **ONE_WAY})
    profile = deck_profile(machine, steady_ellipse(machine, "periodic").period, 21, 8)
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
        assert low > target > high and at == pytest.approx(target, abs=2e-3)


def test_a_bed_mixed_through_its_depth_screens_worse(screened):
    machine, profile = screened
    crowded = machine.with_overrides({"feed.mass_flow": 2.0})
    stratified = ScreeningModel(crowded).screen_profile(profile)
    mixed = ScreeningModel(crowded, stratification=0.0).screen_profile(profile)
    assert mixed.undersize_recovery < stratified.undersize_recovery


def test_a_flow_that_splits_crosses_nothing():
    machine = load_machine(None, feed_overrides("gravel"))  # the reference machine's halves convey apart
    profile = deck_profile(machine, steady_ellipse(machine, "periodic").period, 9, 1)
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
        with pytest.raises(InvalidParameterError, match=key.replace(".", r"\.")) as raised:
            load_machine(None, {**feed, key: value})
        assert words in str(raised.value)
    with pytest.raises(InvalidParameterError, match="feed"):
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
    completed = run("screen", "--machine", "hexapod", "--feed", "gravel")
    assert completed.returncode == 2 and "Traceback" not in completed.stderr
