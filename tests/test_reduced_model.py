"""`pneuvib simulate --json` against an independent reduced model (3-DOF platform, massless legs)."""

from __future__ import annotations

import json

import pytest

from pneuvib.cli.main import main
from pneuvib.machine import load_machine
from pneuvib.ellipse import Ellipse
from reduced_platform_model import ReducedPlatformModel

MASSLESS = ["leg_masses.cylinder=1e-6", "leg_masses.piston=1e-6"]
DESIGN_POINTS = [
    [],
    ["drive.force_amplitude=845"],
    ["drive.phase_offset=2.042"],
    ["supports.stiffness=7e4"],
    ["drive.force_amplitude=455", "drive.phase_offset=1.0996", "supports.stiffness=1.3e5"],
]


def run_cli_json(capsys, overrides):
    argv = ["simulate", "--json"]
    for override in overrides:
        argv += ["--set", override]
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("design", DESIGN_POINTS, ids=lambda d: ",".join(d) or "nominal")
def test_simulate_matches_reduced_model(capsys, design):
    overrides = MASSLESS + design
    result = run_cli_json(capsys, overrides)
    xa, phase_x, za, phase_z = ReducedPlatformModel(load_machine(overrides=overrides)).steady_harmonics()
    expected = Ellipse.from_harmonics(xa, phase_x, za, phase_z)
    ellipse = result["ellipse"]
    for key in ("xa", "za", "a", "b"):
        # measured: at most 8.0e-6 over the five designs (python benchmarks/accuracy.py reduced)
        assert ellipse[key] == pytest.approx(getattr(expected, key), rel=1e-4), key
    assert result["max_constraint_violation"] < 1e-6
    assert set(result) >= {"ellipse", "mean", "periods", "max_constraint_violation", "wall_s"}
    assert set(ellipse) == {"xa", "za", "phase_x", "phase_z", "a", "b", "alpha_deg"}
