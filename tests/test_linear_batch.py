"""The compiled, batched linear model of a sweep (#15 item 1): its stiffness, damping and mass
against central differences of the full chain's constraint dynamics (Pinocchio), the foundation loads by hand, the compiled against CasADi's virtual machine, and the
sweep's batched rows against the design-by-design route; the vectorised pieces it stands on (the
condition number in closed form, the ellipse's axes) against LAPACK."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from pneuvib.dynamics.reduced_expressions import rest_functions
from pneuvib.compiled_function import compiled
from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.ellipse.ellipse import paper_axes, principal_axes
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.feasibility.feasibility_report import feasibility_columns, feasibility_report, harmonic_foundation_loads
from pneuvib.kinematics.inverse_kinematics import InverseKinematics
from pneuvib.linear import LinearModel
from pneuvib.linear.linear_batch import LinearBatch
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.sweep.design_evaluation import evaluate_designs
from test_leg_values import OWN


def designs(machine, count, seed=0):
    nominal = nominal_vector(machine)
    return np.vstack([nominal, nominal * (1.0 + np.random.default_rng(seed).uniform(-0.3, 0.3, (count - 1, 5)))])


def full_chain_linearisation(machine, pose, p):
    """A_y = ∂ÿ/∂y and A_ẏ = ∂ÿ/∂ẏ at rest at ``pose`` under the mean drive (F0 held, no wave), by
    central differences of Pinocchio's constraintDynamics on the full chain (the legs assembled
    by the model's own closure, no chart), and the reduced mass Qᵀ M Q from crba."""
    import pinocchio as pin

    from pneuvib.dynamics import MachineDynamics
    from pneuvib.kinematics import joint_motion
    from pneuvib.machine.design_parameters import DesignParameters

    reduced = ReducedMachineDynamics(machine)
    model_ = reduced.machine_model
    full = MachineDynamics(model_, DesignParameters.from_vector(p))
    full.law.ideal_drive = lambda times, p_, sinusoid=True: full.law.amplitudes(p_, len(np.atleast_1d(times)))  # the mean force only
    data = model_.model.createData()

    def acceleration(pose_, rate_):
        q = model_.configuration_at_pose(*pose_)
        v, _ = joint_motion(model_, q, rate_, np.zeros(3))
        a = full.acceleration(0.0, q, v)
        pin.forwardKinematics(model_.model, data, q, v, a)
        pin.updateFramePlacements(model_.model, data)
        linear = pin.getFrameClassicalAcceleration(model_.model, data, model_.platform_frame, pin.LOCAL_WORLD_ALIGNED).linear
        return np.array([linear[0], linear[2], a[model_.platform_v.start + 2]])

    def central(function, x, step):
        return np.array([(function(x + step * e) - function(x - step * e)) / (2 * step) for e in np.eye(3)]).T

    by_pose = central(lambda y: acceleration(y, np.zeros(3)), pose, 1e-6)
    by_rate = central(lambda r: acceleration(pose, r), np.zeros(3), 1e-4)
    q = model_.configuration_at_pose(*pose)
    tangent = reduced.chart.tangent(pose)
    mass = tangent.T @ pin.crba(model_.model, data, q) @ tangent
    return by_pose, by_rate, mass


@pytest.mark.parametrize("own", [False, True])
def test_the_batch_is_the_full_chains_linearisation(reference_machine, own):
    """K, C and M of a batch at each design's equilibrium against central differences of the full
    chain's constraint dynamics (measured 3e-8, the differences' error), and each design of the
    batch as it is alone (a batch of one: its modes by scipy's generalised eigh)."""
    machine = (
        reference_machine.with_overrides({**OWN, "legs.leg3.charge_pressure": 3e5, "legs.leg3.rod_pressure": 2e5})
        if own
        else reference_machine
    )
    dynamics = ReducedMachineDynamics(machine)
    parameters = designs(machine, 6)
    batch = LinearBatch(dynamics, parameters)
    assert 2 * len(batch) <= batch.evaluations <= 4 * len(batch)
    ellipses = batch.ellipses()
    for k, p in enumerate(parameters[:2]):
        by_pose, by_rate, mass = full_chain_linearisation(machine, batch.equilibrium[k], p)
        assert np.allclose(batch.mass[k], mass, rtol=0, atol=1e-10 * np.max(np.abs(mass)))
        assert np.allclose(-np.linalg.solve(batch.mass[k], batch.stiffness[k]), by_pose, rtol=0, atol=3e-7 * np.max(np.abs(by_pose)))
        assert np.allclose(-np.linalg.solve(batch.mass[k], batch.damping[k]), by_rate, rtol=0, atol=3e-7 * np.max(np.abs(by_rate)))
    for k, p in enumerate(parameters):
        model = LinearModel(machine, p, dynamics=dynamics)
        response, modes = model.response(), model.modes()
        assert np.allclose(batch.equilibrium[k], response.equilibrium, rtol=0, atol=1e-12)
        assert np.allclose(batch.amplitudes[k], response.amplitudes, rtol=1e-9, atol=1e-9 * np.max(np.abs(response.amplitudes)))
        for name in ("xa", "za", "a", "b"):
            assert ellipses[name][k] == pytest.approx(getattr(response.ellipse, name), rel=1e-9)
        assert ellipses["alpha"][k] == pytest.approx(response.ellipse.alpha, abs=1e-9)
        assert np.allclose(batch.frequencies[k], modes.frequencies, rtol=1e-9)
        assert np.allclose(batch.damping_ratios[k], modes.damping_ratios, rtol=1e-8)
        assert np.allclose(batch.stroke_amplitudes[k], response.stroke_amplitudes, rtol=1e-8, atol=1e-14)


