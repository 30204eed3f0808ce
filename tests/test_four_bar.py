"""The closed-chain loader is generic: a parallelogram four-bar built here, against its 1-DOF pendulum."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from pneuvib.dynamics import ClosedChainDynamics
from pneuvib.exceptions import InputError
from pneuvib.model import ClosedChainModel, assemble, closure_violation
from pneuvib.simulation import CommutatorFreeRK4

CRANK = 0.3  # [m] crank length
SPAN = 0.5  # [m] ground and coupler length
MASS_CRANK, MASS_COUPLER = 0.8, 1.5  # [kg]
GRAVITY = 9.81


def rod_link(name, mass, length, axis):
    """A uniform thin rod from the link origin along ``axis`` ('x' or '-z')."""
    com = f"{length / 2} 0 0" if axis == "x" else f"0 0 {-length / 2}"
    i = mass * length**2 / 12
    ixx, izz = (1e-6, i) if axis == "x" else (i, 1e-6)
    return (
        f'<link name="{name}"><inertial><origin xyz="{com}"/><mass value="{mass}"/>'
        f'<inertia ixx="{ixx}" iyy="{i}" izz="{izz}" ixy="0" ixz="0" iyz="0"/></inertial></link>'
    )


def revolute(name, parent, child, xyz):
    return (
        f'<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/><axis xyz="0 1 0"/><limit lower="-6" upper="6" effort="0" velocity="10"/></joint>'
    )


FOUR_BAR = f"""<?xml version="1.0"?>
<robot name="four_bar" xmlns:drake="http://drake.mit.edu">
  <link name="ground"/>
  {rod_link("crank1", MASS_CRANK, CRANK, "-z")}
  {rod_link("coupler", MASS_COUPLER, SPAN, "x")}
  {rod_link("crank2", MASS_CRANK, CRANK, "-z")}
  {revolute("ground_crank1", "ground", "crank1", "0 0 0")}
  {revolute("crank1_coupler", "crank1", "coupler", f"0 0 {-CRANK}")}
  {revolute("ground_crank2", "ground", "crank2", f"{SPAN} 0 0")}
  <drake:ball_constraint>
    <drake:ball_constraint_body_A name="coupler"/>
    <drake:ball_constraint_body_B name="crank2"/>
    <drake:ball_constraint_p_AP value="{SPAN} 0 0"/>
    <drake:ball_constraint_p_BQ value="0 0 {-CRANK}"/>
  </drake:ball_constraint>
</robot>
"""


def pendulum_angle(theta0, times):
    """Hand-derived reduced model: the coupler translates, so one pendulum equation."""
    crank_inertia = MASS_CRANK * CRANK**2 / 3  # rod about its end
    inertia = 2 * crank_inertia + MASS_COUPLER * CRANK**2
    torque = (2 * MASS_CRANK * CRANK / 2 + MASS_COUPLER * CRANK) * GRAVITY

    def rhs(_, y):
        return [y[1], -torque / inertia * math.sin(y[0])]

    solution = solve_ivp(rhs, (0, times[-1]), [theta0, 0.0], t_eval=times, method="DOP853", rtol=1e-12, atol=1e-12)
    return solution.y[0]


def test_loader_finds_the_closure():
    chain = ClosedChainModel.from_urdf(FOUR_BAR)
    assert chain.model.nv == 3 and len(chain.constraint_models) == 1
    assert chain.constraint_dimension == 3


def test_four_bar_swings_like_its_reduced_pendulum():
    chain = ClosedChainModel.from_urdf(FOUR_BAR)
    model = chain.model
    theta0 = 0.6
    guess = np.array([theta0, -theta0 + 0.05, theta0 - 0.04])  # not assembled
    # move only the coupler and crank2: the crank1 angle is the input
    q = assemble(chain, guess, free_dofs=[1, 2])
    assert q == pytest.approx([theta0, -theta0, theta0], abs=1e-10)  # a parallelogram
    dynamics = ClosedChainDynamics(chain, baumgarte_kp=100.0, baumgarte_kd=20.0)
    integrator = CommutatorFreeRK4(model, lambda t, q, v: dynamics.acceleration(q, v, np.zeros(model.nv)))
    dt, steps = 1e-3, 2000
    v = np.zeros(model.nv)
    data = model.createData()
    angles, violations, energies = [q[0]], [], []
    for i in range(steps):
        q, v = integrator.step(i * dt, q, v, dt)
        angles.append(q[0])
        violations.append(np.max(np.abs(closure_violation(chain, data, q))))
        energies.append(pin.computeKineticEnergy(model, data, q, v) + pin.computePotentialEnergy(model, data, q))
    expected = pendulum_angle(theta0, dt * np.arange(steps + 1))
    assert np.max(np.abs(np.array(angles) - expected)) < 1e-7
    assert max(violations) < 1e-8
    # the coupler keeps its orientation: absolute angle q0 + q1 = 0
    assert abs(q[0] + q[1]) < 1e-7
    assert np.ptp(energies) < 1e-8 * MASS_COUPLER * GRAVITY * CRANK


def test_closure_on_a_missing_link_is_reported():
    broken = FOUR_BAR.replace('drake:ball_constraint_body_B name="crank2"', 'drake:ball_constraint_body_B name="crank9"')
    with pytest.raises(InputError) as caught:
        ClosedChainModel.from_urdf(broken)
    assert "crank9" in str(caught.value) and "crank2" in str(caught.value)


def test_malformed_closure_is_reported():
    broken = FOUR_BAR.replace(f'p_AP value="{SPAN} 0 0"', 'p_AP value="0.5 0"')
    with pytest.raises(InputError, match="three numbers"):
        ClosedChainModel.from_urdf(broken)
