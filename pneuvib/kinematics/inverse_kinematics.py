"""Closed-form inverse kinematics of the revolute–prismatic–revolute legs.

For leg i with base pivot B_i and platform pivot p_i (platform frame), the
vector loop is P_i = r + R(γ) p_i, d_i = P_i − B_i, L_i = |d_i|. Its
derivatives follow in closed form (u = d/L):

    L̇ = u·Ṗ,  L̈ = u·P̈ + (|Ṗ|² − L̇²)/L,
    θ = atan2(d_z, d_x),  θ̇ = (d × Ṗ)/L²,  θ̈ = (d × P̈)/L² − 2 L̇ θ̇ / L,

with Ṗ = ṙ + γ̇ E R p, P̈ = r̈ + γ̈ E R p − γ̇² R p and E the quarter turn.
Everything is vectorised over the time samples. World x–z plane, z up; θ is
the leg's inclination from +x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pneuvib.exceptions import HardwareLimitError, InputError
from pneuvib.kinematics.platform_motion import PlatformMotion
from pneuvib.machine.layout import MachineLayout, platform_arm, vector_loop
from pneuvib.machine.parameters import Machine
from pneuvib.model.pose_chart import PoseChart

# The leg-rate Jacobian's condition number (dimensionless, tilt scaled by the half-length) above
# which a pose counts as singular: the legs then barely control some direction of the platform,
# a leg-rate error of 1 % may move it by tens of per cent. The reference machine stays at 1.8–2.2.
SINGULAR_CONDITION = 1e3
BLOCK = 4096  # poses per pass of the condition number: its temporaries stay in cache (larger ones are mapped anew each)


@dataclass(frozen=True)
class LegTravel:
    """What every leg's motion has, planar or spatial, over the samples of a platform motion.

    Attributes:
        name: Leg name.
        length: Pivot-to-pivot length [m], shape (n,).
        stroke: Length minus reference length [m], shape (n,).
        velocity: Stroke rate [m/s], shape (n,).
        acceleration: Stroke acceleration [m/s²], shape (n,).
    """

    name: str
    length: np.ndarray
    stroke: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray

    @staticmethod
    def _ranges(values) -> dict:
        """{key: {"min", "max"}} of (key, samples) pairs."""
        return {key: {"min": float(np.min(samples)), "max": float(np.max(samples))} for key, samples in values}


@dataclass(frozen=True)
class LegMotion(LegTravel):
    """One leg's motion over the samples of a platform motion (:class:`LegTravel`'s attributes and):

    Attributes:
        angle: Inclination from +x in the x–z plane [rad], shape (n,).
        angular_velocity: [rad/s], shape (n,).
        angular_acceleration: [rad/s²], shape (n,).
        platform_pivot: World (x, z) of the platform pivot [m], shape (n, 2).
    """

    angle: np.ndarray
    angular_velocity: np.ndarray
    angular_acceleration: np.ndarray
    platform_pivot: np.ndarray

    def pivot_angles(self) -> dict:
        """The angles its pivots turn through, by what they are [rad]: its inclination from +x."""
        return {"inclination from +x": self.angle}

    def extremes(self) -> dict:
        """{"stroke", "angle", "velocity", "acceleration"} → {"min", "max"} (SI, rad)."""
        return self._ranges(
            (("stroke", self.stroke), ("angle", self.angle), ("velocity", self.velocity), ("acceleration", self.acceleration))
        )


@dataclass(frozen=True)
class KinematicsResult:
    """Inverse kinematics of every leg over a platform motion, planar or spatial.

    Attributes:
        motion: The prescribed platform motion (:class:`PlatformMotion`, in either mobility's coordinates).
        legs: One :class:`LegMotion` (a spatial machine's :class:`~pneuvib.kinematics.spatial_inverse_kinematics.SpatialLegMotion`)
            per leg, in machine order.
        condition: Condition number of the leg-rate Jacobian at each sample
            (see :meth:`InverseKinematics.condition`), shape (n,).
    """

    motion: PlatformMotion
    legs: tuple
    condition: np.ndarray

    def leg(self, name: str) -> LegTravel:
        """The motion of the leg called ``name``."""
        for leg in self.legs:
            if leg.name == name:
                return leg
        raise InputError.unknown(f"legs.{name}", [f"legs.{leg.name}" for leg in self.legs])

    def as_dict(self) -> dict:
        """JSON data: per leg, the extremes of its motion (:meth:`LegMotion.extremes`), the samples and the largest condition number."""
        return {
            "legs": {leg.name: leg.extremes() for leg in self.legs},
            "samples": len(self.motion),
            "max_condition_number": float(np.max(self.condition)),
        }


class InverseKinematics:
    """Leg motions from platform motions, in closed form.

    Args:
        machine: The machine description (pivots and stroke limits).
    """

    def __init__(self, machine: Machine):
        layout = MachineLayout.from_machine(machine)
        self.machine = machine
        self.names = [leg.name for leg in layout.legs]
        self.base = np.array([leg.base_pivot_in_world[[0, 2]] for leg in layout.legs])  # (m, 2)
        self.pivot = np.array([leg.platform_pivot_in_platform[[0, 2]] for leg in layout.legs])  # (m, 2)
        self.reference_length = np.array([leg.reference_length for leg in layout.legs])
        self.characteristic_length = machine.platform.length / 2.0  # [m], scales the tilt column
        self.coordinate_names = PoseChart.coordinate_names
        self.reference_pose = np.array([0.0, layout.platform_origin_in_world[2], 0.0])  # every stroke zero

    def lengths(self, pose: np.ndarray) -> np.ndarray:
        """Leg lengths [m] at poses (x, z, γ), shape (n, m) for poses of shape (n, 3)."""
        pose = np.atleast_2d(pose)
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        lengths = np.empty((len(pose), len(self.base)))
        for leg, ((base_x, base_z), (pivot_x, pivot_z)) in enumerate(zip(self.base, self.pivot)):  # leg by leg: see condition()
            d_x, d_z = vector_loop(base_x, base_z, pivot_x, pivot_z, pose[:, 0], pose[:, 1], c, s)
            lengths[:, leg] = np.hypot(d_x, d_z)
        return lengths

    def strokes(self, pose: np.ndarray) -> np.ndarray:
        """Each leg's stroke, its length less its reference length, at poses (x, z, γ) [m], shape (n, m)."""
        return self.lengths(pose) - self.reference_length

    def inclinations(self, pose: np.ndarray) -> np.ndarray:
        """Each leg's inclination from the horizontal at poses (x, z, γ) [deg], shape (n, m): positive
        where it rises from its base pivot, as a spatial leg's."""
        loops = self._loops(np.atleast_2d(pose))
        return np.degrees(np.arctan2(loops[..., 1], np.abs(loops[..., 0])))

    def lowest_point(self, poses: np.ndarray) -> np.ndarray:
        """The lowest point of the platform's underside over each orbit's poses (..., n, 3): its gap
        above the base plate's top (z = 0) [m], shape (...) (:func:`lowest_clearance`)."""
        return lowest_clearance(self.machine, np.asarray(poses, dtype=float))

    def velocity_jacobian(self, pose: np.ndarray) -> np.ndarray:
        """∂L/∂(x, z, γ): leg rates from the pose rate, shape (n, m, 3)."""
        return np.stack([np.stack(row, axis=1) for row in self._rows(np.atleast_2d(pose))], axis=1)

    def _rows(self, pose: np.ndarray):
        """Each leg's row (u_x, u_z, u_z a_x − u_x a_z) of ∂L/∂(x, z, γ) at the poses (n, 3), as three
        arrays over the poses (leg by leg: arrays over the poses are faster than (poses, legs) ones),
        with u the leg's unit vector and a = R(γ) p its platform arm."""
        c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
        for (base_x, base_z), (pivot_x, pivot_z) in zip(self.base, self.pivot):
            arm_x, arm_z = platform_arm(pivot_x, pivot_z, c, s)
            d_x, d_z = vector_loop(base_x, base_z, pivot_x, pivot_z, pose[:, 0], pose[:, 1], c, s)
            length = np.hypot(d_x, d_z)
            yield d_x / length, d_z / length, (d_z * arm_x - d_x * arm_z) / length

    def condition(self, pose: np.ndarray) -> np.ndarray:
        """Condition number of the dimensionless leg-rate Jacobian at poses, shape (n,).

        The tilt column is scaled by the platform's half-length, so that the
        number does not depend on the choice of units; it is inf at a
        singular pose.
        """
        pose = np.atleast_2d(pose)
        return np.concatenate([self._condition(pose[i : i + BLOCK]) for i in range(0, len(pose), BLOCK)] or [np.zeros(0)])

    def _condition(self, pose: np.ndarray) -> np.ndarray:
        """:meth:`condition` of a block of poses: JᵀJ summed leg by leg, entry by entry."""
        scale = (1.0, 1.0, 1.0 / self.characteristic_length)
        gram = {(i, j): 0.0 for i in range(3) for j in range(i, 3)}
        for row in self._rows(pose):
            for i, j in gram:
                gram[i, j] = gram[i, j] + row[i] * row[j] * (scale[i] * scale[j])
        largest, smallest = _extreme_eigenvalues(*(gram[key] for key in ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))))
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(smallest > 0.0, np.sqrt(largest / smallest), np.inf)  # of JᵀJ: the singular values squared

    def solve(self, motion: PlatformMotion, *, check_limits: bool = True) -> KinematicsResult:
        """Every leg's motion over ``motion``.

        Raises:
            HardwareLimitError: A leg leaves ``stroke_limits`` (first leg and time); or the motion passes a singular pose.
        """
        pose, rate, acceleration = motion.pose, motion.rate, motion.acceleration
        arm = self._arms(pose)  # R p, (n, m, 2)
        turned = np.stack([-arm[..., 1], arm[..., 0]], axis=2)  # E R p
        d = self._loops(pose)
        pivot_rate = rate[:, None, :2] + rate[:, None, 2:3] * turned
        pivot_acceleration = acceleration[:, None, :2] + acceleration[:, None, 2:3] * turned - rate[:, None, 2:3] ** 2 * arm
        length = np.linalg.norm(d, axis=2)
        unit = d / length[..., None]
        length_rate = np.sum(unit * pivot_rate, axis=2)
        length_acceleration = np.sum(unit * pivot_acceleration, axis=2) + (np.sum(pivot_rate**2, axis=2) - length_rate**2) / length
        angle = np.arctan2(d[..., 1], d[..., 0])
        angular_velocity = _cross(d, pivot_rate) / length**2
        angular_acceleration = _cross(d, pivot_acceleration) / length**2 - 2.0 * length_rate * angular_velocity / length
        condition = self.condition(pose)
        stroke = length - self.reference_length
        legs = tuple(
            LegMotion(
                name=name,
                length=length[:, i],
                stroke=stroke[:, i],
                velocity=length_rate[:, i],
                acceleration=length_acceleration[:, i],
                angle=angle[:, i],
                angular_velocity=angular_velocity[:, i],
                angular_acceleration=angular_acceleration[:, i],
                platform_pivot=pose[:, :2] + arm[:, i],
            )
            for i, name in enumerate(self.names)
        )
        result = KinematicsResult(motion=motion, legs=legs, condition=condition)
        if check_limits:
            check_leg_limits(self.machine, result)
        return result

    def _arms(self, pose: np.ndarray) -> np.ndarray:
        """R(γ) p of every leg at every pose, shape (n, m, 2)."""
        c, s = np.cos(pose[:, 2])[:, None], np.sin(pose[:, 2])[:, None]
        return np.stack(platform_arm(self.pivot[:, 0], self.pivot[:, 1], c, s), axis=2)

    def _loops(self, pose: np.ndarray) -> np.ndarray:
        """The vector loops d of every leg at every pose, shape (n, m, 2)."""
        c, s = np.cos(pose[:, 2])[:, None], np.sin(pose[:, 2])[:, None]
        x, z = pose[:, 0:1], pose[:, 1:2]
        return np.stack(vector_loop(self.base[:, 0], self.base[:, 1], self.pivot[:, 0], self.pivot[:, 1], x, z, c, s), axis=2)