def test_machines_of_one_structure_share_the_parametric_functions(reference_machine):
    """Machines of other pivots, H0, masses, bores and legs' own values, in one batch on the
    reference machine's parametric Functions (fed each machine's values), against LinearModel on
    each machine's own model built from its URDF text (its own Functions); the reference
    machine's own values give the batch of its own Functions; machines of another structure are
    refused (None)."""
    machines = [reference_machine.with_overrides(overrides) for _, overrides in GEOMETRY_POINTS]
    dynamics = ReducedMachineDynamics(machines[0])
    parameters = np.array([nominal_vector(machine) for machine in machines])
    batch = LinearBatch(dynamics, parameters, machines=np.array([dynamics.machine_values(machine) for machine in machines]))
    for k, machine in enumerate(machines):
        own = ReducedMachineDynamics(machine)
        model = LinearModel(machine, parameters[k], dynamics=own)
        response, modes = model.response(), model.modes()
        assert np.allclose(batch.equilibrium[k], response.equilibrium, rtol=0, atol=1e-12)
        assert np.allclose(batch.amplitudes[k], response.amplitudes, rtol=1e-9, atol=1e-9 * np.max(np.abs(response.amplitudes)))
        assert np.allclose(batch.frequencies[k], modes.frequencies, rtol=1e-9)
        assert np.allclose(batch.mean_strokes[k], response.mean_strokes, rtol=0, atol=1e-13)
    assert len({round(float(value), 9) for value in batch.frequencies[:, 0]}) == len(machines)  # they differ
    nominal = designs(machines[0], 4)
    fixed = LinearBatch(dynamics, nominal)
    shared = LinearBatch(dynamics, nominal, machines=np.tile(dynamics.machine_values(), (4, 1)))
    assert np.allclose(shared.amplitudes, fixed.amplitudes, rtol=1e-12, atol=1e-15)
    assert dynamics.machine_values(reference_machine) is None  # leg4 takes the design's k there: another law's structure
    assert dynamics.machine_values(machines[0].with_overrides({"supports.model": "gas"})) is None


def test_the_batchs_foundation_loads_by_hand(reference_machine, massless_legs_machine):
    """The mean vertical load is the weight of every moving part; with massless legs the first
    harmonics are the platform's inertia forces m ω² Y; and they are the nonlinear RNEA's along the
    same harmonic orbit to the linear model's own order."""
    machine = reference_machine
    moving = machine.platform.mass + len(machine.legs) * (machine.leg_masses.cylinder + machine.leg_masses.piston)
    batch = LinearBatch(ReducedMachineDynamics(machine), designs(machine, 5))
    loads = harmonic_foundation_loads(batch.wrench_mean, batch.wrench_amplitudes)
    assert np.allclose(-loads["force_z"]["mean"], moving * 9.81, rtol=1e-12)
    assert np.all(np.abs(loads["force_x"]["mean"]) < 1e-9 * moving * 9.81)
    assert np.allclose(loads["force_z"]["peak"], loads["force_z"]["mean"] - loads["force_z"]["amplitude"])
    for k in range(len(batch)):
        period = PlatformPeriod.from_harmonics(batch.equilibrium[k], batch.amplitudes[k], batch.parameters[k, 4])
        full = feasibility_report(machine, period, resonance=False).check("foundation_loads").details
        for name in ("force_x", "force_z", "moment_y"):
            scale = abs(full["force_z"]["mean"])
            assert loads[name]["amplitude"][k] == pytest.approx(full[name]["amplitude"], rel=2e-3, abs=1e-6 * scale)
            assert loads[name]["mean"][k] == pytest.approx(full[name]["mean"], abs=2e-3 * scale)
    light = LinearBatch(ReducedMachineDynamics(massless_legs_machine), designs(massless_legs_machine, 5, seed=1))
    omega, mass = light.parameters[:, 4], massless_legs_machine.platform.mass
    wrench = harmonic_foundation_loads(light.wrench_mean, light.wrench_amplitudes)
    for name, axis in (("force_x", 0), ("force_z", 1)):
        assert np.allclose(wrench[name]["amplitude"], mass * omega**2 * np.abs(light.amplitudes[:, axis]), rtol=1e-5)


