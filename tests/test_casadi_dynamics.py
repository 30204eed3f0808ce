"""Exact derivatives of the closed-chain dynamics against central finite differences."""

from __future__ import annotations

import importlib.metadata

import casadi
import numpy as np
import pinocchio as pin
import pytest

from pneuvib.differentiable.casadi_dynamics import closed_chain_dynamics_function, machine_dynamics_function
from pneuvib.differentiable.constrained_dynamics_derivatives import ConstrainedDynamicsDerivatives
from pneuvib.differentiable.reduced_machine_dynamics import ReducedMachineDynamics, nominal_parameters
from pneuvib.dynamics import ClosedChainDynamics, MachineDynamics
from pneuvib.kinematics import joint_motion
from pneuvib.model import ClosedChainModel, MachineModel
from test_four_bar import FOUR_BAR


def relative_error(analytic, numeric):
    return np.max(np.abs(analytic - numeric)) / np.max(np.abs(numeric))


def central_difference(function, x, step):
    columns = []
    for i in range(len(x)):
        dx = np.zeros(len(x))
        dx[i] = step
        columns.append((function(dx) - function(-dx)) / (2 * step))
    return np.array(columns).T


def check_derivatives(chain, q, v, tau):
    """The casadi Function's Jacobians (via CasADi AD) against central differences along the manifold."""
    function = closed_chain_dynamics_function(chain)
    model = chain.model
    qs, vs, ts = casadi.MX.sym("q", model.nq), casadi.MX.sym("v", model.nv), casadi.MX.sym("tau", model.nv)
    a = function(qs, vs, ts)
    jacobians = casadi.Function("jacobians", [qs, vs, ts], [casadi.jacobian(a, qs), casadi.jacobian(a, vs), casadi.jacobian(a, ts)])
    d_q, d_v, d_tau = (np.array(j) for j in jacobians(q, v, tau))
    # along the manifold: q ⊕ δ, so ∂a/∂δ = ∂a/∂q · ∂q/∂δ
    from pneuvib.differentiable.casadi_dynamics import coordinate_jacobian

    d_delta = d_q @ coordinate_jacobian(model, q)
    value = lambda q_, v_, t_: np.array(function(q_, v_, t_)).ravel()  # noqa: E731
    step = 1e-6
    numeric_q = central_difference(lambda d: value(pin.integrate(model, q, d), v, tau), np.zeros(model.nv), step)
    numeric_v = central_difference(lambda d: value(q, v + d, tau), v, step)
    numeric_tau = central_difference(lambda d: value(q, v, tau + d), tau, step)
    assert relative_error(d_delta, numeric_q) < 1e-6
    assert relative_error(d_v, numeric_v) < 1e-6
    assert relative_error(d_tau, numeric_tau) < 1e-6
    return function


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_reference_machine_derivatives(reference_machine, seed):
    rng = np.random.default_rng(seed)
    machine_model = MachineModel(reference_machine)
    pose = np.array([0.0, reference_machine.geometry.pivot_height, 0.0]) + rng.uniform(-1, 1, 3) * [3e-3, 3e-3, 0.01]
    q = machine_model.configuration_at_pose(*pose)
    v, _ = joint_motion(machine_model, q, rng.normal(size=3) * [0.1, 0.1, 0.5], np.zeros(3))
    tau = rng.normal(size=machine_model.model.nv) * 100
    function = check_derivatives(machine_model.chain, q, v, tau)
    # and the value is Pinocchio's constrained dynamics
    expected = ClosedChainDynamics(machine_model.chain).acceleration(q, v, tau)
    assert np.array(function(q, v, tau)).ravel() == pytest.approx(expected, abs=1e-9 * np.max(np.abs(expected)))


def example_robot_urdf(relative: str) -> str:
    """A URDF shipped by the example-robot-data wheel (data only: no Python loader on PyPI)."""
    distribution = importlib.metadata.distribution("example-robot-data")
    return str(distribution.locate_file(f"cmeel.prefix/share/example-robot-data/robots/{relative}"))


def robot_with_a_loop():
    """example-robot-data's UR5 with its wrist pinned to a point in space: a closed chain."""
    model = pin.buildModelFromUrdf(example_robot_urdf("ur_description/urdf/ur5_robot.urdf"))
    q = pin.neutral(model) + np.array([0.2, -0.9, 1.1, -0.5, 0.6, 0.3])
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    joint = model.getJointId("wrist_3_joint")
    point = pin.SE3(np.eye(3), np.array([0.0, 0.05, 0.1]))
    anchor = data.oMi[joint] * point
    closure = pin.RigidConstraintModel(pin.ContactType.CONTACT_3D, model, joint, point, 0, anchor, pin.ReferenceFrame.LOCAL)
    return ClosedChainModel(model, pin.GeometryModel(), pin.GeometryModel(), (), (closure,)), q


@pytest.mark.parametrize("seed", [0, 1])
def test_example_robot_with_loop_closure_derivatives(seed):
    chain, q = robot_with_a_loop()
    rng = np.random.default_rng(seed)
    v = rng.normal(size=chain.model.nv)
    tau = rng.normal(size=chain.model.nv) * 5
    check_derivatives(chain, q, v, tau)


def test_machine_dynamics_function(reference_machine):
    function = machine_dynamics_function(reference_machine)
    p = nominal_parameters(reference_machine)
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


