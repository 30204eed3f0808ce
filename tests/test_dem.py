"""The bed by DEM on LIGGGHTS (#27): the bed's weight on the deck, a thin layer against the particle
model, and the command (its JSON keys, a missing engine, bad input). CI installs Debian's liggghts."""

from __future__ import annotations

import json
import math
import os
import shutil

import numpy as np
import pytest

from pneuvib.deck.particle_model import GRAVITY, DeckHarmonics, ParticleModel
from pneuvib.deck.placement_ensemble import placement_ensemble
from pneuvib.dem.dem_engine import DemCell, DemMaterial
from pneuvib.dem.dem_profile import contact_step
from test_cli import run

if shutil.which("liggghts") is None:
    if os.environ.get("CI"):
        raise RuntimeError("liggghts is missing: .ci/run installs Debian's liggghts")
    pytest.skip("LIGGGHTS is not installed (apt-get install liggghts)", allow_module_level=True)

from pneuvib.dem.liggghts_engine import LiggghtsEngine  # noqa: E402

OMEGA = 2.0 * math.pi * 16.0


def hop_cell(particles: int = 16, periods: int = 16) -> DemCell:
    """A thin layer of 2 mm spheres on a deck point that hops it every period (Γ 1.6, e 0.1, sloped)."""
    slope = -0.05
    normal = 1.6 * GRAVITY * math.cos(slope) / OMEGA**2
    harmonics = DeckHarmonics(0.8 * normal, 0.3, normal, 1.9, OMEGA, slope)
    material = DemMaterial(0.002, 2650.0, 0.5, 0.1, 5e7, 0.3, 0.3)
    side = 3 * material.diameter * math.ceil(math.sqrt(particles))
    return DemCell(0.0, harmonics, material, particles, side, periods, min(contact_step(material, 2 * normal * OMEGA), 1.0 / 16 / 500))


@pytest.fixture(scope="module")
def hop():
    return LiggghtsEngine().run(hop_cell())


def test_the_bed_weighs_on_the_deck(hop):
    """Over whole periods the particles push the deck with their weight, in the deck frame
    m (g_t, g_n) = −m g (sin α, cos α) (measured 0.15 % of the weight normal, 1e-4 along)."""
    cell = hop.cell
    mean, first = hop.force_harmonics()
    weight = cell.particles * cell.material.mass * GRAVITY
    alpha = cell.harmonics.inclination
    assert mean[1] == pytest.approx(-weight * math.cos(alpha), rel=0.02)
    assert mean[0] == pytest.approx(-weight * math.sin(alpha), abs=0.02 * weight)
    assert abs(first[1]) > 0.1 * weight  # the layer hops: the load on the deck pulses at the drive frequency


