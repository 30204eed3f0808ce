"""Inverse kinematics of a spatial machine's universal–prismatic–spherical legs, and its workspace.

For a prescribed platform motion y(t) = (x, y, z, rotation vector) with ẏ and ÿ
(:class:`~pneuvib.kinematics.platform_motion.PlatformMotion`), the closed-form chart
(:mod:`pneuvib.model.spatial_pose_chart`) gives every joint of every leg: q(y), v = Q ẏ and
a = Q ÿ + Q̇ ẏ, so each leg's stroke (its length minus the reference length), its rate and its
acceleration, and its universal joint's two angles (about the leg frame's x, then y) and their
rates, are exact. The leg-rate Jacobian, the leg rates per CM velocity and angular velocity (world
axes: a small turn about the current attitude), has the rows (u_iᵀ, (R P_i × u_i)ᵀ), u_i the leg's
unit vector, and its condition number, rotation columns times half the platform's length, marks
singular poses. World frame z up, SI units, radians.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from pneuvib.kinematics.compiled_pose_figures import COMPILED_FROM, CONVERGED, CompiledPoseFigures
from pneuvib.kinematics.inverse_kinematics import BLOCK, KinematicsResult, LegTravel, check_leg_limits
from pneuvib.kinematics.platform_motion import PlatformMotion
from pneuvib.machine.spatial_layout import SpatialLayout, attitudes, condition_numbers, leg_rate_rows
from pneuvib.machine.spatial_machine import COORDINATES, SpatialMachine
from pneuvib.model.spatial_machine_model import SpatialMachineModel
from pneuvib.model.spatial_pose_chart import SpatialPoseChart
from pneuvib.urdf.machine_urdf import spatial_joint_names


@dataclass(frozen=True)
class SpatialLegMotion(LegTravel):
    """One leg's motion over the samples of a platform motion (:class:`~pneuvib.kinematics.inverse_kinematics.LegTravel`'s
    attributes and):

    Attributes:
        angles: The universal joint's angles about the leg frame's x, then y [rad], shape (n, 2).
        angular_velocity: Their rates [rad/s], shape (n, 2).
    """

    angles: np.ndarray
    angular_velocity: np.ndarray

    @property
    def angle_x(self) -> np.ndarray:
        """The universal joint's first angle, about the leg frame's x [rad], shape (n,)."""
        return self.angles[:, 0]

    @property
    def angle_y(self) -> np.ndarray:
        """Its second angle, about the leg frame's y [rad], shape (n,)."""
        return self.angles[:, 1]

    def pivot_angles(self) -> dict:
        """The angles its pivots turn through, by what they are [rad]: its universal joint's two."""
        return {"universal x (solid)": self.angle_x, "y (dashed)": self.angle_y}

    def extremes(self) -> dict:
        """{"stroke", "velocity", "acceleration", "angle_x", "angle_y"} → {"min", "max"} (SI, rad)."""
        return self._ranges((name, getattr(self, name)) for name in ("stroke", "velocity", "acceleration", "angle_x", "angle_y"))


