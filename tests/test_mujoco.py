"""The time simulation against MuJoCo running the same machine (default leg masses)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

pytest.importorskip("mujoco")

from pneuvib.export.mjcf import machine_mjcf  # noqa: E402
from pneuvib.export.mujoco_simulation import MujocoMachine  # noqa: E402
from pneuvib.steady_state import simulate_machine  # noqa: E402


PRELOADED = [
    f"legs.{leg}.{key}={value}"
    for leg, rod in (("leg1", 6.4e5), ("leg3", 6.4e5), ("leg4", 8.6e5), ("leg6", 8.6e5))
    for key, value in (("charge_pressure", 6.8e5), ("rod_pressure", rod))
]  # the supports' preloads tilt the platform


@pytest.mark.parametrize(
    "design", [[], ["supports.stiffness=7e4", "drive.phase_offset=2.042"], PRELOADED], ids=["nominal", "design", "preloaded"]
)
def test_steady_ellipse_matches_mujoco(reference_machine, design):
    machine = reference_machine.with_overrides(design)
    ours = simulate_machine(machine)
    theirs = MujocoMachine(machine, timestep=5e-5).steady_state(periods=10)
    # measured (python benchmarks/accuracy.py mujoco): at most 2.9e-4 relative (MuJoCo's soft closures at
    # 50 us), alpha 4.4e-4 rad, mean 2.9e-7 m
    for key in ("xa", "za", "a", "b"):
        assert getattr(ours.ellipse, key) == pytest.approx(getattr(theirs.ellipse, key), rel=3e-3), key
    assert ours.ellipse.alpha == pytest.approx(theirs.ellipse.alpha, abs=4e-3)
    assert ours.mean == pytest.approx(theirs.mean, abs=3e-6)
    assert theirs.max_constraint_violation < 1e-4  # MuJoCo's closures are soft


def test_pinocchio_reads_the_mjcf_with_its_closures(reference_machine, tmp_path):
    path = tmp_path / "machine.xml"
    path.write_text(machine_mjcf(reference_machine))
    model, point_constraints, frame_constraints = pin.buildModelAndConstraintsFromMJCF(str(path))
    assert model.nv == 15
    assert len(point_constraints) == len(reference_machine.legs) and len(frame_constraints) == 0
    masses = sum(inertia.mass for inertia in model.inertias)
    legs = reference_machine.leg_masses
    assert masses == pytest.approx(reference_machine.platform.mass + 6 * (legs.cylinder + legs.piston))
    assert np.isfinite(pin.neutral(model)).all()