def lowest_clearance(machine: Machine, poses: np.ndarray) -> np.ndarray:
    """The smallest gap between the platform's underside and the base plate's top (z = 0) over
    each orbit's poses (..., n, 3) [m], shape (...)."""
    plate = machine.platform
    lowest = poses[..., 1] - 0.5 * plate.thickness * np.cos(poses[..., 2]) - 0.5 * plate.length * np.abs(np.sin(poses[..., 2]))
    return lowest.min(axis=-1)


def check_leg_limits(machine, result) -> None:
    """Refuse a motion (planar or spatial: ``result.motion.time``, ``result.legs`` with their
    ``stroke`` and ``name``, ``result.condition``) that leaves the stroke limits or passes a
    singular pose, whichever comes first.

    Raises:
        HardwareLimitError: A leg leaves ``stroke_limits`` (first leg and time); or the motion passes a singular pose.
    """
    limits = machine.stroke_limits
    time = result.motion.time
    singular = np.flatnonzero(~(result.condition < SINGULAR_CONDITION))
    first = (len(time), None)
    for leg in result.legs:
        for limit, outside in ((limits.shortest, leg.stroke < limits.shortest), (limits.longest, leg.stroke > limits.longest)):
            hits = np.flatnonzero(outside)
            if hits.size and hits[0] < first[0]:
                first = (hits[0], (leg, limit))
    if singular.size and singular[0] < first[0]:
        raise HardwareLimitError.singular(float(time[singular[0]]), float(result.condition[singular[0]]))
    if first[1] is not None:
        index, (leg, limit) = first
        raise HardwareLimitError.stroke(leg.name, float(time[index]), float(leg.stroke[index]), limit)


