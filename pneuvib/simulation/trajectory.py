"""Sampled motion of a machine."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np


@dataclass(frozen=True)
class Trajectory:
    """A simulated motion, sampled at the integrator's steps.

    Coordinates: the platform pose columns are the chart's, a planar machine's (x [m], z [m],
    γ [rad]) in the world x–z plane or a spatial one's (x, y, z [m], rotation vector [rad]), z up.

    Attributes:
        time: Sample times [s], shape (n,).
        q: Configurations, shape (n, nq).
        v: Velocities, shape (n, nv).
        platform_pose: Platform CM position and attitude, shape (n, 3) or (n, 6).
        max_constraint_violation: Largest loop-closure violation over the
            samples [m].
        projections: Steps after which drift was projected out.
        auxiliary: Auxiliary states, e.g. actuator chamber pressures [Pa],
            shape (n, m); m = 0 without them.
    """

    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    platform_pose: np.ndarray
    max_constraint_violation: float
    projections: int
    auxiliary: np.ndarray

    def __len__(self) -> int:
        return len(self.time)

    def window(self, samples: slice) -> "Trajectory":
        """The samples in ``samples`` (violation and projection counts are the whole run's)."""
        return replace(
            self,
            time=self.time[samples],
            q=self.q[samples],
            v=self.v[samples],
            platform_pose=self.platform_pose[samples],
            auxiliary=self.auxiliary[samples],
        )

    @classmethod
    def concatenate(cls, pieces: Sequence["Trajectory"]) -> "Trajectory":
        """Consecutive runs as one; each piece after the first starts where the previous ended."""
        first, rest = pieces[0], pieces[1:]

        def joined(field):
            return np.concatenate([getattr(first, field)] + [getattr(p, field)[1:] for p in rest])

        return cls(
            time=joined("time"),
            q=joined("q"),
            v=joined("v"),
            platform_pose=joined("platform_pose"),
            max_constraint_violation=max(p.max_constraint_violation for p in pieces),
            projections=sum(p.projections for p in pieces),
            auxiliary=joined("auxiliary"),
        )