def test_a_thin_layer_against_the_particle_model(hop):
    """The layer conveys the particle model's way and faster (measured 28 %): what DEM adds is rolling
    (a sphere that lands at a slip keeps 5/7 of it rolling, where a point mass sticks) and soft contacts."""
    model = placement_ensemble(ParticleModel(0.5, 0.1), hop.cell.harmonics)
    assert model.regime == "hop" and not model.multistable
    ratio = hop.conveying_velocity / model.conveying_velocity
    assert 1.1 < ratio < 1.5, (hop.conveying_velocity, model.conveying_velocity)
    last = hop.period_velocities[len(hop.period_velocities) // 2 :]
    assert max(last) - min(last) < 0.01 * abs(hop.conveying_velocity)  # periodic: the same every period


def test_a_cell_that_moves_across_the_deck_is_the_planar_cell_turned(hop):
    """The hop cell's motion and gravity turned by θ in the deck's plane (a spatial deck point's
    three axes): the square periodic cell is the same up to its lattice's start, so the layer
    conveys the planar cell's velocity turned by θ (to 1 % of it, measured 0.11 %), pushes the deck
    with its weight m g along each deck axis (to 1e-4 of the weight, measured 1e-5), and the surface
    particle model conveys along θ too (1e-6 rad, measured 1e-7)."""
    from dataclasses import replace

    from pneuvib.deck.surface_particle_model import SurfaceHarmonics, SurfaceParticleModel

    theta, h = 0.6, hop.cell.harmonics
    along, normal = h.tangential_amplitude * np.exp(1j * h.tangential_phase), h.normal_amplitude * np.exp(1j * h.normal_phase)
    g_t, g_n = -GRAVITY * math.sin(h.inclination), -GRAVITY * math.cos(h.inclination)
    turned = SurfaceHarmonics(
        np.array([along * math.cos(theta), along * math.sin(theta), normal]),
        OMEGA,
        np.array([g_t * math.cos(theta), g_t * math.sin(theta), g_n]),
    )
    cell = replace(hop.cell, harmonics=turned)
    assert cell.across and cell.speed == pytest.approx(hop.cell.speed, rel=1e-12)
    result = LiggghtsEngine().run(cell)
    direction = np.array([math.cos(theta), math.sin(theta)])
    assert np.linalg.norm(np.array(result.conveying_velocity) - hop.conveying_velocity * direction) < 0.01 * abs(hop.conveying_velocity)
    mean, _ = result.force_harmonics()
    weight = cell.particles * cell.material.mass
    assert mean == pytest.approx(weight * turned.gravity, abs=1e-4 * weight * GRAVITY)
    model = placement_ensemble(SurfaceParticleModel(0.5, 0.1), turned).conveying_velocity
    assert abs(math.atan2(model[1], model[0]) - math.atan2(*np.sign(hop.conveying_velocity) * direction[::-1])) < 1e-6


def test_the_cli(tmp_path):
    argv = ["dem", "--particles", "9", "--duration", "0.2", "--points", "2", "--window", "0.1:0.3", "--set", "material.restitution=0.3"]
    completed = run(*argv, "--json", "--save", str(tmp_path / "out"))
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert set(data) >= {"engine", "particles", "duration", "profile", "mean_conveying_velocity", "passage", "deck_load", "partial"}
    assert data["partial"] is False and data["passage"] is None and len(data["profile"]) == 2
    assert set(data["profile"][0]) >= {"position", "conveying_velocity", "bed_depth"}
    assert set(data["deck_load"]) == {"force", "moment"} and set(data["deck_load"]["force"]) >= {"mean", "amplitude", "phase"}
    assert json.loads((tmp_path / "out" / "dem.json").read_text())["engine"] == data["engine"]
    assert data["deck_load"]["force"]["mean"][1] == pytest.approx(-data["bed_weight"], rel=0.15)  # two periods of a bouncing layer
    for extra, name in ((["--particles", "0"], "--particles"), (["--window", "1:2"], "--window"), (["--duration", "-1"], "--duration")):
        completed = run(*argv, *extra)
        assert completed.returncode == 2 and name in completed.stderr and "Traceback" not in completed.stderr, (extra, completed.stderr)


def test_without_the_engine(monkeypatch):
    monkeypatch.setenv("PNEUVIB_LIGGGHTS", "no-such-liggghts")
    completed = run("dem", "--points", "1")
    assert completed.returncode == 2 and "apt-get install liggghts" in completed.stderr and "Traceback" not in completed.stderr


def test_an_interrupted_run_keeps_its_cells_marked_partial(tmp_path, monkeypatch, capsys):
    """Ctrl-C during the second cell: the first is kept in dem.json, marked partial, exit 130, one line."""
    from pneuvib.cli.main import main
    from pneuvib.interruption import Interrupted

    calls = []
    original = LiggghtsEngine.run

    def interrupted_second(self, cell, progress=None):
        calls.append(cell.position)
        if len(calls) == 2:
            raise Interrupted()
        return original(self, cell, progress)

    monkeypatch.setattr(LiggghtsEngine, "run", interrupted_second)
    folder = tmp_path / "out"
    code = main(
        ["dem", "--particles", "4", "--duration", "0.15", "--points", "3", "--set", "material.restitution=0.3", "--save", str(folder)]
    )
    captured = capsys.readouterr()
    assert code == 130 and "interrupted after 1 of 3 deck cells" in captured.err and "Traceback" not in captured.err
    data = json.loads((folder / "dem.json").read_text())
    assert data["partial"] is True and data["cells"] == {"planned": 3, "run": 1} and len(data["profile"]) == 1


def test_an_engine_failure_gives_its_own_last_error_line():
    from dataclasses import replace

    from pneuvib.dem.liggghts_engine import ComputationError

    cell = hop_cell(particles=4, periods=2)
    bad = replace(cell, material=replace(cell.material, restitution=0.01))  # below the engine's least
    with pytest.raises(ComputationError, match="coefficientRestitution"):
        LiggghtsEngine().run(bad)


def test_the_coupled_bed_going_to_nothing_is_the_empty_machine(reference_machine):
    """The bed's DEM load scaled by 1e-6 on the coupled orbit: the empty machine's ellipse to 1e-6
    (the coupling's change is linear in the load: measured 1e-9)."""
    from pneuvib.dem.coupling import coupled_orbit

    machine = reference_machine.with_overrides({"material.restitution": 0.3})
    found = coupled_orbit(machine, LiggghtsEngine(), particles=4, duration=0.15, points=2, load_scale=1e-6)
    for key in ("a", "b", "xa", "za"):
        assert getattr(found.coupled.ellipse, key) == pytest.approx(getattr(found.empty.ellipse, key), rel=1e-6), key
    assert found.settled and found.added_mass is None


def test_the_hexapods_coupled_strip_going_to_nothing_is_the_empty_machine():
    """A spatial machine's strip, its DEM load (force and moment, world axes) on the orbit's six
    coordinates, scaled by 1e-6: the empty machine's ellipse and tilt to 1e-6; a full-scale bed moves
    them, and there is no added-mass lump (a spatial machine carries no [load])."""
    from pneuvib.dem.coupling import coupled_orbit
    from pneuvib.machine import load_machine

    machine = load_machine("hexapod", {"material.restitution": 0.3})
    options = {"geometry": "strip", "particles": 20, "duration": 0.1, "points": 2}
    faint = coupled_orbit(machine, LiggghtsEngine(), load_scale=1e-6, **options)
    for key in ("a", "b", "xa", "za"):
        assert getattr(faint.coupled.ellipse, key) == pytest.approx(getattr(faint.empty.ellipse, key), rel=1e-6), key
    assert faint.mean_tilt(faint.coupled) == pytest.approx(faint.mean_tilt(faint.empty), rel=1e-6)
    full = coupled_orbit(machine, LiggghtsEngine(), **options)
    assert full.added_mass is None and full.changes[0] > 1e3 * max(faint.changes[0], 1e-12)


def test_the_cli_coupled():
    completed = run(
        "dem", "--particles", "1", "--duration", "0.1", "--points", "2", "--set", "material.restitution=0.3", "--coupled", "--json"
    )
    assert completed.returncode == 0, completed.stderr
    coupled = json.loads(completed.stdout)["coupled"]
    assert set(coupled) >= {"empty", "coupled", "added_mass", "change", "exchanges", "settled"}
    assert coupled["change"]["a"] == pytest.approx(coupled["coupled"]["a"] / coupled["empty"]["a"] - 1.0, rel=1e-9)


def test_a_perforated_deck_passes_the_fines_and_holds_the_oversize():
    """On a 5 mm square mesh of 1.6 mm wire (the cell four pitches wide): 6 mm spheres never pass and
    load the mesh with their weight (to 2 %; measured 0.15 %); 2 mm spheres pass, 67 % in six periods
    of a hop where the kinetic model's one trial a period at Gaudin's p = 0.21 gives 75 %."""
    aperture, wire = 0.005, 0.0016
    side = 4 * (aperture + wire)
    base = hop_cell()
    found = {}
    for diameter in (0.002, 0.006):
        material = DemMaterial(diameter, 2650.0, 0.5, 0.3, 5e7, 0.3, 0.3)
        across = max(1, int(side / (2.0 * diameter)))
        cell = DemCell(0.0, base.harmonics, material, across**2, side, 6, base.step, side / across, aperture, wire)
        found[diameter] = LiggghtsEngine().run(cell)
    coarse, fine = found[0.006], found[0.002]
    assert coarse.passed == 0
    weight = coarse.cell.particles * coarse.cell.material.mass * GRAVITY
    assert coarse.force_harmonics()[0][1] == pytest.approx(-weight * math.cos(base.harmonics.inclination), rel=0.02)
    assert 0.4 < fine.passage <= 1.0


def test_size_classes_pass_by_size():
    """Two particle types in one cell (2 and 6 mm, half the particles each, each type's own mass in
    the deck's motion): on the 5 mm mesh the 2 mm pass and the 6 mm never do, counted per type."""
    aperture, wire = 0.005, 0.0016
    side = 4 * (aperture + wire)
    base = hop_cell()
    material = DemMaterial(0.006, 2650.0, 0.5, 0.3, 5e7, 0.3, 0.3)  # the lattice for the largest
    cell = DemCell(0.0, base.harmonics, material, 16, side, 6, base.step, side / 4, aperture, wire, (0.002, 0.006), (0.5, 0.5))
    found = LiggghtsEngine().run(cell)
    assert sum(found.count_by_type) == 16 and min(found.count_by_type) >= 4  # about half each
    fine, coarse = (p / n for p, n in zip(found.passed_by_type, found.count_by_type))
    assert fine > 0.4 and coarse == 0.0


# -- the strip: the deck in its own frame ---------------------------------------------------------


class _Capture:
    """An engine that keeps the strip it is asked to run, and runs nothing."""

    name = "capture"

    def run_strip(self, strip, progress=None):
        self.strip = strip
        raise _Captured


class _Captured(Exception):
    pass


def captured_strip(machine, period, **options):
    from pneuvib.dem.dem_strip import dem_strip

    engine = _Capture()
    with pytest.raises(_Captured):
        dem_strip(machine, period, engine, **options)
    return engine.strip


@pytest.fixture(scope="module")
def reference_period():
    from pneuvib.machine import load_machine
    from pneuvib.steady_state.methods import steady_state_of

    machine = load_machine(None, {"material.restitution": 0.06})  # the engine's least
    return machine, steady_state_of(machine, "periodic").period


def test_a_free_flight_in_the_deck_frame_is_the_ballistic_path(reference_period, tmp_path):
    """A sphere released above the deck, at rest in the deck's own frame, flies for half a period:
    its path there, under the frame's body forces (translation, Euler, centrifugal and Coriolis
    terms), is the inertial parabola X0 + V0 t + g t²/2 mapped into the deck frame, D = Qᵀ (X − c),
    written here from the strip's samples (to 1e-6 m; measured 9.4e-8 m against a deck motion of 1.4 mm)."""
    import re
    import subprocess

    from pneuvib.dem.liggghts_engine import UNBUFFERED, executable
    from pneuvib.dem.liggghts_strip import strip_files, strip_steps
    from pneuvib.ellipse.harmonics import fourier

    machine, period = reference_period
    strip = captured_strip(machine, period, fill="layer", window=(0.1, 0.2), points=2)
    files, _ = strip_files(strip)
    steps, step = strip_steps(strip)
    start = np.array([0.15, 0.0, 0.02])
    text = re.sub(
        r"region layer block.*\nfix ins all insert/pack.*\n",
        f"create_atoms 1 single {start[0]} {start[1]} {start[2]} units box\nset atom 1 diameter 0.002 density 2650\n"
        "velocity all set 0.0 0.0 0.0\n",
        files.pop("in.strip"),
    )
    text = re.sub(r"run \d+\n", "", text)
    text += f'dump fly all custom {steps // 16} fly.txt id x y z\ndump_modify fly format "%d %.12g %.12g %.12g"\nrun {steps // 2}\n'
    for name, content in {**files, "in.run": text}.items():
        (tmp_path / name).write_text(content)
    subprocess.run([*UNBUFFERED, executable(), "-in", "in.run", "-log", "log.run"], cwd=tmp_path, check=True, capture_output=True)
    lines = (tmp_path / "fly.txt").read_text().splitlines()
    flight = [(int(lines[k + 1]) * step, np.array(lines[k + 9].split()[1:4], dtype=float)) for k in range(0, len(lines), 10)]
    omega = strip.angular_frequency
    centre_mean, centre = fourier(strip.times, strip.centre, omega)
    turn_mean, turn = fourier(strip.times, strip.rotation.reshape(-1, 9), omega)
    m = np.arange(1, len(centre) + 1)

    def deck(t):  # c, Q and their rates at t, from the samples' Fourier series
        phases = np.exp(1j * omega * t * m)
        rates = 1j * omega * m[:, None]
        return (
            centre_mean + np.real(phases @ centre),
            (turn_mean + np.real(phases @ turn)).reshape(3, 3),
            np.real(phases @ (rates * centre)),
            np.real(phases @ (rates * turn)).reshape(3, 3),
        )

    c0, q0, c0_rate, q0_rate = deck(0.0)
    x0, v0 = c0 + q0 @ start, c0_rate + q0_rate @ start
    errors = []
    for t, found in flight:
        c, q, _, _ = deck(t)
        expected = q.T @ (x0 + v0 * t + 0.5 * np.asarray(strip.gravity) * t**2 - c)
        errors.append(np.max(np.abs(found - expected)))
    assert len(flight) == 9 and max(errors) < 1e-6, errors


@pytest.fixture(scope="module")
def layer_strip(reference_period):
    from pneuvib.dem.dem_strip import dem_strip

    machine, period = reference_period
    return dem_strip(machine, period, LiggghtsEngine(), fill="layer", duration=0.3, window=(0.3, 0.4), points=4)


def test_a_thin_layer_strip_conveys_as_the_particle_model(reference_period, layer_strip):
    """A thin layer on the deck's high end (s = 0.3..0.4 m, throw numbers 3.0-3.5, e 0.06): each bin
    conveys as the particle model's placement ensemble at its centre, to 10 % (measured 4 %; at
    e 0.3 the bounces part them by up to 14 %); its load on the deck over whole periods is its
    weight (to 2 %; measured 0.2 %)."""
    from pneuvib.deck.deck_motion import deck_motion

    machine, period = reference_period
    velocity, mass, _ = layer_strip.bins()
    model = ParticleModel(machine.material.friction, machine.material.restitution)
    for position, v, point in zip(layer_strip.positions, velocity, deck_motion(machine, period, layer_strip.positions)):
        expected = placement_ensemble(model, point.harmonics).conveying_velocity
        assert v == pytest.approx(expected, rel=0.1), (position, v, expected)
    mean, _ = layer_strip.result.load_harmonics()
    weight = layer_strip.bed_weight() / layer_strip.scale
    alpha = period.mean_pose[2] + machine.deck.inclination
    assert mean[2] == pytest.approx(-weight * math.cos(alpha), rel=0.02)
    assert layer_strip.particles == sum(layer_strip.result.fed_by_type) > 0 and not layer_strip.partial


def test_the_cli_strip_saves_a_run_that_view_plays(tmp_path):
    """pneuvib dem --geometry strip: the contract keys and the strip's own, dem.json, machine.toml and
    particles.npz under --save, and pneuvib view --dem playing them; flags of the other geometry refused."""
    argv = [
        "dem",
        "--geometry",
        "strip",
        "--window",
        "0.3:0.36",
        "--duration",
        "0.15",
        "--points",
        "2",
        "--set",
        "material.restitution=0.06",
    ]
    folder = tmp_path / "run"
    completed = run(*argv, "--json", "--save", str(folder))
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert set(data) >= {"engine", "particles", "duration", "profile", "mean_conveying_velocity", "passage", "deck_load", "partial"}
    assert data["geometry"] == "strip" and data["passage"] is None and len(data["profile"]) == 2
    assert set(data["strip"]) >= {"low", "high", "width", "fill", "feed_end", "fed", "passed", "discharged"}
    assert data["strip"]["fill"] == "layer" and data["particles"] == sum(data["strip"]["fed"]) > 0
    with np.load(folder / "particles.npz") as saved:
        assert saved["particles"].shape[0] == len(saved["times"]) > 0 and saved["particles"].shape[2] == 5
    assert (folder / "machine.toml").is_file() and json.loads((folder / "dem.json").read_text())["geometry"] == "strip"
    with np.load(folder / "deck_load.npz") as load:
        assert load["force"].shape == load["moment"].shape == (len(load["times"]), 3)
        mean = load["force"][len(load["times"]) // 2 :].mean(axis=0)[2]  # the normal force, over the run's second half
        assert mean == pytest.approx(data["deck_load"]["force"]["mean"][1], rel=0.05)
    completed = run("view", "--dem", str(folder), "--save", str(tmp_path / "view.html"), "--no-browser")
    assert completed.returncode == 0, completed.stderr
    assert (tmp_path / "view.html").stat().st_size > 10_000
    for extra, name in ((["--cell", "0.01"], "--cell"), (["--width", "0.001"], "width"), (["--fill", "feed"], "fill")):
        completed = run(*argv, *extra)
        assert completed.returncode == 2 and name in completed.stderr and "Traceback" not in completed.stderr, (extra, completed.stderr)
    completed = run("view", "--dem", str(tmp_path))
    assert completed.returncode == 2 and "--dem" in completed.stderr and "Traceback" not in completed.stderr


def test_a_fed_screen_strip_passes_the_fines_only(reference_period):
    """The gravel fed onto a strip of the 5 mm mesh at its rate: the classes above the aperture never
    pass, the finest do, and every particle fed is on the deck, through the mesh or over its end."""
    from pneuvib.dem.dem_strip import dem_strip
    from pneuvib.machine.machine_file import feed_overrides

    machine, period = reference_period
    fed = machine.with_overrides(feed_overrides("gravel"))
    strip = dem_strip(fed, period, LiggghtsEngine(), duration=0.15, window=(0.3, 0.34), points=2)
    result = strip.result
    sizes = np.asarray(strip.strip.diameters)
    assert strip.fill == "feed" and sum(result.fed_by_type) > 20
    coarse = sizes > fed.screen.aperture
    assert sum(np.asarray(result.passed_by_type)[coarse]) == 0
    assert result.passed_by_type[0] > 0  # the 1.4 mm class falls through at once
    passage = strip.passage()
    assert [p["size"] for p in passage] == list(sizes) and all(p["fraction"] is None or 0.0 <= p["fraction"] <= 1.0 for p in passage)


def test_an_interrupted_strip_keeps_its_periods_marked_partial(tmp_path):
    """SIGINT while the engine runs a strip: the engine stops, the periods it finished are kept in
    dem.json marked partial, exit 130 with one line and no traceback."""
    import signal
    import subprocess
    import sys
    import time

    folder = tmp_path / "run"
    argv = ["dem", "--geometry", "strip", "--window", "0.3:0.4", "--duration", "5", "--set", "material.restitution=0.06"]
    process = subprocess.Popen(
        [sys.executable, "-m", "pneuvib.cli.main", *argv, "--save", str(folder)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    time.sleep(5.0)  # the steady state, then the engine a few periods in
    process.send_signal(signal.SIGINT)
    _, errors = process.communicate(timeout=120)
    assert process.returncode == 130 and "interrupted after" in errors and "Traceback" not in errors, errors
    data = json.loads((folder / "dem.json").read_text())
    assert data["partial"] is True and data["strip"]["periods"]["run"] < data["strip"]["periods"]["planned"]


def test_the_cli_strip_on_the_spatial_machine(tmp_path):
    """pneuvib dem --geometry strip on the hexapod, fed with --feed as a planar machine's: the same
    top-level keys, its load in 3-D, the feed's classes of 1 mm and more on the feed's 5 mm mesh,
    none above the aperture through it; pneuvib view --dem plays it on the hexapod."""
    folder = tmp_path / "run"
    completed = run(
        "dem",
        "--machine",
        "hexapod",
        "--geometry",
        "strip",
        "--feed",
        "gravel",
        "--window",
        "0.0:0.05",
        "--duration",
        "0.1",
        "--json",
        "--save",
        str(folder),
    )
    assert completed.returncode == 0, completed.stderr
    data = json.loads(completed.stdout)
    assert data["strip"]["fill"] == "feed" and data["strip"]["feed_rate"] > 0
    sizes = [item["size"] for item in data["passage"]]
    assert min(sizes) >= 1e-3 and all(item["passed"] == 0 for item in data["passage"] if item["size"] > 5e-3)
    assert set(data) >= {"engine", "particles", "duration", "profile", "mean_conveying_velocity", "passage", "deck_load", "partial"}
    assert data["geometry"] == "strip" and data["deck_load"]["force"]["components"] == ["t", "w", "n"]
    assert len(data["deck_load"]["moment"]["mean"]) == 3 and data["particles"] > 0
    completed = run("view", "--dem", str(folder), "--save", str(tmp_path / "view.html"), "--no-browser")
    assert completed.returncode == 0 and (tmp_path / "view.html").stat().st_size > 10_000, completed.stderr


def test_the_cli_cells_on_the_spatial_machine():
    """pneuvib dem on the hexapod takes cells by default, as on a planar machine: the planar JSON's
    keys, each cell's velocity along and across the deck beside the surface particle model's, and
    the load in 3-D (force (t, w, n), the moment's vector), the bed's weight normal to the deck."""
    argv = ("dem", "--particles", "9", "--duration", "0.1", "--points", "2", "--set", "material.restitution=0.3", "--json")
    planar, spatial = (json.loads(run(*argv, "--machine", machine).stdout) for machine in ("reference", "hexapod"))
    assert set(spatial) == set(planar) and spatial["geometry"] == "cells"
    for point in spatial["profile"]:
        assert set(point) == set(planar["profile"][0])
        assert len(point["conveying_velocity"]) == len(point["particle_model_velocity"]) == 2
    load = spatial["deck_load"]
    assert load["force"]["components"] == ["t", "w", "n"] and len(load["moment"]["mean"]) == 3
    assert -load["force"]["mean"][2] == pytest.approx(spatial["bed_weight"], rel=0.05)