class SpatialInverseKinematics:
    """Leg motions of a spatial machine from platform motions (see the module's notes).

    Args:
        machine: The spatial machine.
    """

    def __init__(self, machine: SpatialMachine):
        self.machine = machine
        self.layout = SpatialLayout.from_machine(machine)
        self.names = [leg.name for leg in machine.legs]
        self.reference_length = np.array([leg.reference_length for leg in self.layout.legs])
        self.characteristic_length = machine.platform.length / 2.0  # [m], scales the rotation columns
        self.free = list(machine.free_coordinates)
        self.coordinate_names = tuple(COORDINATES[i] for i in self.free)
        self.reference_pose = self.layout.reference_pose[self.free]  # every stroke zero

    @functools.cached_property
    def machine_model(self) -> SpatialMachineModel:
        """The Pinocchio model, built on first use (:meth:`solve`: the poses' figures need only the layout)."""
        return SpatialMachineModel(self.machine)

    @functools.cached_property
    def chart(self) -> SpatialPoseChart:
        """The closed-form chart, built on first use (:meth:`solve`)."""
        return SpatialPoseChart(self.machine_model)

    @functools.cached_property
    def _joints(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Each leg's (universal angles' q, their v, the slide's q, its v) indices in the model."""
        model = self.machine_model.model
        joints = [[model.joints[model.getJointId(name)] for name in spatial_joint_names(leg)] for leg in self.names]
        return (
            np.array([[first.idx_q, second.idx_q] for first, second, _ in joints]),
            np.array([[first.idx_v, second.idx_v] for first, second, _ in joints]),
            np.array([slide.idx_q for _, _, slide in joints]),
            np.array([slide.idx_v for _, _, slide in joints]),
        )

    @functools.cached_property
    def _compiled(self) -> CompiledPoseFigures:
        return CompiledPoseFigures(self.layout, self.characteristic_length)

    def _in_c(self, poses: np.ndarray) -> bool:
        """Whether the poses' figures come from C (:mod:`~pneuvib.kinematics.compiled_pose_figures`): many poses, and a compiler."""
        return len(poses) >= COMPILED_FROM and self._compiled.available

    def condition(self, poses: np.ndarray) -> np.ndarray:
        """The leg-rate Jacobian's condition number at poses (n, c) in the machine's free coordinates
        (c of them: :attr:`coordinate_names`), shape (n,); inf where singular. Many poses at once
        are computed in C (:mod:`~pneuvib.kinematics.compiled_pose_figures`), LAPACK's to round-off."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        if not self._in_c(poses):
            return self._numpy_condition(poses)
        figures = self._compiled.figures(poses)
        condition = figures[:, 0].copy()  # the figures are kept for the next call: not written into
        unsure = ~(figures[:, 1] <= CONVERGED)
        if np.any(unsure):
            condition[unsure] = self._numpy_condition(poses[unsure])
        return condition

    def _numpy_condition(self, poses: np.ndarray) -> np.ndarray:
        return np.concatenate([self._condition(poses[i : i + BLOCK]) for i in range(0, len(poses), BLOCK)] or [np.zeros(0)])

    def _condition(self, poses: np.ndarray) -> np.ndarray:
        """:meth:`condition` of a block of poses."""
        loops, arms, _ = self.layout.loops(self.layout.world_poses(poses))
        return condition_numbers(leg_rate_rows(loops, arms), self.characteristic_length, self.free)

    def strokes(self, poses: np.ndarray) -> np.ndarray:
        """Each leg's stroke |r + R P − B| − L0 at poses (n, c) [m], shape (n, legs)."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        if self._in_c(poses):
            return self._compiled.figures(poses)[:, 3:].copy()
        return np.linalg.norm(self.layout.loops(self.layout.world_poses(poses))[0], axis=2) - self.reference_length

    def inclinations(self, poses: np.ndarray) -> np.ndarray:
        """Each leg's inclination from the horizontal at poses (n, c) [deg], shape (n, legs)."""
        loops = self.layout.loops(self.layout.world_poses(poses))[0]
        return np.degrees(np.arcsin(loops[..., 2] / np.linalg.norm(loops, axis=2)))

    def lowest_point(self, poses: np.ndarray) -> np.ndarray:
        """The lowest of the platform's underside corners over each orbit's poses (..., n, c): its gap
        above the base plate's top (z = 0) [m], shape (...)."""
        poses = np.asarray(poses, dtype=float)
        flat = poses.reshape(-1, poses.shape[-1])
        if self._in_c(flat):
            heights = self._compiled.figures(flat)[:, 2]
        else:
            plate = self.machine.platform
            corners = np.array([[sx * plate.length / 2, sy * plate.width / 2, -plate.thickness / 2] for sx in (-1, 1) for sy in (-1, 1)])
            world = self.layout.world_poses(flat)
            heights = np.min(world[:, None, 2] + attitudes(world)[:, 2, :] @ corners.T, axis=1)  # each corner's world z
        return heights.reshape(poses.shape[:-1]).min(axis=-1)

    def solve(self, motion: PlatformMotion, *, check_limits: bool = True) -> KinematicsResult:
        """Every leg's motion over ``motion`` (in the machine's free coordinates, or in all six where
        the held ones stay at the reference pose: :meth:`PlatformMotion.in_coordinates`).

        Raises:
            InputError: The motion moves a held coordinate.
            HardwareLimitError: A leg leaves ``stroke_limits`` (first leg and time); or the motion passes a singular pose.
        """
        angle_q, angle_v, slide_q, slide_v = self._joints
        motion = motion.in_coordinates(self.free, COORDINATES, self.layout.reference_pose)
        q, tangent, velocity, bias = self.chart.samples(motion.pose, motion.rate)
        acceleration = np.einsum("kvc,kc->kv", tangent, motion.acceleration) + bias
        strokes = q[:, slide_q]
        legs = tuple(
            SpatialLegMotion(
                name=name,
                length=strokes[:, i] + self.reference_length[i],
                stroke=strokes[:, i],
                velocity=velocity[:, slide_v[i]],
                acceleration=acceleration[:, slide_v[i]],
                angles=q[:, angle_q[i]],
                angular_velocity=velocity[:, angle_v[i]],
            )
            for i, name in enumerate(self.names)
        )
        result = KinematicsResult(motion=motion, legs=legs, condition=self.condition(motion.pose))
        if check_limits:
            check_leg_limits(self.machine, result)
        return result
