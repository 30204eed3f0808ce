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
pivot height or new bores as numbers. A machine that holds some of the six (``held``) has a chart
of the others: its platform rides on one joint a free coordinate (the URDF's), whose q is that
coordinate from the reference pose and whose v its rate.
"""

from __future__ import annotations

import math

import casadi
import numpy as np

from pneuvib.machine.spatial_layout import SERIES_ANGLE
from pneuvib.machine.spatial_machine import COORDINATES
from pneuvib.model.spatial_machine_model import SpatialMachineModel
from pneuvib.urdf.machine_urdf import spatial_joint_names

POSE_KEYS = ("x", "y", "z", "tilt_x", "tilt_y", "tilt_z")  # a working pose's key for each of the six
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

    The chart's coordinates are the six (x, y, z, r_x, r_y, r_z) less those the machine holds
    (``held``: guides keep them at their reference values), in that order; every attribute below
    names them.

    Args:
        machine_model: The machine's Pinocchio model, whose joint indices the chart fills.

    Attributes:
        coordinates, coordinate_names: The free coordinates' names, from x, y, z [m] and rx, ry, rz [rad].
        cm_axes: Where the CM's world x, y and z are among them (None: held).
        tilt_axis: (index, sign) of the tilt about −y among them (positive lifts the +x end; index None: held).
        turn_axes: Where the rotation vector's x, y and z are among them (None: held).
        pose_keys: A working pose's keys, one per coordinate (the rotation vector's as tilt_x, tilt_y, tilt_z).
        level_keys: The ones a working pose must give: the free tilts about world x and y.
        wrench_axes: The base wrench's components the motion excites (force x, y, z, moment x, y, z):
            every one, or those in the x–z plane where the platform moves in it alone.
        free: Each coordinate's place among the six, shape (n,).
        reference_pose: The pose at which every stroke is zero, shape (n,).
    """

    _SHARED: dict = {}  # (topology, free) → the chart's Function of (pose, rate, geometry)

    def __init__(self, machine_model: SpatialMachineModel):
        model = machine_model.model
        self.nq, self.nv = model.nq, model.nv
        self.layout = machine_model.layout
        self.geometry = self.geometry_of(self.layout)
        self.free = free = np.array(machine_model.machine.free_coordinates)
        self.coordinates = self.coordinate_names = tuple(COORDINATES[i] for i in free)
        self.cm_axes = tuple(int(np.flatnonzero(free == i)[0]) if i in free else None for i in range(3))
        self.tilt_axis = (int(np.flatnonzero(free == 4)[0]) if 4 in free else None, -1.0)
        self.turn_axes = tuple(int(np.flatnonzero(free == i)[0]) if i in free else None for i in range(3, 6))
        self.pose_keys = tuple(POSE_KEYS[i] for i in free)
        self.level_keys = tuple(key for key in ("tilt_x", "tilt_y") if key in self.pose_keys)
        in_plane = set(free.tolist()) <= {0, 2, 4}  # the motion in the x-z plane loads the base in it alone, as a planar machine's
        self.wrench_axes = (0, 2, 4) if in_plane else (0, 1, 2, 3, 4, 5)
        self.reference_pose = self.layout.reference_pose[free]
        platform = tuple((joint.idx_q, joint.idx_v) for joint in machine_model.platform_joints)
        joints = tuple(
            tuple((j.idx_q, j.idx_v) for j in (model.joints[model.getJointId(name)] for name in spatial_joint_names(leg.name)))
            for leg in self.layout.legs
        )
        self.topology = topology = (self.nq, self.nv, platform, joints, tuple(free))
        if topology not in self._SHARED:
            self._SHARED[topology] = self._build(platform, joints, tuple(int(i) for i in free))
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

    def reference_poses(self, values: np.ndarray) -> np.ndarray:
        """The reference pose (origin, no rotation) of each row of values that begin with
        :meth:`geometry_of`'s, in this chart's coordinates, shape (k, n)."""
        values = np.atleast_2d(values)
        return np.column_stack([values[:, :3], np.zeros((len(values), 3))])[:, self.free]

    def _build(self, platform: tuple, joints: tuple, free: tuple) -> casadi.Function:
        n = len(free)
        pose, rate = casadi.SX.sym("pose", n), casadi.SX.sym("rate", n)
        geometry = casadi.SX.sym("geometry", 3 + 16 * len(joints))
        world = [geometry[i] if i < 3 else casadi.SX(0.0) for i in range(6)]  # the held ones at the reference pose
        for k, i in enumerate(free):
            world[i] = pose[k]
        position, rotation_vector = casadi.vertcat(*world[:3]), casadi.vertcat(*world[3:])
        rotation = rotation_matrix(rotation_vector)
        q = [casadi.SX(0.0)] * self.nq
        tangent = casadi.SX.zeros(self.nv, n)
        if len(free) < 6:  # a joint a free coordinate: its q the coordinate from the reference pose, its v the rate
            for k, ((joint_q, joint_v), i) in enumerate(zip(platform, free)):
                q[joint_q] = pose[k] - geometry[i] if i < 3 else pose[k]
                tangent[joint_v, k] = 1.0
        else:
            ((iq, iv),) = platform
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

    def beyond_range(self, poses: np.ndarray) -> str:
        """What in the poses (m, n) leaves the chart's exact range (the rotation vector's series), or ""."""
        largest = float(np.max(np.linalg.norm(self.layout.world_poses(poses)[:, 3:6], axis=1)))
        return f"a rotation of {largest:.3g} rad, beyond {ROTATION_RANGE:g} rad" if largest > ROTATION_RANGE else ""

    def expressions(self, pose, rate, geometry=None) -> tuple:
        """(q, Q, v, b) at a pose and rate (n,) given as CasADi symbols, as SX expressions of them
        and of ``geometry`` (a symbol shaped as :meth:`geometry_of`; None fills in this chart's)."""
        return tuple(self._function(pose, rate, self.geometry if geometry is None else geometry))

    def states(self, poses: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) at each row of ``poses`` and ``rates`` (m, n): shapes (m, nq), (m, nv)."""
        q, _, v, _ = self.samples(poses, rates)
        return q, v

    def samples(self, poses: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q, Q, v, b) at each row of ``poses`` and ``rates`` (m, n): shapes (m, nq), (m, nv, n), (m, nv), (m, nv)."""
        m = len(poses)
        if m not in self._mapped:
            self._mapped[m] = self._function.map(m)
        q, tangent, v, bias = (
            np.asarray(value)
            for value in self._mapped[m](np.asarray(poses, dtype=float).T, np.asarray(rates, dtype=float).T, self.geometry)
        )
        return q.T, tangent.reshape(self.nv, m, len(self.free)).transpose(1, 0, 2), v.T, bias.T  # Q: nv × nm, the samples side by side

    def motion(self, poses: np.ndarray, rates: np.ndarray, accelerations: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The joints' (q, v, a = Q ÿ + b) at each row of the poses, rates and accelerations (m, n)."""
        q, tangent, v, bias = self.samples(poses, rates)
        return q, v, np.einsum("kvc,kc->kv", tangent, accelerations) + bias

    def generalised_forces(self, poses: np.ndarray, wrenches: np.ndarray) -> np.ndarray:
        """The generalised forces on the chart's coordinates of wrenches on the platform (force F [N],
        moment M about its origin, the CM [N m], world axes; (k, 6)) at poses (k, n), by virtual
        power: the free ones of (F, Jᵀ M) on (x, y, z, r), with ω = J(r) ṙ the world angular velocity
        of R = exp([r]×), J the left Jacobian I + (1 − cos θ)/θ² [r]× + (θ − sin θ)/θ³ [r]×² (its
        series below ``SERIES_ANGLE``); shape (k, n)."""
        poses, wrenches = self.layout.world_poses(poses), np.atleast_2d(np.asarray(wrenches))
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
        forces = np.concatenate([wrenches[:, :3], moment - first[:, None] * turned + second[:, None] * np.cross(r, turned)], axis=1)
        return forces[:, self.free]

    def tangent(self, pose: np.ndarray) -> np.ndarray:
        """Q = ∂q/∂y at one pose (n,), shape (nv, n)."""
        return np.asarray(self._function(pose, np.zeros(len(self.free)), self.geometry)[1])
