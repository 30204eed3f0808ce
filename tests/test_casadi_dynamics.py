"""Exact derivatives of the reduced dynamics against central finite differences and the full chain;\nstrict canaries of upstream's constraint-dynamics derivatives."""

from __future__ import annotations

import importlib.metadata

import casadi
import numpy as np
import pinocchio as pin
import pytest

from pneuvib.dynamics.casadi_dynamics import machine_dynamics_function
from pneuvib.dynamics.reduced_machine_dynamics import ReducedMachineDynamics
from pneuvib.machine.design_parameters import nominal_vector
from pneuvib.dynamics import ClosedChainDynamics, MachineDynamics
from pneuvib.kinematics import joint_motion
from pneuvib.model import ClosedChainModel, MachineModel
from test_four_bar import FOUR_BAR


def relative_error(analytic, numeric):
    scale = np.max(np.abs(numeric))
    difference = np.max(np.abs(analytic - numeric))
    return difference / scale if scale > 0 else difference


def central_difference(function, x, step):
    columns = []
    for i in range(len(x)):
        dx = np.zeros(len(x))
        dx[i] = step
        columns.append((function(dx) - function(-dx)) / (2 * step))
    return np.array(columns).T


def test_machine_dynamics_function(reference_machine):
    function = machine_dynamics_function(reference_machine)
    p = nominal_vector(reference_machine)
    x = np.array([1e-3, 0.2515, 0.003, 0.05, -0.04, 0.3])
    t = 0.011
    xs, ts, ps = casadi.MX.sym("x", 6), casadi.MX.sym("t"), casadi.MX.sym("p", 5)
    out = function(xs, ts, ps)
    jacobians = casadi.Function("j", [xs, ts, ps], [casadi.jacobian(out, xs), casadi.jacobian(out, ts), casadi.jacobian(out, ps)])
    d_x, d_t, d_p = (np.array(j) for j in jacobians(x, t, p))
    value = lambda x_, t_, p_: np.array(function(x_, t_, p_)).ravel()  # noqa: E731
    scales = np.array([1e-4, 1e-4, 1e-3, 1e-3, 1e-3, 1e-3])
    numeric_x = np.array([(value(x + s * e, t, p) - value(x - s * e, t, p)) / (2 * s) for s, e in zip(scales * 1e-2, np.eye(6))]).T
    numeric_t = ((value(x, t + 1e-7, p) - value(x, t - 1e-7, p)) / 2e-7)[:, None]
    numeric_p = np.array([(value(x, t, p + 1e-6 * pi * e) - value(x, t, p - 1e-6 * pi * e)) / (2e-6 * pi) for pi, e in zip(p, np.eye(5))]).T
    assert relative_error(d_x, numeric_x) < 1e-6
    assert relative_error(d_t, numeric_t) < 1e-6
    assert relative_error(d_p, numeric_p) < 1e-6


MODELS = {"linear": {}, "gas": {"supports.model": "gas"}, "chamber": {"drive.model": "chamber", "drive.force_amplitude": 300.0}}


def random_state(machine, rng):
    """A pose near the reference, rates, a time and (with chambers) pressures near the ideal drive's."""
    pose = np.array([0.0, machine.geometry.pivot_height, 0.0]) + rng.uniform(-1, 1, 3) * [3e-3, 3e-3, 0.01]
    pressures = machine.pneumatics.atmospheric_pressure + 300.0 * rng.uniform(0.3, 1.7, 2) / (np.pi * 0.02**2)
    return pose, rng.normal(size=3) * [0.1, 0.1, 0.5], rng.uniform(0.0, 0.06), pressures


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("seed", [0, 1])
def test_reduced_dynamics_agree_with_the_full_chain(reference_machine, seed, model):
    """The projected reduced dynamics (closure forces eliminated) against Pinocchio's proximal
    constraintDynamics on the full chain, both with the one leg-force law, for every spring and
    drive model; and the chambers' pressure rates against the full chain's."""
    machine = reference_machine.with_overrides(MODELS[model])
    rng = np.random.default_rng(seed)
    reduced = ReducedMachineDynamics(machine)
    machine_model = reduced.machine_model
    pose, rate, t, pressures = random_state(machine, rng)
    auxiliary = pressures if model == "chamber" else None
    rates = np.asarray(reduced.function(np.r_[pose, rate, pressures if auxiliary is not None else []], t, nominal_vector(machine))).ravel()
    q = machine_model.configuration_at_pose(*pose)
    v, _ = joint_motion(machine_model, q, rate, np.zeros(3))
    full = MachineDynamics(machine_model)
    a = full.acceleration(t, q, v, auxiliary)
    model_, data = machine_model.model, machine_model.model.createData()
    pin.forwardKinematics(model_, data, q, v, a)
    pin.updateFramePlacements(model_, data)
    linear = pin.getFrameClassicalAcceleration(model_, data, machine_model.platform_frame, pin.LOCAL_WORLD_ALIGNED).linear
    expected = np.array([linear[0], linear[2], a[machine_model.platform_v.start + 2]])
    assert rates[3:6] == pytest.approx(expected, abs=1e-8 * np.max(np.abs(expected)))
    assert reduced.chart.states(pose[None], rate[None])[0][0] == pytest.approx(q, abs=1e-12)
    if auxiliary is not None:
        assert rates[6:] == pytest.approx(full.auxiliary_rates(t, q, v, auxiliary), rel=1e-9)