def test_compiled_functions_are_the_virtual_machines(reference_machine, tmp_path, monkeypatch):
    monkeypatch.setenv("PNEUVIB_CACHE", str(tmp_path))
    _, linearisation = rest_functions(ReducedMachineDynamics(reference_machine))
    fast = compiled(linearisation)
    assert list(tmp_path.glob("rest_linearisation-*.so")) and fast.name() == "rest_linearisation"
    pose, p = np.array([1e-4, 0.2503, 2e-3]), nominal_vector(reference_machine)
    for ours, theirs in zip(fast(pose, p), linearisation(pose, p)):
        assert np.allclose(np.array(ours), np.array(theirs), rtol=1e-13, atol=1e-13 * max(1.0, np.max(np.abs(np.array(theirs)))))
    monkeypatch.setenv("PNEUVIB_CACHE", str(tmp_path / "other"))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    import pneuvib.compiled_function as module

    monkeypatch.setattr(module, "_WARNED", [])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert compiled(linearisation) is linearisation  # uncompiled, with one warning saying so
    assert any("uncompiled" in str(w.message) for w in caught)


def test_the_condition_number_in_closed_form_is_lapacks(reference_machine):
    kinematics = InverseKinematics(reference_machine)
    rng = np.random.default_rng(5)
    poses = np.array([0.0, reference_machine.geometry.pivot_height, 0.0]) + rng.uniform(-1, 1, (9000, 3)) * [0.02, 0.02, 0.3]
    jacobian = kinematics.velocity_jacobian(poses) * np.array([1.0, 1.0, 1.0 / kinematics.characteristic_length])
    singular = np.linalg.svd(jacobian, compute_uv=False)
    assert np.allclose(kinematics.condition(poses), singular[:, 0] / singular[:, -1], rtol=1e-10)


def test_vectorised_ellipse_axes_are_the_papers():
    """principal_axes on arrays (batched SVD) against the paper's Eqs. (3)–(5), element by element."""
    rng = np.random.default_rng(2)
    values = rng.uniform([1e-4, -np.pi, 1e-4, -np.pi], [3e-3, np.pi, 3e-3, np.pi], (50, 4))
    a, b, alpha = principal_axes(*values.T)
    for k, row in enumerate(values):
        paper_a, paper_b, paper_alpha = paper_axes(*map(float, row))
        assert a[k] == pytest.approx(paper_a, rel=1e-9) and b[k] == pytest.approx(paper_b, rel=1e-9, abs=1e-15)
        assert math.remainder(alpha[k] - paper_alpha, math.pi) == pytest.approx(0.0, abs=1e-7)


def test_the_batch_columns_are_the_reports(reference_machine):
    """feasibility_columns on many orbits against FeasibilityReport.columns of each, a violated
    stroke and a violated actuator force among them (the foundation loads given, as they are)."""
    machine = reference_machine
    batch = LinearBatch(ReducedMachineDynamics(machine), designs(machine, 6))
    poses = batch.poses()
    poses[2] += [0.0, 0.02, 0.0]  # a stroke past its limit
    parameters = batch.parameters.copy()
    loads = harmonic_foundation_loads(batch.wrench_mean, batch.wrench_amplitudes)
    columns = feasibility_columns(
        machine,
        poses,
        force_amplitude=parameters[:, 0],
        frequencies=batch.frequencies,
        drive_frequency=parameters[:, 4] / (2 * np.pi),
        foundation=loads,
    )
    assert not columns["strokes_ok"][2] and not columns["feasible"][2]
    for k in range(len(batch)):
        design = machine.with_overrides({"drive.force_amplitude": parameters[k, 0], "drive.frequency": parameters[k, 4] / (2 * np.pi)})
        period = PlatformPeriod(2 * np.pi * np.arange(16) / (16 * parameters[k, 4]), poses[k], parameters[k, 4])
        model = LinearModel(
            design.with_overrides(
                {"drive.phase_offset": parameters[k, 1], "supports.stiffness": parameters[k, 2], "supports.damping": parameters[k, 3]}
            )
        )
        report = feasibility_report(design, period, modes=model.modes(), foundation=False).columns()
        for name, value in report.items():
            if isinstance(value, bool) or isinstance(value, np.bool_):
                assert bool(columns[name][k]) == value, (k, name)
            else:
                assert columns[name][k] == pytest.approx(value, rel=1e-6, abs=1e-12), (k, name)