@pytest.mark.parametrize("seed", [0, 1])
def test_reduced_dynamics_agree_with_the_full_chain(reference_machine, seed):
    """The projected reduced dynamics (closure forces eliminated) against Pinocchio's
    proximal constraintDynamics on the full chain, with the time simulation's leg forces."""
    rng = np.random.default_rng(seed)
    reduced = ReducedMachineDynamics(reference_machine)
    machine_model = reduced.machine_model
    pose = np.array([0.0, reference_machine.geometry.pivot_height, 0.0]) + rng.uniform(-1, 1, 3) * [3e-3, 3e-3, 0.01]
    rate, t = rng.normal(size=3) * [0.1, 0.1, 0.5], rng.uniform(0.0, 0.06)
    ours = reduced.evaluate(pose, rate, t, nominal_parameters(reference_machine))
    q = machine_model.configuration_at_pose(*pose)
    v, _ = joint_motion(machine_model, q, rate, np.zeros(3))
    a = MachineDynamics(machine_model).acceleration(t, q, v)
    model, data = machine_model.model, machine_model.model.createData()
    pin.forwardKinematics(model, data, q, v, a)
    pin.updateFramePlacements(model, data)
    linear = pin.getFrameClassicalAcceleration(model, data, machine_model.platform_frame, pin.LOCAL_WORLD_ALIGNED).linear
    expected = np.array([linear[0], linear[2], a[machine_model.platform_v.start + 2]])
    assert ours.acceleration == pytest.approx(expected, abs=1e-8 * np.max(np.abs(expected)))
    assert ours.configuration == pytest.approx(q, abs=1e-12)


def test_reference_pose_rest_is_affine_in_force_and_stiffness(reference_machine):
    """The shortcut behind the static equilibria's first Newton step, against direct evaluations."""
    machine = reference_machine.with_overrides({"legs.leg1.charge_pressure": 5e5})  # one leg fixed by its charge
    reduced = ReducedMachineDynamics(machine)
    designs = nominal_parameters(machine) * (1.0 + np.random.default_rng(3).uniform(-0.5, 0.5, (4, 5)))
    acceleration, jacobian = reduced.at_reference_pose(designs)
    for p, a, j in zip(designs, acceleration, jacobian):
        direct = reduced.evaluate(reduced.reference_pose, np.zeros(3), 0.0, p, sinusoid=False)
        assert relative_error(a, direct.acceleration) < 1e-10 and relative_error(j, direct.d_pose) < 1e-10  # roundoff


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


def test_derivative_along_the_motion_matches_pinocchios_forward_dynamics():
    """Pinocchio writes the closure in the first body's frame, pneuvib in world axes:
    the accelerations agree wherever J v = 0, and so do their derivatives along the
    motion (δq = v, δv = a), which keeps J v = 0. Checked against central differences
    of pinocchio.constraintDynamics itself."""
    chain, q, v, tau = four_bar_state()
    dynamics = ClosedChainDynamics(chain)
    a = dynamics.acceleration(q, v, tau)
    ours = ConstrainedDynamicsDerivatives(chain).evaluate(q, v, tau)
    assert ours.acceleration == pytest.approx(a, abs=1e-9)
    h = 1e-6
    forward = dynamics.acceleration(pin.integrate(chain.model, q, h * v), v + h * a, tau)
    backward = dynamics.acceleration(pin.integrate(chain.model, q, -h * v), v - h * a, tau)
    numeric = (forward - backward) / (2 * h)
    assert ours.d_q @ v + ours.d_v @ a == pytest.approx(numeric, rel=1e-6, abs=1e-6)


@pytest.mark.xfail(reason="pin 4.1's computeConstraintDynamicsDerivatives runs with one closure but its "
                   "derivative along the motion disagrees with finite differences of constraintDynamics; "
                   "an XPASS means upstream is right now", strict=False)
def test_upstream_derivatives_with_one_closure():
    chain, q, v, tau = four_bar_state()
    data = upstream_derivatives(chain, q, v, tau)
    ours = ConstrainedDynamicsDerivatives(chain).evaluate(q, v, tau)
    assert data.ddq_dtau == pytest.approx(ours.d_tau, abs=1e-6)
    assert data.ddq_dq @ v + data.ddq_dv @ data.ddq == pytest.approx(ours.d_q @ v + ours.d_v @ ours.acceleration, abs=1e-6)


@pytest.mark.xfail(reason="pin 4.1: computeConstraintDynamicsDerivatives fails with more than one closure; "
                   "an XPASS here means upstream works and pneuvib's own derivatives can go", strict=False)
def test_upstream_derivatives_with_six_closures(reference_machine):
    machine_model = MachineModel(reference_machine)
    chain, model = machine_model.chain, machine_model.model
    q = machine_model.configuration_at_pose(1e-3, 0.2512, 0.004)
    v, _ = joint_motion(machine_model, q, np.array([0.05, -0.04, 0.2]), np.zeros(3))
    tau = np.linspace(-50, 50, model.nv)
    data = upstream_derivatives(chain, q, v, tau)
    ours = ConstrainedDynamicsDerivatives(chain).evaluate(q, v, tau)
    along_ours = ours.d_q @ v + ours.d_v @ ours.acceleration
    assert along_ours == pytest.approx(data.ddq_dq @ v + data.ddq_dv @ data.ddq, rel=1e-6, abs=1e-6)
