"""Sampled motion of a machine."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """A simulated motion, sampled at the integrator's steps.

    Coordinates: the platform pose columns are (x [m], z [m], γ [rad]) in the
    world x–z plane, z up.

    Attributes:
        time: Sample times [s], shape (n,).
        q: Configurations, shape (n, nq).
        v: Velocities, shape (n, nv).
        platform_pose: Platform CM position and tilt, shape (n, 3).
        max_constraint_violation: Largest loop-closure violation over the
            samples [m].
        projections: Steps after which drift was projected out.
    """

    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    platform_pose: np.ndarray
    max_constraint_violation: float
    projections: int

    @property
    def cm(self) -> np.ndarray:
        """Platform CM (x, z) [m], shape (n, 2)."""
        return self.platform_pose[:, :2]

    def __len__(self) -> int:
        return len(self.time)
