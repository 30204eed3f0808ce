"""A spatial machine's bodies placed at the reference pose: the platform level with its CM at
(0, 0, H0), each leg from its base pivot to its platform pivot (world frame, z up).

Each leg's frame at the base pivot has its z axis along the leg, toward the platform, and its
x and y axes along the universal joint's two revolute axes: x = e_z × u normalised (horizontal;
e_x × u for a vertical leg), y = u × x. The barrel and piston are placed along z as a planar leg's
(:func:`pneuvib.machine.layout.leg_bodies`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pneuvib.machine.layout import LegFrame, RigidBody, leg_bodies, loaded_platform, world_poses
from pneuvib.machine.spatial_machine import SpatialLeg, SpatialMachine

VERTICAL = 1e-9  # |e_z × u| below this: the leg is vertical, and its first axis is e_x's


@dataclass(frozen=True, kw_only=True)
class SpatialLegLayout(LegFrame):
    """One spatial leg placed in the world (the rest of its attributes: :class:`LegFrame`).

    Attributes:
        leg: The leg's description.
        orientation: The leg frame's axes in the world at the reference pose (columns: the
            universal joint's first and second axes, and the leg's direction), shape (3, 3).
    """

    leg: SpatialLeg
    orientation: np.ndarray


@dataclass(frozen=True)
class SpatialLayout:
    """Every body of a spatial machine placed at the reference pose.

    Attributes:
        machine: The description.
        platform_origin_in_world: The platform CM at the reference pose [m], shape (3,).
        platform: The platform's mass properties in its own frame.
        legs: Each leg, in machine order.
    """

    machine: SpatialMachine
    platform_origin_in_world: np.ndarray
    platform: RigidBody
    legs: tuple[SpatialLegLayout, ...]

    @property
    def reference_pose(self) -> np.ndarray:
        """The six (x, y, z, rotation vector) at which every stroke is zero, shape (6,)."""
        return np.r_[self.platform_origin_in_world, np.zeros(3)]

    @property
    def world_map(self) -> tuple:
        """(offset (6,), matrix (6, n)): a pose in the machine's free coordinates
        (:attr:`~pneuvib.machine.spatial_machine.SpatialMachine.free_coordinates`) in the world, the
        held ones at the reference pose's values."""
        free = list(self.machine.free_coordinates)
        offset = self.reference_pose.copy()
        offset[free] = 0.0
        return offset, np.eye(6)[:, free]

    def world_poses(self, poses: np.ndarray) -> np.ndarray:
        """The six (x, y, z, rotation vector) of poses in the machine's free coordinates (k, n), shape (k, 6) (:func:`world_poses`)."""
        return world_poses(self.world_map, poses)

    def loops(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """At platform poses (n, 6) (the CM [m], world frame z up, and the attitude's rotation vector
        [rad]): each leg's vector base pivot → platform pivot r + R P − B and its platform arm R P
        (world axes), shapes (n, legs, 3), and the attitudes R, shape (n, 3, 3)."""
        poses = np.atleast_2d(np.asarray(poses, dtype=float))
        rotations = attitudes(poses)
        pivots = np.array([leg.platform_pivot_in_platform for leg in self.legs])
        arms = pivots @ rotations.transpose(0, 2, 1)  # R P of every leg, (n, legs, 3): a matmul, a fifth of einsum's time
        return arms + (poses[:, None, :3] - np.array([leg.base_pivot_in_world for leg in self.legs])), arms, rotations

    @classmethod
    def from_machine(cls, machine: SpatialMachine) -> "SpatialLayout":
        return cls(
            machine=machine,
            platform_origin_in_world=np.array([0.0, 0.0, machine.geometry.pivot_height]),
            platform=loaded_platform(machine),
            legs=tuple(_leg_layout(machine, leg) for leg in machine.legs),
        )


def _leg_layout(machine: SpatialMachine, leg: SpatialLeg) -> SpatialLegLayout:
    vector = np.array(machine.leg_vector(leg))
    length = float(np.linalg.norm(vector))
    direction = vector / length
    first = np.cross([0.0, 0.0, 1.0], direction)
    if np.linalg.norm(first) < VERTICAL:
        first = np.cross([1.0, 0.0, 0.0], direction)
    first /= np.linalg.norm(first)
    second = np.cross(direction, first)
    return SpatialLegLayout(
        leg=leg,
        base_pivot_in_world=np.array(leg.base),
        platform_pivot_in_platform=np.array(leg.platform),
        orientation=np.column_stack([first, second, direction]),
        reference_length=length,
        **leg_bodies(length, leg.bore, machine.leg_masses),
    )


SERIES_ANGLE = 1e-4  # [rad] below this |r|, Rodrigues' coefficients from their series (to round-off)


def attitudes(poses: np.ndarray) -> np.ndarray:
    """The rotation R = exp([r]×) of each pose's rotation vector r, poses (n, 6), shape (n, 3, 3):
    Rodrigues' R = I + a [r]× + b [r]×² = (1 − b θ²) I + b r rᵀ + a [r]×, a = sin θ/θ,
    b = (1 − cos θ)/θ², θ = |r|, entry by entry for every pose at once (their series below
    ``SERIES_ANGLE``)."""
    vectors = np.atleast_2d(np.asarray(poses, dtype=float))[:, 3:]
    squared = np.einsum("ni,ni->n", vectors, vectors)
    angle = np.sqrt(squared)
    small = angle < SERIES_ANGLE
    safe = np.where(small, 1.0, angle)
    a = np.where(small, 1.0 - squared / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - squared / 24.0, (1.0 - np.cos(safe)) / safe**2)
    rotation = (b[:, None] * vectors)[:, :, None] * vectors[:, None, :]
    rotation.reshape(-1, 9)[:, ::4] += (1.0 - b * squared)[:, None]  # the diagonal
    x, y, z = (a[:, None] * vectors).T
    rotation[:, 0, 1] -= z
    rotation[:, 1, 0] += z
    rotation[:, 0, 2] += y
    rotation[:, 2, 0] -= y
    rotation[:, 1, 2] -= x
    rotation[:, 2, 1] += x
    return rotation


def leg_rate_jacobians(base: np.ndarray, pivot: np.ndarray, pivot_height: float) -> np.ndarray:
    """∂L/∂(x, y, z, rotation) of every leg at the reference pose (:func:`leg_rate_rows`), from base
    pivots (world) and platform pivots (platform frame), shapes (..., legs, 3), to (..., legs, 6)."""
    pivot = np.asarray(pivot, dtype=float)
    return leg_rate_rows(pivot + [0.0, 0.0, pivot_height] - np.asarray(base, dtype=float), pivot)


def leg_rate_rows(loops: np.ndarray, arms: np.ndarray) -> np.ndarray:
    """The rows (u_iᵀ, (a_i × u_i)ᵀ) of ∂L/∂(x, y, z, rotation) from each leg's vector base pivot →
    platform pivot (u_i its unit vector) and platform arm a_i = R P_i (world axes), shapes
    (..., legs, 3), to (..., legs, 6)."""
    unit = loops / np.linalg.norm(loops, axis=-1, keepdims=True)
    return np.concatenate([unit, np.cross(arms, unit)], axis=-1)


def condition_numbers(jacobians: np.ndarray, length: float, free=slice(None)) -> np.ndarray:
    """The condition numbers of leg-rate Jacobians (..., legs, 6) in the ``free`` coordinates' columns
    (all six by default), their rotation columns times ``length`` [m] so that the number does not
    depend on units; inf where JᵀJ has no positive smallest eigenvalue.

    From the extreme eigenvalues of JᵀJ (the singular values squared; LAPACK's symmetric solver,
    0.6× an SVD's time in batches), as the planar machine's: the smallest exact to round-off of the
    largest, so a condition number to about 1e-10 relative at ``SINGULAR_CONDITION``."""
    scaled = (jacobians * np.r_[np.ones(3), np.full(3, 1.0 / length)])[..., free]
    squared = np.linalg.eigvalsh(np.swapaxes(scaled, -1, -2) @ scaled)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(squared[..., 0] > 0.0, np.sqrt(squared[..., -1] / squared[..., 0]), np.inf)
