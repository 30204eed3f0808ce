"""A spatial machine's closed chain as a closed-form function of the platform's six coordinates.

y = (x, y, z [m], r_x, r_y, r_z [rad]): the platform CM's world position (z up) and the rotation
vector of its attitude (world axes; the platform's axes are the world's at the reference pose).
For a leg from base pivot B to platform pivot r + R(y) P, its vector in its leg frame (the
universal joint's axes and the leg's direction at the reference pose, ``orientation``) gives the
universal angles θ_x = atan2(−u_y, u_z), θ_y = asin(u_x) and the stroke |d| − L0, so q(y)
satisfies every closure exactly; the free flyer carries r − r_ref and the attitude's quaternion.
As the planar chart (:mod:`pneuvib.model.pose_chart`), one CasADi SX Function gives q, the tangent
map Q = ∂q/∂y in Pinocchio's tangent space (the free flyer's local velocity: Rᵀ ṙ and the body
angular velocity, vee(Rᵀ ∂R/∂y_k) per coordinate), v = Q ẏ and b = Q̇ ẏ, differentiated
symbolically. R(y) and the quaternion are power series in |r|² (Rodrigues' coefficients), smooth
through r = 0 and exact to round-off for |r| ≤ ``ROTATION_RANGE``. As the planar chart's, the
Function takes the legs' geometry (:meth:`SpatialPoseChart.geometry_of`) as an input, so machines
of one topology share it (one per topology) and the parametric dynamics take new pivots, a new
pivot height or new bores as numbers.
"""

from __future__ import annotations

import math

import casadi
import numpy as np

from pneuvib.machine.spatial_layout import SERIES_ANGLE
from pneuvib.model.spatial_machine_model import SpatialMachineModel
from pneuvib.urdf.machine_urdf import spatial_joint_names

TERMS = 12  # terms of the series in |r|²: the last one's weight at |r| = 1 rad is 1/25! ≈ 6e-26
ROTATION_RANGE = 1.0  # [rad] the series' range of exactness (a vibrating platform turns by milliradians)


def _series(squared, coefficients):
    total = casadi.SX(0.0)
    for coefficient in reversed(coefficients):
        total = total * squared + coefficient
    return total


def rotation_matrix(rotation_vector):
    """R = I + a [r]× + b [r]×², a = sin θ/θ, b = (1 − cos θ)/θ², θ = |r|, as SX series in θ²."""
    squared = casadi.dot(rotation_vector, rotation_vector)
    a = _series(squared, [(-1) ** k / math.factorial(2 * k + 1) for k in range(TERMS)])
    b = _series(squared, [(-1) ** k / math.factorial(2 * k + 2) for k in range(TERMS)])
    skew = casadi.skew(rotation_vector)
    return casadi.SX.eye(3) + a * skew + b * (skew @ skew)


def quaternion(rotation_vector):
    """(x, y, z, w) of the rotation: (sin(θ/2)/θ r, cos(θ/2)), as SX series in θ²."""
    squared = casadi.dot(rotation_vector, rotation_vector)
    half_sine = _series(squared, [(-1) ** k / (math.factorial(2 * k + 1) * 2 ** (2 * k + 1)) for k in range(TERMS)])
    cosine = _series(squared, [(-1) ** k / (math.factorial(2 * k) * 2 ** (2 * k)) for k in range(TERMS)])
    return casadi.vertcat(half_sine * rotation_vector, cosine)