GEOMETRY_POINTS = [
    (
        f"g{i}",
        {
            "legs.leg2.base_x": -0.14 + 0.01 * i,
            "legs.leg5.base_x": 0.13 - 0.008 * i,
            "geometry.pivot_height": 0.23 + 0.01 * i,
            "platform.mass": 11.0 + 0.5 * i,
            "legs.leg3.bore": 0.032 + 0.002 * i,
            "legs.leg1.platform_x": -0.3 + 0.01 * i,
            "legs.leg4.stiffness": 9e4 + 1e4 * i,
            "legs.leg5.phase": 1.0 + 0.2 * i,
            "drive.force_amplitude": 300.0 + 60.0 * i,
        },
    )
    for i in range(6)
]


@pytest.mark.parametrize("varied", ["design parameters", "geometry"])
def test_the_sweeps_batched_rows_are_the_design_by_design_rows(reference_machine, monkeypatch, varied):
    """The linear method's chunk as one batch against the same designs evaluated one by one (the
    batch route switched off): the outputs and feasibility to the Newton tolerance's 3e-8, the
    foundation loads to the linear model's order. Designs that set design parameters share the
    machine's compiled Functions; designs that set its geometry (pivots, H0), masses, bores and
    legs' own values are machines of one structure, which share the parametric Functions (fed each
    machine's values), while one by one each has its own model, updated from the last."""
    from pneuvib.sweep import design_evaluation

    data = reference_machine.to_dict()
    if varied == "geometry":
        points = GEOMETRY_POINTS
    else:
        points = [(f"d{i}", {"supports.stiffness": 7e4 + 5e3 * i, "drive.force_amplitude": 300.0 + 60.0 * i}) for i in range(6)]
    batch_columns, batches = design_evaluation._linear_batch_columns, []

    def spy(*arguments, **options):
        batches.append(batch_columns(*arguments, **options))
        return batches[-1]

    with monkeypatch.context() as patch:
        patch.setattr(design_evaluation, "_linear_batch_columns", spy)
        batched = evaluate_designs(points, data, "linear", {}).to_pylist()
    assert len(batches) == 1 and batches[0] is not None  # one batch, not the design-by-design route
    with monkeypatch.context() as patch:
        patch.setattr(design_evaluation, "_linear_batch_columns", lambda *arguments, **options: None)
        alone = evaluate_designs(points, data, "linear", {}).to_pylist()
    assert not any(row["actuator_force_ok"] for row in batched[2:]) and batched[0]["actuator_force_ok"]
    for ours, theirs in zip(batched, alone):
        assert set(theirs) == set(ours) and ours["error"] == theirs["error"] == ""
        for name, value in ours.items():
            if name in ("design_key", "method", "error", "wall_s"):
                continue
            if isinstance(value, bool):
                assert value == theirs[name], name
            elif np.isnan(theirs[name]):
                assert np.isnan(value), name
            elif name.endswith("_peak"):
                # the harmonic's peak, mean ± amplitude, against the largest of the orbit's 16 samples, which may miss
                # it by amplitude (1 − cos(π/16)); its sign is a tie where the mean is nil (x, the y-moment): its size is not
                amplitude = theirs[name.replace("_peak", "_amplitude")]
                order = 3e-3 * abs(theirs["foundation_force_z_mean"])  # the linear model's own order
                assert abs(theirs[name]) - order <= abs(value) <= abs(theirs[name]) + amplitude * (1 - np.cos(np.pi / 16)) + order, name
            elif name.startswith("foundation_"):
                assert value == pytest.approx(theirs[name], rel=3e-3, abs=3e-3 * abs(theirs["foundation_force_z_mean"])), name
            else:
                assert value == pytest.approx(theirs[name], rel=1e-6, abs=1e-12), name