@pytest.mark.parametrize("model", MODELS)
def test_reduced_dynamics_jacobians_against_finite_differences(reference_machine, model):
    """CasADi's Jacobians of the compiled dynamics (by the state, the time and p), which the
    collocation and the linear model use, against central differences, seeded random state: every
    spring and drive model (the chamber's valve is smooth away from its shut and saturated points)."""
    machine = reference_machine.with_overrides(MODELS[model])
    reduced = ReducedMachineDynamics(machine)
    pose, rate, t, pressures = random_state(machine, np.random.default_rng(7))
    x = np.r_[pose, rate, pressures if model == "chamber" else []]
    p = nominal_vector(machine)
    xs, ts, ps = casadi.SX.sym("x", len(x)), casadi.SX.sym("t"), casadi.SX.sym("p", 5)
    out = reduced.function(xs, ts, ps)
    jacobians = casadi.Function("j", [xs, ts, ps], [casadi.jacobian(out, xs), casadi.jacobian(out, ts), casadi.jacobian(out, ps)])
    analytic = [np.array(j) for j in jacobians(x, t, p)]

    def value(x_, t_, p_):
        return np.array(reduced.function(x_, t_, p_)).ravel()

    steps = np.r_[np.full(3, 1e-6), np.full(3, 1e-5), np.full(len(x) - 6, 10.0)]
    numeric_x = np.array([(value(x + h * e, t, p) - value(x - h * e, t, p)) / (2 * h) for h, e in zip(steps, np.eye(len(x)))]).T
    numeric_t = ((value(x, t + 1e-7, p) - value(x, t - 1e-7, p)) / 2e-7)[:, None]
    numeric_p = np.array([(value(x, t, p + 1e-6 * pi * e) - value(x, t, p - 1e-6 * pi * e)) / (2e-6 * pi) for pi, e in zip(p, np.eye(5))]).T
    for exact, numeric in zip(analytic, (numeric_x, numeric_t, numeric_p)):
        assert relative_error(exact[3:6], numeric[3:6]) < 1e-6
        if model == "chamber":
            assert relative_error(exact[6:], numeric[6:]) < 1e-5


def test_reference_pose_rest_is_affine_in_force_and_stiffness(reference_machine):
    """The shortcut behind the static equilibria's first Newton step, against direct evaluations."""
    machine = reference_machine.with_overrides({"legs.leg1.charge_pressure": 5e5})  # one leg fixed by its charge
    reduced = ReducedMachineDynamics(machine)
    designs = nominal_vector(machine) * (1.0 + np.random.default_rng(3).uniform(-0.5, 0.5, (4, 5)))
    residual, jacobian = reduced.at_reference_pose(designs)
    for p, r, j in zip(designs, residual, jacobian):
        direct = [np.asarray(value) for value in reduced.rest[0](reduced.reference_pose, p)]
        assert relative_error(r, direct[0].ravel()) < 1e-10 and relative_error(j, direct[1]) < 1e-10  # roundoff


def example_robot_urdf(relative: str) -> str:
    """A URDF shipped by the example-robot-data wheel (data only: no Python loader on PyPI)."""
    distribution = importlib.metadata.distribution("example-robot-data")
    return str(distribution.locate_file(f"cmeel.prefix/share/example-robot-data/robots/{relative}"))