class SpatialPoseChart:
    """q(y) and its derivatives for a spatial machine's closed chain (see the module's notes).

    Args:
        machine_model: The machine's Pinocchio model, whose joint indices the chart fills.
    """

    coordinates = ("x", "y", "z", "rx", "ry", "rz")  # the CM's world position [m] and the attitude's rotation vector [rad]
    coordinate_names = ("x", "y", "z", "rx", "ry", "rz")  # the CM [m] and the attitude's rotation vector [rad]
    cm_axes = (0, 1, 2)  # where the CM's world x, y and z are among them
    tilt_axis = (4, -1.0)  # (index, sign) of the tilt about −y among them (positive lifts the +x end)
    pose_keys = ("x", "y", "z", "tilt_x", "tilt_y", "tilt_z")  # a working pose's keys, one per coordinate (the rotation vector's)
    level_keys = ("tilt_x", "tilt_y")  # the ones a working pose must give: the tilts about world x and y
    wrench_axes = (0, 1, 2, 3, 4, 5)  # the base wrench's components the motion excites: every one

    _SHARED: dict = {}  # topology → the chart's Function of (pose, rate, geometry)

    def __init__(self, machine_model: SpatialMachineModel):
        model = machine_model.model
        self.nq, self.nv = model.nq, model.nv
        self.layout = machine_model.layout
        self.geometry = self.geometry_of(self.layout)
        self.reference_pose = np.r_[self.layout.platform_origin_in_world, np.zeros(3)]
        platform = model.joints[model.getJointId("platform_joint")]
        joints = tuple(
            tuple((j.idx_q, j.idx_v) for j in (model.joints[model.getJointId(name)] for name in spatial_joint_names(leg.name)))
            for leg in self.layout.legs
        )
        self.topology = topology = (self.nq, self.nv, platform.idx_q, platform.idx_v, joints)
        if topology not in self._SHARED:
            self._SHARED[topology] = self._build(platform.idx_q, platform.idx_v, joints)
        self._function = self._SHARED[topology]
        self._mapped: dict = {}

    @staticmethod
    def geometry_of(layout) -> np.ndarray:
        """The chart's geometry input for a :class:`~pneuvib.machine.spatial_layout.SpatialLayout`:
        the platform origin's world position at the reference pose [m], then per leg its base
        pivot in the world and its platform pivot in the platform [m], its leg frame's axes in the
        world (``orientation``, row-major) and its reference length [m]."""
        geometry = [layout.platform_origin_in_world]
        for leg in layout.legs:
            geometry += [leg.base_pivot_in_world, leg.platform_pivot_in_platform, np.ravel(leg.orientation), [leg.reference_length]]
        return np.concatenate(geometry).astype(float)

    @staticmethod
    def reference_poses(values: np.ndarray) -> np.ndarray:
        """The reference pose (origin, no rotation) of each row of values that begin with
        :meth:`geometry_of`'s, shape (k, 6)."""
        values = np.atleast_2d(values)
        return np.column_stack([values[:, :3], np.zeros((len(values), 3))])

    def _build(self, iq: int, iv: int, joints: tuple) -> casadi.Function:
        pose, rate = casadi.SX.sym("pose", 6), casadi.SX.sym("rate", 6)
        geometry = casadi.SX.sym("geometry", 3 + 16 * len(joints))
        position, rotation_vector = pose[:3], pose[3:]
        rotation = rotation_matrix(rotation_vector)
        q = [casadi.SX(0.0)] * self.nq
        tangent = casadi.SX.zeros(self.nv, 6)
        q[iq : iq + 7] = casadi.vertsplit(casadi.vertcat(position - geometry[:3], quaternion(rotation_vector)))
        tangent[iv : iv + 3, 0:3] = rotation.T  # the free flyer's linear velocity is the body's, in its own axes
        for k in range(3):
            turned = rotation.T @ casadi.jacobian(casadi.vec(rotation), rotation_vector[k]).reshape((3, 3))  # [ω_body]× per ṙ_k
            tangent[iv + 3 : iv + 6, 3 + k] = casadi.vertcat(turned[2, 1], turned[0, 2], turned[1, 0])
        for index, leg_joints in enumerate(joints):
            values = geometry[3 + 16 * index : 3 + 16 * (index + 1)]
            base, pivot, reference_length = values[0:3], values[3:6], values[15]
            orientation = casadi.reshape(values[6:15], 3, 3).T  # row-major
            local = orientation.T @ (position + rotation @ pivot - base)
            length = casadi.norm_2(local)
            unit = local / length
            angles = (casadi.atan2(-unit[1], unit[2]), casadi.asin(unit[0]), length - reference_length)
            for (joint_q, joint_v), value in zip(leg_joints, angles):
                q[joint_q] = value
                tangent[joint_v, :] = casadi.jacobian(value, pose)
        q = casadi.vertcat(*q)
        velocity = tangent @ rate
        bias = casadi.jtimes(velocity, pose, rate)  # (∂v/∂y) ẏ by forward differentiation: a tenth of the full Jacobian's size
        return casadi.Function(
            "spatial_pose_chart", [pose, rate, geometry], [q, tangent, velocity, bias], ["pose", "rate", "geometry"], ["q", "Q", "v", "b"]
        )

    @staticmethod
    def beyond_range(poses: np.ndarray) -> str:
        """What in the poses (m, 6) leaves the chart's exact range (the rotation vector's series), or ""."""
        largest = float(np.max(np.linalg.norm(np.atleast_2d(poses)[:, 3:6], axis=1)))
        return f"a rotation of {largest:.3g} rad, beyond {ROTATION_RANGE:g} rad" if largest > ROTATION_RANGE else ""

    def expressions(self, pose, rate, geometry=None) -> tuple:
        """(q, Q, v, b) at a pose and rate (6,) given as CasADi symbols, as SX expressions of them
        and of ``geometry`` (a symbol shaped as :meth:`geometry_of`; None fills in this chart's)."""
        return tuple(self._function(pose, rate, self.geometry if geometry is None else geometry))

    def states(self, poses: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) at each row of ``poses`` and ``rates`` (m, 6): shapes (m, nq), (m, nv)."""
        q, _, v, _ = self.samples(poses, rates)
        return q, v

    def samples(self, poses: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q, Q, v, b) at each row of ``poses`` and ``rates`` (m, 6): shapes (m, nq), (m, nv, 6), (m, nv), (m, nv)."""
        m = len(poses)
        if m not in self._mapped:
            self._mapped[m] = self._function.map(m)
        q, tangent, v, bias = (
            np.asarray(value)
            for value in self._mapped[m](np.asarray(poses, dtype=float).T, np.asarray(rates, dtype=float).T, self.geometry)
        )
        return q.T, tangent.reshape(self.nv, m, 6).transpose(1, 0, 2), v.T, bias.T  # Q: nv × 6m, the samples side by side

    def motion(self, poses: np.ndarray, rates: np.ndarray, accelerations: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The joints' (q, v, a = Q ÿ + b) at each row of the poses, rates and accelerations (m, 6)."""
        q, tangent, v, bias = self.samples(poses, rates)
        return q, v, np.einsum("kvc,kc->kv", tangent, accelerations) + bias

    @staticmethod
    def generalised_forces(poses: np.ndarray, wrenches: np.ndarray) -> np.ndarray:
        """The generalised forces on (x, y, z, r) of wrenches on the platform (force F [N], moment M
        about its origin, the CM [N m], world axes; (k, 6)) at poses (k, 6), by virtual power:
        (F, Jᵀ M), with ω = J(r) ṙ the world angular velocity of R = exp([r]×), J the left Jacobian
        I + (1 − cos θ)/θ² [r]× + (θ − sin θ)/θ³ [r]×² (its series below ``SERIES_ANGLE``); shape (k, 6)."""
        poses, wrenches = np.atleast_2d(np.asarray(poses, dtype=float)), np.atleast_2d(np.asarray(wrenches))
        r = poses[:, 3:6]
        squared = np.einsum("ki,ki->k", r, r)
        angle = np.sqrt(squared)
        small = angle < SERIES_ANGLE
        safe = np.where(small, 1.0, angle)
        first = np.where(small, 0.5 - squared / 24.0, (1.0 - np.cos(safe)) / safe**2)
        second = np.where(small, 1.0 / 6.0 - squared / 120.0, (safe - np.sin(safe)) / safe**3)
        moment = wrenches[:, 3:6]
        # Jᵀ M = M + a [r]×ᵀ M + b ([r]×²)ᵀ M = M − a r × M + b r × (r × M)
        turned = np.cross(r, moment)
        return np.concatenate([wrenches[:, :3], moment - first[:, None] * turned + second[:, None] * np.cross(r, turned)], axis=1)

    def tangent(self, pose: np.ndarray) -> np.ndarray:
        """Q = ∂q/∂y at one pose (6,), shape (nv, 6)."""
        return np.asarray(self._function(pose, np.zeros(6), self.geometry)[1])
