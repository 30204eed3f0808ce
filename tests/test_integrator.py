"""The commutator-free RK4 on Pinocchio's manifold: fourth order, and right against a hand-written model."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from pneuvib.simulation import CommutatorFreeRK4

MASS, INERTIA, OFFSET = 2.0, 0.2, 0.1  # [kg], [kg m²] about the CoM, CoM offset along body x [m]


def planar_body():
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelPlanar(), pin.SE3.Identity(), "planar")
    model.appendBodyToJoint(joint, pin.Inertia(MASS, np.array([OFFSET, 0, 0]), np.diag([0.1, 0.1, INERTIA])), pin.SE3.Identity())
    model.gravity = pin.Motion.Zero()
    return model


def world_force(t, x, y):
    return np.array([-40.0 * x + math.sin(3.0 * t), -30.0 * y])  # applied at the joint origin, world axes


def pinocchio_acceleration(model, data):
    def acceleration(t, q, v):
        x, y, c, s = q
        fx, fy = world_force(t, x, y)
        # world force at the origin, as a body-frame wrench, plus a torque -5 theta
        body = np.array([c * fx + s * fy, -s * fx + c * fy, -5.0 * math.atan2(s, c)])
        return pin.aba(model, data, q, v, body)

    return acceleration


def hand_model(t, state):
    """Newton-Euler of the body written out in world coordinates (origin x, y, angle theta)."""
    x, y, theta, vx, vy, w = state
    c, s = math.cos(theta), math.sin(theta)
    fx, fy = world_force(t, x, y)
    # CoM at origin + R(theta) (OFFSET, 0): its acceleration is a_o + alpha x r - w^2 r
    rx, ry = OFFSET * c, OFFSET * s
    # unknowns: ax, ay, alpha ; m (a_o + alpha k x r - w^2 r) = F ; (I + m r^2) alpha + m r x a_o = tau
    matrix = np.array([[MASS, 0, -MASS * ry], [0, MASS, MASS * rx], [-MASS * ry, MASS * rx, INERTIA + MASS * OFFSET**2]])
    rhs = np.array([fx + MASS * w**2 * rx, fy + MASS * w**2 * ry, -5.0 * theta])
    ax, ay, alpha = np.linalg.solve(matrix, rhs)
    return [vx, vy, w, ax, ay, alpha]


def integrate(steps, duration=1.0):
    model = planar_body()
    integrator = CommutatorFreeRK4(model, pinocchio_acceleration(model, model.createData()))
    q, v = pin.neutral(model), np.array([0.3, -0.2, 4.0])  # body-frame velocity
    h = duration / steps
    for i in range(steps):
        q, v = integrator.step(i * h, q, v, h)
    return q


def test_matches_hand_written_rigid_body():
    q = integrate(400)
    # body-frame initial velocity (0.3, -0.2) at theta = 0 is the world velocity
    reference = solve_ivp(hand_model, (0, 1), [0, 0, 0, 0.3, -0.2, 4.0], method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    assert q[:2] == pytest.approx(reference[:2], abs=1e-9)
    assert math.atan2(q[3], q[2]) == pytest.approx(math.remainder(reference[2], 2 * math.pi), abs=1e-9)


def test_fourth_order_on_the_manifold():
    reference = integrate(3200)
    errors = [np.max(np.abs(integrate(n) - reference)) for n in (50, 100, 200)]
    orders = [math.log2(errors[i] / errors[i + 1]) for i in range(2)]
    assert min(orders) > 3.7, orders