def test_the_generic_closure_layer_on_a_robot_with_a_loop():
    """example-robot-data's UR5 with its wrist pinned to a point in space: assembly from a
    disturbed configuration closes the loop, and the projected velocity keeps it closed."""
    from pneuvib.model import assemble, closure_jacobian, closure_violation, project_velocity

    model = pin.buildModelFromUrdf(example_robot_urdf("ur_description/urdf/ur5_robot.urdf"))
    q = pin.neutral(model) + np.array([0.2, -0.9, 1.1, -0.5, 0.6, 0.3])
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    joint = model.getJointId("wrist_3_joint")
    point = pin.SE3(np.eye(3), np.array([0.0, 0.05, 0.1]))
    closure = pin.RigidConstraintModel(
        pin.ContactType.CONTACT_3D, model, joint, point, 0, data.oMi[joint] * point, pin.ReferenceFrame.LOCAL
    )
    chain = ClosedChainModel(model, (), (closure,), urdf_text="")
    rng = np.random.default_rng(4)
    disturbed = q + rng.normal(size=6) * 0.05
    assert np.max(np.abs(closure_violation(chain, data, disturbed))) > 1e-3
    closed = assemble(chain, disturbed, data=data)
    assert np.max(np.abs(closure_violation(chain, data, closed))) < 1e-12
    v = project_velocity(chain, data, closed, rng.normal(size=6))
    assert np.max(np.abs(closure_jacobian(chain, data, closed) @ v)) < 1e-10
    h = 1e-7  # and J is the derivative of the violation
    moved = closure_violation(chain, data, pin.integrate(model, closed, h * v)) - closure_violation(
        chain, data, pin.integrate(model, closed, -h * v)
    )
    assert np.max(np.abs(moved / (2 * h))) < 1e-6


def four_bar_state():
    chain = ClosedChainModel.from_urdf(FOUR_BAR)
    return chain, np.array([0.6, -0.6, 0.6]), np.array([0.4, -0.4, 0.4]), np.array([0.3, -0.1, 0.2])


def upstream_derivatives(chain, q, v, tau):
    """pin 4.1's computeConstraintDynamicsDerivatives (it runs with one closure)."""
    model = chain.model
    data = model.createData()
    models = pin.StdVec_RigidConstraintModel()
    datas = pin.StdVec_RigidConstraintData()
    for cm in chain.constraint_models:
        models.append(cm)
        datas.append(cm.createData())
    pin.initConstraintDynamics(model, data, models, datas)
    settings = pin.ProximalSettings(1e-12, 1e-12, 20)
    pin.constraintDynamics(model, data, q, v, tau, models, datas, settings)
    pin.computeConstraintDynamicsDerivatives(model, data, models, datas, settings)
    return data


def along_the_motion(chain, q, v, tau, h=1e-6):
    """d a / d s along (δq, δv) = (v, a) (which keeps J v = 0), by central differences of
    pinocchio.constraintDynamics itself."""
    dynamics = ClosedChainDynamics(chain)
    a = dynamics.acceleration(q, v, tau)
    forward = dynamics.acceleration(pin.integrate(chain.model, q, h * v), v + h * a, tau)
    backward = dynamics.acceleration(pin.integrate(chain.model, q, -h * v), v - h * a, tau)
    return a, (forward - backward) / (2 * h)


@pytest.mark.xfail(
    reason="pin 4.1's computeConstraintDynamicsDerivatives runs with one closure but its derivative "
    "along the motion disagrees with finite differences of constraintDynamics; this canary fails "
    "(XPASS, strict) when upstream is right",
    strict=True,
)
def test_upstream_derivatives_with_one_closure():
    chain, q, v, tau = four_bar_state()
    data = upstream_derivatives(chain, q, v, tau)
    a, numeric = along_the_motion(chain, q, v, tau)
    assert data.ddq == pytest.approx(a, abs=1e-9)
    assert data.ddq_dq @ v + data.ddq_dv @ a == pytest.approx(numeric, rel=1e-6, abs=1e-6)


@pytest.mark.xfail(
    reason="pin 4.1: computeConstraintDynamicsDerivatives fails with more than one closure; this "
    "canary fails (XPASS, strict) when upstream works",
    strict=True,
)
def test_upstream_derivatives_with_six_closures(reference_machine):
    machine_model = MachineModel(reference_machine)
    chain, model = machine_model.chain, machine_model.model
    q = machine_model.configuration_at_pose(1e-3, 0.2512, 0.004)
    v, _ = joint_motion(machine_model, q, np.array([0.05, -0.04, 0.2]), np.zeros(3))
    tau = np.linspace(-50, 50, model.nv)
    data = upstream_derivatives(chain, q, v, tau)
    a, numeric = along_the_motion(chain, q, v, tau)
    assert data.ddq_dq @ v + data.ddq_dv @ a == pytest.approx(numeric, rel=1e-6, abs=1e-6)
