"""The meshcat viewer in a real browser (headless Debian chromium), the saved page, and no orphans."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from command_line import run

from headless_chromium import CHROMIUM, HeadlessChromium, colour_pixels
from pneuvib.model import MachineModel
from pneuvib.steady_state import simulate_machine
from pneuvib.viewer import MeshcatViewer, Playback

if CHROMIUM is None and not os.environ.get("CI"):
    pytest.skip("chromium is not installed (.ci/run installs it)", allow_module_level=True)

SERVER_MODULES = ("pneuvib.viewer.loopback_meshcat_server", "meshcat.servers.zmqserver")


def meshcat_servers():
    """Command lines of running meshcat server processes."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            except OSError:
                continue
            if any(module in command for module in SERVER_MODULES):
                found.append(f"{entry.name}: {command}")
    return found


@pytest.fixture(scope="module")
def scene(reference_machine):
    model = MachineModel(reference_machine)
    playback = Playback.from_steady_state(model, simulate_machine(reference_machine))
    return model, playback


def check_frames(browser, session):
    browser.wait(4.0)  # the scene loads and the animation starts
    first = browser.screenshot(session)
    browser.wait(0.45)  # a third of a period at the default slow motion (x20)
    second = browser.screenshot(session)
    counts = colour_pixels(first)
    assert counts["platform"] > 2000, counts
    assert counts["support"] > 300 and counts["actuator"] > 300, counts
    changed = np.any(np.abs(first.astype(int) - second.astype(int)) > 40, axis=2)
    assert changed.sum() > 500, "two animation frames look the same"
    return first, second


def test_live_viewer_and_saved_page_in_chromium(scene, tmp_path):
    model, playback = scene
    saved = tmp_path / "machine.html"
    with MeshcatViewer(model) as viewer:
        assert viewer.url.startswith("http://127.0.0.1:")
        viewer.show(playback)
        viewer.save(saved)
        with HeadlessChromium() as browser:
            live = browser.open(viewer.url)
            check_frames(browser, live)
    assert viewer.server.process.poll() is not None
    with HeadlessChromium() as browser:
        page = browser.open(saved.as_uri())
        check_frames(browser, page)
        urls = browser.requested_urls(page)
    outside = [u for u in urls if not u.startswith(("file://", "data:", "blob:", "http://127.0.0.1"))]
    assert urls and not outside, outside


@pytest.mark.parametrize("source", ["kinematics", "optimum"])
def test_view_command_saves_without_display_and_leaves_no_server(tmp_path, source):
    out = tmp_path / "x.html"
    environment = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    completed = subprocess.run(
        [sys.executable, "-m", "pneuvib.cli.main", "view", "--save", str(out), "--no-browser", "--from", source],
        capture_output=True,
        text=True,
        timeout=300,
        env=environment,
    )
    assert completed.returncode == 0, completed.stderr
    assert out.stat().st_size > 100_000 and "<html" in out.read_text()[:2000].lower()
    assert not meshcat_servers()


def test_the_spatial_machine_in_chromium(tmp_path):
    """pneuvib view on the hexapod: its saved page shows the platform, both kinds of leg and a
    moving 3-D motion; a magnification asked for is capped with a warning (the default's cap is in
    the caption only); --from kinematics needs a [kinematics] path, and plays it where the machine
    has one."""
    out = tmp_path / "hexapod.html"
    environment = {k: v for k, v in os.environ.items() if k != "DISPLAY"}
    completed = subprocess.run(
        [
            sys.executable,
            "-m",
            "pneuvib.cli.main",
            "view",
            "--machine",
            "hexapod",
            "--save",
            str(out),
            "--no-browser",
            "--particles",
            "0",
            "--magnify",
            "200",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=environment,
    )
    assert completed.returncode == 0, completed.stderr
    assert "the tilt is shown" in completed.stderr and "spatial" in completed.stdout
    with HeadlessChromium() as browser:
        check_frames(browser, browser.open(out.as_uri()))
    completed = run("view", "--machine", "hexapod", "--from", "kinematics", "--no-browser")
    assert completed.returncode == 2 and "--from" in completed.stderr and "Traceback" not in completed.stderr
    path = ("--set", "kinematics.semi_axis_x=0.002", "--set", "kinematics.semi_axis_z=0.0005")
    completed = run("view", "--machine", "hexapod", *path, "--from", "kinematics", "--save", str(tmp_path / "path.html"), "--no-browser")
    assert completed.returncode == 0 and "section-5 path" in completed.stdout, completed.stderr
    assert not meshcat_servers()


def test_no_meshcat_server_outlives_the_tests():
    assert not meshcat_servers()
