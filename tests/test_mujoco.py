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
def test_steady_state_of_matches_mujoco(reference_machine, design):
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


def test_the_hexapod_in_mujoco_moves_as_its_periodic_orbit():
    """The spatial MJCF (a free platform, universal joints at the bases, ball closures at the
    platform pivots) stepped by MuJoCo to its steady state, against pneuvib's periodic orbit in six
    coordinates: measured 5.4e-4 on the CM's amplitudes, 1.1e-3 on the rotation's and 1.6e-3 rad on
    the CM's phases at a 50 µs step (2.0e-3, 4.2e-3, 6.5e-3 at 100 µs: MuJoCo's soft closures, falling
    with its step)."""
    from pneuvib.machine import load_machine
    from pneuvib.steady_state.methods import steady_state_of

    hexapod = load_machine("hexapod")
    ours = steady_state_of(hexapod, "periodic")
    theirs, _ = MujocoMachine(hexapod, timestep=5e-5).steady_state_rollout(tolerance=1e-7)
    assert np.allclose(theirs.cm_amplitude, ours.cm_amplitude, rtol=3e-3)
    assert np.allclose(theirs.rotation_amplitude, ours.rotation_amplitude, rtol=6e-3)
    assert np.max(np.abs(np.angle(np.exp(1j * (theirs.cm_phase - ours.cm_phase))))) < 8e-3
    assert theirs.ellipse.xa == pytest.approx(ours.cm_amplitude[0], rel=3e-3)
