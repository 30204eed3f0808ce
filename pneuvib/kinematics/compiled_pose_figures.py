"""A spatial machine's leg-rate condition number and lowest platform point at many poses, in C.

A sweep asks for them at every orbit sample of every design (16 a design): in numpy, with
LAPACK's symmetric eigenvalues, they were half of a hexapod design's cost. Here one SX Function
per pose gives both, compiled (:func:`~pneuvib.compiled_function.compiled`) and mapped
over blocks of poses called into numpy buffers, with the layout's geometry an input that every
pose of a block shares (so one library serves every machine of the structure):

* the world pose by the layout's affine map, the attitude by Rodrigues' formula, each leg's unit
  vector u and platform arm a, the rows (u, a × u) with the rotation columns times 1 / ``length``,
  and G = JᵀJ in the chart's coordinates (the world map's matrix times the Jacobian's six columns);
* G's extreme eigenvalues by Newton's method on det(G − λI), whose roots are all real: its
  log-derivative Σ d′ᵢ/dᵢ comes from the pivots dᵢ of an LDLᵀ factorisation of G − λI,
  differentiated in λ alongside. From λ = 0 it climbs to the smallest eigenvalue, and from
  (tr G⁸)^{1/8} ≥ λ_max it falls to the largest, each monotonically, without passing its root
  (G − λI stays definite, so the factorisation needs no pivoting). A pose whose last step is
  still above ``CONVERGED`` of its eigenvalue, a singular one among them, is computed by LAPACK
  instead (:func:`~pneuvib.machine.spatial_layout.condition_numbers`), so every number is
  LAPACK's to round-off;
* the lowest of the platform's four underside corners, its world z.

Fewer than ``COMPILED_FROM`` poses take the numpy route, and so does every call where no C
compiler is found.
"""

from __future__ import annotations

import functools
import threading

import casadi
import numpy as np

from pneuvib.compiled_function import MappedBuffers, compiled

LOW_STEPS, HIGH_STEPS = 8, 6  # Newton steps to the smallest and the largest eigenvalue: at an orbit's poses the last
# steps are 2e-16 and 9e-17 of them on the hexapod
CONVERGED = 1e-12  # a last Newton step at most this × its eigenvalue: converged (else LAPACK's)
SETTLED = 1e-15  # a Newton step at most this × its eigenvalue is not taken: a step from a root's round-off may meet a
# zero pivot, whose derivative is NaN (the value's step is then 0; if_else keeps the NaN out of the derivative)
COMPILED_FROM = 512  # poses of a call from which the compiled route runs
ROWS = 256  # a block's rows are padded to a multiple of this (each block size is a mapped Function of its own)
BLOCK = 4096  # poses a block at most


def geometry_vector(layout, length: float) -> np.ndarray:
    """The shared input of :func:`pose_figures_function`: base pivots (world) and platform pivots
    (platform frame) (legs × 3 each), the world map's offset (6) and matrix (6 × c, c the chart's
    coordinates), 1 / ``length`` [1/m], the platform's length, width and thickness [m], and the
    legs' reference lengths [m]."""
    offset, matrix = layout.world_map
    plate = layout.machine.platform
    return np.concatenate(
        [
            np.ravel([leg.base_pivot_in_world for leg in layout.legs]),
            np.ravel([leg.platform_pivot_in_platform for leg in layout.legs]),
            offset,
            np.ravel(matrix),
            [1.0 / length, plate.length, plate.width, plate.thickness],
            [leg.reference_length for leg in layout.legs],
        ]
    )


def _attitude(rotation):
    """R = exp([r]×) by Rodrigues' formula (its series below 1e-4 rad), SX."""
    squared = casadi.dot(rotation, rotation)
    angle = casadi.sqrt(squared)
    small = angle < 1e-4
    safe = casadi.if_else(small, 1.0, angle)
    a = casadi.if_else(small, 1.0 - squared / 6.0, casadi.sin(safe) / safe)
    b = casadi.if_else(small, 0.5 - squared / 24.0, (1.0 - casadi.cos(safe)) / safe**2)
    cross = casadi.skew(rotation)
    return casadi.SX.eye(3) + a * cross + b * (cross @ cross)