def _extreme_eigenvalues(a00, a11, a22, a01, a02, a12) -> tuple[np.ndarray, np.ndarray]:
    """The largest and the smallest eigenvalue of symmetric 3 × 3 matrices given by their entries
    (arrays of one shape), in closed
    form (the trigonometric solution of the characteristic cubic, O. K. Smith 1961), vectorised
    (a twentieth of LAPACK's cost per matrix in batches); the smallest is exact to round-off of
    the largest (so a condition number to about 1e-10 relative at 1e3)."""
    q = (a00 + a11 + a22) / 3.0
    b00, b11, b22 = a00 - q, a11 - q, a22 - q
    p = np.sqrt((b00**2 + b11**2 + b22**2 + 2.0 * (a01**2 + a02**2 + a12**2)) / 6.0)
    determinant = b00 * (b11 * b22 - a12**2) - a01 * (a01 * b22 - a12 * a02) + a02 * (a01 * a12 - b11 * a02)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(p > 0.0, determinant / (2.0 * p**3), 0.0)
    angle = np.arccos(np.clip(ratio, -1.0, 1.0)) / 3.0  # |ratio| ≤ 1 in exact arithmetic; round-off may pass it
    return q + 2.0 * p * np.cos(angle), q + 2.0 * p * np.cos(angle + 2.0 * np.pi / 3.0)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
