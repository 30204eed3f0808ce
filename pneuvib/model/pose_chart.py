"""The closed chain's configuration as a closed-form function of the platform pose.

Every leg joint follows from the platform pose y = (x, z, γ) (CM in the world
x–z plane, z up; tilt counter-clockwise) by the vector loop of
:meth:`~pneuvib.machine.layout.LegLayout.joint_positions`, so q(y) satisfies
every closure exactly and Q = ∂q/∂y (in Pinocchio's tangent space) spans the
closure Jacobian's null space. The chart gives, at each pose and rate ẏ:

* q, v = Q ẏ and the velocity-product acceleration b = Q̇ ẏ, so that
  a = Q ÿ + b;
* their derivatives ∂Q/∂y, ∂v/∂y, ∂b/∂y and ∂b/∂ẏ,

as one CasADi SX Function differentiated symbolically (exact), mapped over
any number of samples at once, with the legs' geometry an input (one Function
per topology). The planar joint's velocity is Pinocchio's
local one, (Rᵀ ṙ, γ̇).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import casadi
import numpy as np

from pneuvib.compiled_function import MappedBuffers
from pneuvib.machine.layout import MachineLayout, vector_loop
from pneuvib.model.machine_model import MachineModel


@dataclass(frozen=True)
class ChartSamples:
    """The chart at m samples (leading axis).

    Attributes:
        configuration: q, shape (m, nq).
        tangent: Q = ∂q/∂y, shape (m, nv, 3).
        tangent_derivative: ∂Q[:, i]/∂y_k as [..., i, k], shape (m, nv, 3, 3).
        velocity: v = Q ẏ, shape (m, nv).
        velocity_derivative: ∂v/∂y at fixed ẏ, shape (m, nv, 3).
        bias: b = Q̇ ẏ, shape (m, nv).
        bias_pose: ∂b/∂y, shape (m, nv, 3).
        bias_rate: ∂b/∂ẏ, shape (m, nv, 3).
    """

    configuration: np.ndarray
    tangent: np.ndarray
    tangent_derivative: np.ndarray
    velocity: np.ndarray
    velocity_derivative: np.ndarray
    bias: np.ndarray
    bias_pose: np.ndarray
    bias_rate: np.ndarray


class PoseChart:
    """q(y) and its derivatives for a machine's closed chain.

    The CasADi Function takes the legs' geometry (pivots, pitches, reference lengths and the
    pivot height) as an input, so machines of one topology (the same joints in the same places
    of q and v) share it: a chart for new pivots or a new pivot height costs no new Function
    (``_SHARED``, one per topology).

    Args:
        machine_model: The machine's Pinocchio model, whose joint indices the chart fills.
    """

    coordinates = ("x", "z", "tilt")  # the platform's: the CM's world x and z [m] and its tilt about y [rad]
    coordinate_names = ("x", "z", "tilt")  # the CM in the world x-z plane [m] and the tilt [rad]
    cm_axes = (0, None, 1)  # where the CM's world x, y and z are among them (None: held)
    tilt_axis = (2, 1.0)  # (index, sign) of the tilt about −y among them (positive lifts the +x end)
    turn_axes = (None, None, None)  # the attitude's rotation vector's x, y, z among them: none (its one turn is the tilt)
    pose_keys = ("x", "z", "tilt")  # a working pose's keys, one per coordinate (pneumatics --pose)
    level_keys = ("tilt",)  # the ones a working pose must give: the platform's tilt
    wrench_axes = (0, 2, 4)  # the base wrench's components the motion excites: the force along x and z, the moment about y

    _SHARED: dict = {}  # topology → (packed Function, its output blocks, the (q, v) Function, {(thread, samples): buffer, ("states", samples): the mapped (q, v) Function})

    def __init__(self, machine_model: MachineModel):
        model = machine_model.model
        self.nq, self.nv = model.nq, model.nv
        iq, iv = machine_model.platform_q.start, machine_model.platform_v.start
        joints = tuple((j.pivot_q, j.slide_q, j.pivot_v, j.slide_v) for j in machine_model.legs)
        self.geometry = self.geometry_of(machine_model.layout)
        self.reference_pose = np.array([0.0, machine_model.layout.platform_origin_in_world[2], 0.0])  # (0, H0, 0)
        self.topology = topology = (self.nq, self.nv, iq, iv, joints)
        if topology not in self._SHARED:
            self._SHARED[topology] = (*self._build(iq, iv, joints), {})
        self._packed, self._blocks, self._state, self._buffers = self._SHARED[topology]

    @staticmethod
    def geometry_of(layout: MachineLayout) -> np.ndarray:
        """The chart's geometry input for a layout: the platform origin's height [m], then per leg
        its base pivot's (x, z) in the world and its platform pivot's (x, z) in the platform [m],
        its pitch [rad] and its reference length [m]."""
        geometry = [layout.platform_origin_in_world[2]]
        for leg in layout.legs:
            geometry += [*leg.base_pivot_in_world[[0, 2]], *leg.platform_pivot_in_platform[[0, 2]], leg.pitch, leg.reference_length]
        return np.array(geometry, dtype=float)

    @staticmethod
    def reference_poses(values: np.ndarray) -> np.ndarray:
        """The reference pose (0, H0, 0) of each row of values that begin with :meth:`geometry_of`'s, shape (k, 3)."""
        values = np.atleast_2d(values)
        return np.column_stack([np.zeros(len(values)), values[:, 0], np.zeros(len(values))])

    def _build(self, iq: int, iv: int, joints: tuple):
        """The packed chart Function (pose, rate, geometry) and its output blocks."""
        pose, rate = casadi.SX.sym("pose", 3), casadi.SX.sym("rate", 3)
        geometry = casadi.SX.sym("geometry", 1 + 6 * len(joints))
        x, z, tilt = pose[0], pose[1], pose[2]
        c, s = casadi.cos(tilt), casadi.sin(tilt)
        q = [casadi.SX(0.0)] * self.nq
        tangent = casadi.SX.zeros(self.nv, 3)
        height = geometry[0]
        q[iq : iq + 4] = [x, z - height, c, s]
        tangent[iv : iv + 2, 0:2] = casadi.vertcat(casadi.horzcat(c, s), casadi.horzcat(-s, c))  # Rᵀ
        tangent[iv + 2, 2] = 1.0
        for index, (pivot_q, slide_q, pivot_v, slide_v) in enumerate(joints):
            base_x, base_z, pivot_x, pivot_z, pitch, reference_length = (geometry[1 + 6 * index + k] for k in range(6))
            dx, dz = vector_loop(base_x, base_z, pivot_x, pivot_z, x, z, c, s)
            angle = np.pi / 2.0 - pitch - casadi.atan2(dz, dx)
            stroke = casadi.sqrt(dx**2 + dz**2) - reference_length
            q[pivot_q], q[slide_q] = angle, stroke
            tangent[pivot_v, :] = casadi.jacobian(angle, pose)
            tangent[slide_v, :] = casadi.jacobian(stroke, pose)
        velocity = tangent @ rate
        velocity_derivative = casadi.jacobian(velocity, pose)
        bias = velocity_derivative @ rate
        outputs = {
            "q": casadi.vertcat(*q),
            "Q": tangent,
            "dQ_dpose": casadi.jacobian(casadi.vec(tangent.T), pose),  # rows (joint, column), joint-major
            "v": velocity,
            "dv_dpose": velocity_derivative,
            "b": bias,
            "db_dpose": casadi.jacobian(bias, pose),
            "db_drate": casadi.jacobian(bias, rate),
        }
        # one packed, common-subexpression-eliminated output for fast batched calls
        packed = casadi.densify(casadi.cse(casadi.vertcat(*(casadi.vec(o) for o in outputs.values()))))
        ends = np.cumsum([o.numel() for o in outputs.values()])
        blocks = [slice(start, end) for start, end in zip(np.r_[0, ends[:-1]], ends)]
        state = casadi.Function("pose_chart_state", [pose, rate, geometry], [casadi.densify(casadi.vertcat(outputs["q"], velocity))])
        return casadi.Function("pose_chart_packed", [pose, rate, geometry], [packed]), blocks, state

    def _buffer(self, m: int) -> MappedBuffers:
        """The packed chart mapped over m samples (pose, rate, geometry), shared by the
        charts of one topology in one thread: each call sets every input first."""
        key = (threading.get_ident(), m)  # a thread of its own keeps buffers of its own
        if key not in self._buffers:
            self._buffers[key] = MappedBuffers(self._packed, m)
        return self._buffers[key]

    @staticmethod
    def beyond_range(poses: np.ndarray) -> str:
        """What in the poses leaves the chart's exact range: nothing (it is exact everywhere)."""
        return ""

    def expressions(self, pose, rate, geometry=None) -> tuple:
        """(q, Q, v, b) at a pose and rate (3,) given as CasADi symbols, as SX expressions of them
        and of ``geometry`` (a symbol shaped as :meth:`geometry_of`; None fills in this chart's):
        for compiled dynamics built on the chart."""
        packed = self._packed(pose, rate, self.geometry if geometry is None else geometry)
        q, tangent, _, velocity, _, bias = (packed[block.start : block.stop] for block in self._blocks[:6])
        return q, casadi.reshape(tangent, self.nv, 3), velocity, bias

    def states(self, poses: np.ndarray, rates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) only at each row of ``poses`` and ``rates`` (m, 3): shapes (m, nq), (m, nv)."""
        key = ("states", len(poses))
        if key not in self._buffers:
            self._buffers[key] = self._state.map(len(poses))
        output = np.asarray(self._buffers[key](poses.T, rates.T, self.geometry)).T
        return output[:, : self.nq], output[:, self.nq :]

    def motion(self, poses: np.ndarray, rates: np.ndarray, accelerations: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The joints' (q, v, a = Q ÿ + b) at each row of the poses, rates and accelerations (m, 3)."""
        samples = self.samples(poses, rates)
        return samples.configuration, samples.velocity, np.einsum("kvc,kc->kv", samples.tangent, accelerations) + samples.bias

    @staticmethod
    def generalised_forces(poses: np.ndarray, wrenches: np.ndarray) -> np.ndarray:
        """The generalised forces on (x, z, γ) of wrenches on the platform (force [N], moment about its
        origin, the CM [N m], world axes; (k, 6)) at poses (k, 3), by virtual power: (F_x, F_z, −M_y),
        the tilt γ lifting +x a turn about −y; shape (k, 3)."""
        wrenches = np.atleast_2d(np.asarray(wrenches))
        return np.stack([wrenches[:, 0], wrenches[:, 2], -wrenches[:, 4]], axis=1)

    def tangent(self, pose: np.ndarray) -> np.ndarray:
        """Q = ∂q/∂y at one pose (3,), shape (nv, 3)."""
        return self.samples(np.reshape(pose, (1, 3)), np.zeros((1, 3))).tangent[0]

    def samples(self, poses: np.ndarray, rates: np.ndarray) -> ChartSamples:
        """The chart at each row of ``poses`` and ``rates``, both shape (m, 3)."""
        m = len(poses)
        buffers = self._buffer(m)
        pose_in, rate_in, geometry_in = buffers.inputs
        pose_in[:] = poses
        rate_in[:] = rates
        geometry_in[:] = self.geometry
        buffers.call()
        nv = self.nv
        output = buffers.outputs[0].copy()  # the buffer is CasADi's and the next call overwrites it
        blocks = [output[:, block] for block in self._blocks]

        def per_sample(block, rows, columns):  # column-major (rows x columns) per sample → (m, rows, columns)
            return block.reshape(m, columns, rows).transpose(0, 2, 1)

        q, tangent, d_tangent, v, d_v, bias, bias_pose, bias_rate = blocks
        return ChartSamples(
            configuration=q,
            tangent=per_sample(tangent, nv, 3),
            tangent_derivative=per_sample(d_tangent, 3 * nv, 3).reshape(m, nv, 3, 3),
            velocity=v,
            velocity_derivative=per_sample(d_v, nv, 3),
            bias=bias,
            bias_pose=per_sample(bias_pose, nv, 3),
            bias_rate=per_sample(bias_rate, nv, 3),
        )