def _log_determinant_rate(matrix, shift):
    """d/dλ log |det(A − λI)| at λ = ``shift``, Σ d′ᵢ/dᵢ over the pivots of A − λI's LDLᵀ (no pivoting), SX."""
    n = matrix.shape[0]
    a = [[matrix[i, j] - (shift if i == j else 0.0) for j in range(n)] for i in range(n)]
    da = [[-1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]
    total = 0.0
    for j in range(n):
        pivot, rate = a[j][j], da[j][j]
        total = total + rate / pivot
        for i in range(j + 1, n):
            factor = a[i][j] / pivot
            factor_rate = (da[i][j] - factor * rate) / pivot
            for c in range(j + 1, i + 1):
                a[i][c] = a[i][c] - factor * a[c][j]
                da[i][c] = da[i][c] - factor_rate * a[c][j] - factor * da[c][j]
    return total


@functools.lru_cache(maxsize=None)
def pose_figures_function(legs: int, coordinates: int, steps: tuple = (LOW_STEPS, HIGH_STEPS)) -> casadi.Function:
    """'pose_figures' (pose [c], geometry (:func:`geometry_vector`)) → (the condition number, the
    larger of its two last Newton steps relative to their eigenvalues, the lowest underside
    corner's world z [m], each leg's stroke [m]), for ``legs`` legs and a chart of ``coordinates``
    coordinates (the Jacobian's columns are the chart's, through the world map's matrix), with
    ``steps`` Newton steps to the smallest and the largest eigenvalue."""
    pose = casadi.SX.sym("pose", coordinates)
    geometry = casadi.SX.sym("geometry", 7 * legs + 6 + 6 * coordinates + 4)
    base = casadi.reshape(geometry[: 3 * legs], 3, legs)
    pivots = casadi.reshape(geometry[3 * legs : 6 * legs], 3, legs)
    offset = geometry[6 * legs : 6 * legs + 6]
    matrix = casadi.reshape(geometry[6 * legs + 6 : 6 * legs + 6 + 6 * coordinates], coordinates, 6).T
    inverse_length, length, width, thickness = (geometry[6 * legs + 6 + 6 * coordinates + k] for k in range(4))
    reference_lengths = geometry[6 * legs + 10 + 6 * coordinates :]
    world = offset + matrix @ pose
    attitude = _attitude(world[3:])
    rows, strokes = [], []
    for leg in range(legs):
        arm = attitude @ pivots[:, leg]
        loop = world[:3] + arm - base[:, leg]
        strokes.append(casadi.norm_2(loop) - reference_lengths[leg])
        unit = loop / (strokes[-1] + reference_lengths[leg])
        rows.append(casadi.horzcat(unit.T, inverse_length * casadi.cross(arm, unit).T))
    jacobian = casadi.vertcat(*rows) @ matrix  # in the chart's coordinates
    gram = jacobian.T @ jacobian
    fourth = (gram @ gram) @ (gram @ gram)
    low, high = casadi.SX(0.0), casadi.sumsqr(fourth) ** 0.125  # (tr G⁸)^{1/8} ≥ λ_max
    low_step = high_step = casadi.SX(0.0)
    for _ in range(steps[0]):
        low_step = -1.0 / _log_determinant_rate(gram, low)
        low = low + casadi.if_else(casadi.fabs(low_step) > SETTLED * low, low_step, 0.0)
    for _ in range(steps[1]):
        high_step = -1.0 / _log_determinant_rate(gram, high)
        high = high + casadi.if_else(casadi.fabs(high_step) > SETTLED * high, high_step, 0.0)
    corners = [attitude[2, :] @ casadi.vertcat(sx * length / 2, sy * width / 2, -thickness / 2) for sx in (-1, 1) for sy in (-1, 1)]
    lowest = world[2] + casadi.mmin(casadi.vertcat(*corners))
    step = casadi.fmax(casadi.fabs(low_step) / low, casadi.fabs(high_step) / high)
    return casadi.Function(
        "pose_figures",
        [pose, geometry],
        [casadi.vertcat(casadi.sqrt(high / low), step, lowest, *strokes)],
        ["pose", "geometry"],
        ["figures"],
    )


class CompiledPoseFigures:
    """The condition numbers, lowest corners and strokes of one machine's poses, by the compiled Function.

    Args:
        layout: The machine's layout (its world map gives the chart's coordinates).
        length: Scales the rotation columns of the condition number [m].
    """

    _LOCK = threading.Lock()
    _COMPILED: dict = {}  # (legs, coordinates) → the compiled Function

    def __init__(self, layout, length: float):
        self.geometry = geometry_vector(layout, length)
        self.key = (len(layout.legs), layout.world_map[1].shape[1])
        self._buffers: dict = {}
        self._last = None  # (poses, figures) of the last call

    def _function(self) -> casadi.Function:
        with self._LOCK:
            if self.key not in self._COMPILED:
                self._COMPILED[self.key] = compiled(pose_figures_function(*self.key))
            return self._COMPILED[self.key]

    @property
    def available(self) -> bool:
        """Whether the Function is machine code here (without a C compiler CasADi's virtual machine
        would run it, four times slower than numpy: the callers then take numpy's route)."""
        return self._function().class_name() == "External"

    def figures(self, poses: np.ndarray) -> np.ndarray:
        """(condition number, last relative Newton step, lowest corner z [m], each leg's stroke [m])
        at poses (n, c), shape (n, 3 + legs); the last poses' figures are kept (the feasibility
        report asks for each of them at the same poses)."""
        if self._last is not None and self._last[0].shape == poses.shape and np.array_equal(self._last[0], poses):
            return self._last[1]
        result = np.empty((len(poses), 3 + self.key[0]))
        for start in range(0, len(poses), BLOCK):
            block = poses[start : start + BLOCK]
            rows = -(-len(block) // ROWS) * ROWS
            pose_buffer, output, call = self._buffer(rows)
            pose_buffer[: len(block)] = block
            pose_buffer[len(block) :] = block[-1]
            call()
            result[start : start + len(block)] = output[: len(block)]
        self._last = (np.array(poses), result)
        return result

    def _buffer(self, rows: int):
        """The pose input, the output and the call of the Function mapped over ``rows`` poses (one buffer a thread)."""
        key = (threading.get_ident(), rows)
        if key not in self._buffers:
            buffers = MappedBuffers(self._function(), rows, shared=(1,))
            buffers.inputs[1][:] = self.geometry
            self._buffers[key] = buffers
        buffers = self._buffers[key]
        return buffers.inputs[0], buffers.outputs[0], buffers.call
