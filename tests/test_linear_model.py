"""The linearised machine against an independent nonlinear reduced model, and the paper's section 3 as its special case."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from pneuvib.cli.main import main
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.linear import LinearModel
from pneuvib.ellipse import Ellipse
from reduced_platform_model import ReducedPlatformModel

CORNERS = [{}] + [
    {"drive.force_amplitude": 650 * f, "drive.phase_offset": math.pi / 2 * d, "supports.stiffness": 1e5 * k}
    for f, d, k in itertools.product((0.7, 1.3), repeat=3)
]


@pytest.mark.parametrize("design", CORNERS, ids=lambda d: "nominal" if not d else "corner")
def test_linear_ellipse_matches_the_nonlinear_reduced_model(massless_legs_machine, design):
    machine = massless_legs_machine.with_overrides(design)
    linear = LinearModel(machine).response().ellipse
    expected = Ellipse.from_harmonics(*ReducedPlatformModel(machine).steady_harmonics(periods=12, samples=128))
    for key in ("xa", "za", "a", "b"):
        assert getattr(linear, key) == pytest.approx(getattr(expected, key), rel=1e-3), key


def test_natural_frequencies_match_an_independent_eigen_analysis(massless_legs_machine):
    hand = ReducedPlatformModel(massless_legs_machine, damping=0.0)
    pose = hand.equilibrium()
    stiffness = -hand.mass_matrix() @ hand.stiffness_jacobian(pose)
    expected = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(hand.mass_matrix(), stiffness)).real)) / (2 * math.pi)
    model = LinearModel(massless_legs_machine)
    assert model.equilibrium == pytest.approx(pose, abs=1e-8)  # the 1e-6 kg legs weigh a little
    assert model.modes().frequencies == pytest.approx(expected, rel=1e-3)


def test_paper_section_3_from_hand_stiffnesses(massless_legs_machine):
    """The paper's section 3 with k_x, k_z, c_x, c_z worked out by hand from the pivot geometry.

    Each leg pushes the platform with T u (u its unit vector, T = −k (L − L0) + mean drive): a
    displacement δr turns u by (I − u uᵀ) δr / L, so the legs' translational stiffness is
    Σ k u uᵀ − (T / L)(I − u uᵀ) and their damping Σ c u uᵀ. The machine is symmetric about
    x = 0, so z decouples and the paper's 1-DOF formulas give its response exactly; x couples
    with the tilt, so for x they are only the special case.
    """
    machine = massless_legs_machine
    hand = ReducedPlatformModel(machine)
    x, z, tilt = hand.equilibrium()
    k, c, f0, omega = machine.supports.stiffness, machine.supports.damping, machine.drive.force_amplitude, machine.drive.angular_frequency
    mass = machine.platform.mass
    stiffness, damping, force = np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2, dtype=complex)
    for leg in machine.legs:
        pivot = np.array([x + leg.platform_x * math.cos(tilt), z + leg.platform_x * math.sin(tilt)])
        d = pivot - np.array([leg.base_x, 0.0])
        length = np.linalg.norm(d)
        u = d / length
        rest = math.hypot(leg.platform_x - leg.base_x, machine.geometry.pivot_height)
        tension = -k * (length - rest) + (f0 if leg.is_actuator else 0.0)
        stiffness += k * np.outer(u, u) - tension / length * (np.eye(2) - np.outer(u, u))
        damping += c * np.outer(u, u)
        if leg.is_actuator:  # F0 sin(ωt − φ) = Re(−i e^{−iφ} F0 e^{iωt}) along the leg
            lag = machine.drive.phase_offset if leg.actuator == "lag" else 0.0
            force += f0 * u * (-1j * np.exp(-1j * lag))
    model = LinearModel(machine)
    assert np.diag(model.stiffness)[:2] == pytest.approx(np.diag(stiffness), rel=1e-6)
    assert np.diag(model.damping)[:2] == pytest.approx(np.diag(damping), rel=1e-6)
    response = model.response()
    for axis, name in ((1, "z"), (0, "x")):
        p2, n = stiffness[axis, axis] / mass, damping[axis, axis] / (2 * mass)
        amplitude = abs(force[axis]) / (mass * math.sqrt((p2 - omega**2) ** 2 + 4 * n**2 * omega**2))
        lag = math.atan2(2 * n * omega, p2 - omega**2)
        phase = np.angle(force[axis]) - lag
        found = response.amplitudes[axis]
        if name == "z":
            assert abs(found) == pytest.approx(amplitude, rel=1e-5)
            assert math.remainder(np.angle(found) - phase, 2 * math.pi) == pytest.approx(0.0, abs=1e-5)
        else:  # the x-tilt coupling moves x_a by tens of per cent
            assert abs(found) != pytest.approx(amplitude, rel=0.1)


def hand_state_matrix(hand, pose, h=1e-7):
    """∂(ẏ, ÿ)/∂(y, ẏ) of the hand model at rest at ``pose``, by central differences."""
    state = np.r_[pose, np.zeros(3)]
    columns = []
    for i in range(6):
        e = np.zeros(6)
        e[i] = h
        columns.append((hand.rhs(0.0, state + e, sinusoid=False) - hand.rhs(0.0, state - e, sinusoid=False)) / (2 * h))
    return np.array(columns).T


@pytest.mark.parametrize("damping", [1.5e3, 100.0], ids=["overdamped", "light"])
def test_damped_modes_are_the_hand_models_state_space_eigenvalues(massless_legs_machine, damping):
    machine = massless_legs_machine.with_overrides({"supports.damping": damping})
    hand = ReducedPlatformModel(machine)
    expected = np.linalg.eigvals(hand_state_matrix(hand, hand.equilibrium()))
    modes = LinearModel(machine).modes()
    found = [m.eigenvalue for m in modes.damped] + [m.eigenvalue.conjugate() for m in modes.damped if m.oscillating]
    assert len(found) == 6 and modes.overdamped == (damping > 1e3)
    for value in expected:
        assert min(abs(value - f) for f in found) < 1e-3 * abs(value)
    for mode in modes.damped:
        if mode.oscillating:
            assert mode.damping_ratio == pytest.approx(-mode.eigenvalue.real / abs(mode.eigenvalue))
            assert mode.natural_frequency == pytest.approx(abs(mode.eigenvalue) / (2 * math.pi))


def test_modes_command(capsys):
    assert main(["modes", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["regime"] == "pre-resonant" and len(data["frequencies_hz"]) == 3
    assert all(f > 16 for f in data["frequencies_hz"])
    mass = np.array(data["mass_matrix"])
    stiffness = np.array(data["stiffness_matrix"])
    assert [m["frequency_hz"] for m in data["modes"]] == data["frequencies_hz"]
    for mode, column in zip(data["modes"], data["mode_shapes"]["columns"]):
        shape = np.array([mode["shape"][c] for c in ("x", "z", "tilt")])
        assert shape == pytest.approx(column)  # columns[i] is mode i + 1
        assert shape @ mass @ shape == pytest.approx(1.0)  # the one normalisation, stated
        omega = 2 * math.pi * mode["frequency_hz"]
        assert stiffness @ shape == pytest.approx(omega**2 * mass @ shape, rel=1e-8, abs=1e-6 * np.abs(stiffness).max())
    assert "mass" in data["shape_normalisation"] and data["overdamped"] is True
    assert all(not m["oscillating"] for m in data["damped_modes"])


def test_modes_summary_states_its_normalisation(capsys):
    assert main(["modes"]) == 0
    out = capsys.readouterr().out
    assert "mass-normalised" in out and "overdamped" in out


@pytest.mark.parametrize("method", ["linear", "periodic", "auto"])
def test_simulate_methods_agree_with_the_time_simulation(capsys, method):
    assert main(["simulate", "--json"]) == 0
    time_result = json.loads(capsys.readouterr().out)
    assert main(["simulate", "--json", "--method", method]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["method"] == ("linear" if method == "auto" else method)
    for key in ("xa", "za", "a", "b"):
        assert result["ellipse"][key] == pytest.approx(time_result["ellipse"][key], rel=1e-3)


def test_auto_falls_back_outside_the_validated_range(capsys):
    assert main(["simulate", "--json", "--method", "auto", "--set", "drive.force_amplitude=2000"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["method"] == "time" and "validated" in result["method_note"]


def test_designs_solved_together_match_designs_solved_alone(reference_machine):
    """One batched Newton iteration over many designs gives each design's own linear model."""
    designs = [reference_machine.with_overrides(d) for d in CORNERS[1:4]]
    parameters = np.array([nominal_vector(machine) for machine in designs])
    together = LinearModel.for_designs(reference_machine, parameters)
    for machine, model in zip(designs, together):
        alone = LinearModel(machine)
        assert model.equilibrium == pytest.approx(alone.equilibrium, abs=1e-12)
        assert model.response().ellipse.a == pytest.approx(alone.response().ellipse.a, rel=1e-12)


def test_a_model_keeps_its_values_when_another_design_is_evaluated(reference_machine):
    first = LinearModel(reference_machine)
    d_strokes, stiffness = first.d_strokes.copy(), first.stiffness.copy()
    stiffer = nominal_vector(reference_machine) * [1.3, 1.0, 1.3, 1.0, 1.0]
    LinearModel(reference_machine, stiffer, dynamics=first.dynamics)
    assert np.array_equal(first.d_strokes, d_strokes) and np.array_equal(first.stiffness, stiffness)
