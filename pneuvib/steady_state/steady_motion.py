"""The steady state of any machine by any route, as one result.

Every route (the time simulation, the collocation of the periodic orbit, the linear model) gives
the platform's poses over one steady period in its chart's coordinates, (x, z, tilt) for a planar
machine and (x, y, z, rotation vector) for a spatial one (world frame, z up). The rest follows from
that period: the first harmonics y ≈ ȳ + Re(c e^{iωt}) of every coordinate (the discrete Fourier
coefficient over the period's uniform samples, exact for the first harmonic below the Nyquist
limit), the CM's ellipse in the world x–z plane, and where the CM moves in 3-D its ellipse in space:
with r(t) − r̄ = M (cos ωt, sin ωt), M = [Re C, −Im C] (C the CM's complex amplitudes), its semi-axes
a ≥ b are M's singular values, its major axis the first left singular vector and the normal of its
plane the third (each signed so that its largest component is positive).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from pneuvib.ellipse.ellipse import Ellipse
from pneuvib.ellipse.harmonics import fourier
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.simulation.trajectory import Trajectory


@dataclass(frozen=True)
class SteadyState:
    """The platform's periodic steady motion (see the module's notes). SI units, radians.

    Attributes:
        method: The route taken: ``"time"``, ``"periodic"`` or ``"linear"`` (``"auto"`` resolves to one).
        period: The platform's poses over one steady period, in the chart's coordinates.
        cm_axes: Where the CM's world x, y and z are among those coordinates (None: held), the chart's.
        tilt_axis: (index, sign) of the tilt about −y (positive lifting the +x end) among them, the chart's.
        turn_axes: Where the attitude's rotation vector's x, y and z are among them (None: held, or a
            planar chart's, whose turn is its tilt), the chart's.
        wall_s: Wall time of the route [s].
        note: Why ``"auto"`` chose what it did; empty otherwise.
        periods: Drive periods simulated (the time route; else None).
        change: The last period-to-period change of the CM path, relative to its size [-] (the time route).
        max_constraint_violation: Largest closure violation over the run [m] (the time route's full
            chain or chart; the other routes close every loop in closed form: None).
        trajectory: The whole simulated motion, transient included (the time route; else None).
        details: What the route adds, JSON-ready: ``collocation_residual`` and ``newton_iterations``
            (the periodic orbit), ``linear_range`` (the linear model).
    """

    method: str
    period: PlatformPeriod
    cm_axes: tuple
    tilt_axis: tuple
    turn_axes: tuple = (None, None, None)
    wall_s: float = 0.0
    note: str = ""
    periods: Optional[int] = None
    change: Optional[float] = None
    max_constraint_violation: Optional[float] = None
    trajectory: Optional[Trajectory] = None
    details: dict = field(default_factory=dict)

    @functools.cached_property
    def _harmonics(self) -> tuple[np.ndarray, np.ndarray]:
        mean, coefficients = fourier(self.period.times, self.period.poses, self.period.angular_frequency, 1)
        return mean, coefficients[0]

    @property
    def mean_pose(self) -> np.ndarray:
        """The pose's mean over the period, shape (n,)."""
        return self._harmonics[0]

    @property
    def first_harmonics(self) -> np.ndarray:
        """c with y ≈ ȳ + Re(c e^{iωt}) per coordinate, complex, shape (n,)."""
        return self._harmonics[1]

    @property
    def cm_mean(self) -> np.ndarray:
        """The CM's mean position in the world [m], shape (3,) (a held axis at 0)."""
        return np.array([0.0 if axis is None else self.mean_pose[axis] for axis in self.cm_axes])

    @property
    def cm_harmonics(self) -> np.ndarray:
        """The CM's first harmonics along world x, y and z [m], complex, shape (3,) (a held axis 0)."""
        return np.array([0.0 if axis is None else self.first_harmonics[axis] for axis in self.cm_axes], dtype=complex)

    @property
    def mean(self) -> np.ndarray:
        """The centre of oscillation (x̄, z̄) of the CM in the world x–z plane [m], shape (2,)."""
        return self.cm_mean[[0, 2]]

    @property
    def ellipse(self) -> Ellipse:
        """The CM's first-harmonic ellipse in the world x–z plane."""
        amplitude, phase = self.cm_amplitude, self.cm_phase
        return Ellipse.from_harmonics(float(amplitude[0]), float(phase[0]), float(amplitude[2]), float(phase[2]))

    @property
    def mean_tilt(self) -> float:
        """The platform's mean tilt about −y over the period [rad] (positive lifts the +x end)."""
        index, sign = self.tilt_axis
        return 0.0 if index is None else float(sign * self.mean_pose[index])  # a held tilt is none

    @property
    def spatial(self) -> bool:
        """Whether the CM moves in 3-D (no axis held), so that the 3-D figures apply."""
        return None not in self.cm_axes

    def turns(self, values: np.ndarray) -> np.ndarray:
        """``values`` per coordinate read at the attitude's rotation vector's x, y and z (:attr:`turn_axes`; a held one 0)."""
        return np.array([0.0 if axis is None else values[axis] for axis in self.turn_axes], dtype=values.dtype)

    @property
    def cm_amplitude(self) -> np.ndarray:
        """A of the CM's x, y, z ≈ mean + A cos(ωt + φ) [m], shape (3,)."""
        return np.abs(self.cm_harmonics)

    @property
    def cm_phase(self) -> np.ndarray:
        """φ of the CM's x, y, z [rad], shape (3,)."""
        return np.angle(self.cm_harmonics)

    @property
    def rotation_amplitude(self) -> np.ndarray:
        """A of the attitude's rotation vector per world axis [rad], shape (3,) (a held axis 0)."""
        return np.abs(self.turns(self.first_harmonics))

    @property
    def rotation_phase(self) -> np.ndarray:
        """φ of the attitude's rotation vector per world axis [rad], shape (3,)."""
        return np.angle(self.turns(self.first_harmonics))

    @property
    def mean_rotation(self) -> np.ndarray:
        """The attitude's mean rotation vector per world axis [rad], shape (3,) (a held axis 0)."""
        return self.turns(self.mean_pose)

    @functools.cached_property
    def _space_ellipse(self) -> tuple[float, float, np.ndarray, np.ndarray]:
        coefficients = self.cm_harmonics
        axes, semi_axes, _ = np.linalg.svd(np.column_stack([coefficients.real, -coefficients.imag]))
        major, normal = (axis * np.sign(axis[np.argmax(np.abs(axis))]) for axis in (axes[:, 0], axes[:, 2]))
        return float(semi_axes[0]), float(semi_axes[1]), major, normal

    @property
    def a(self) -> float:
        """The CM ellipse's major semi-axis in space [m] (a planar machine's: :attr:`ellipse`'s a)."""
        return self._space_ellipse[0]

    @property
    def b(self) -> float:
        """Its minor semi-axis in space [m]."""
        return self._space_ellipse[1]

    @property
    def major_axis(self) -> np.ndarray:
        """Its major axis in the world, a unit vector, shape (3,)."""
        return self._space_ellipse[2]

    @property
    def normal(self) -> np.ndarray:
        """The normal of its plane in the world, a unit vector, shape (3,)."""
        return self._space_ellipse[3]

    @property
    def steps_per_period(self) -> int:
        """Samples in the period."""
        return len(self.period.times)

    def last_period(self) -> Trajectory:
        """The time route's final, steady period of its trajectory (endpoint excluded).

        Raises:
            ValueError: A route without a trajectory (``periodic``, ``linear``).
        """
        if self.trajectory is None:
            raise ValueError(f"the {self.method} route gives no trajectory: its period is .period")
        end = len(self.trajectory) - 1
        return self.trajectory.window(slice(end - self.steps_per_period, end))

    def resampled(self, samples: int) -> PlatformPeriod:
        """The period at ``samples`` uniform times from its Fourier series (its own samples if as many)."""
        if samples == self.steps_per_period:
            return self.period
        omega = self.period.angular_frequency
        times = 2.0 * np.pi * np.arange(samples) / (samples * omega)
        return PlatformPeriod(times, self.period.at(times), omega)

    def period_poses(self, samples: Optional[int] = None) -> np.ndarray:
        """The poses over the period, shape (m, n): the route's own samples, or ``samples`` uniform ones
        from the period's Fourier series."""
        return self.period.poses if samples is None else self.resampled(samples).poses

    def as_dict(self) -> dict:
        """The JSON of ``simulate --json`` without its feasibility: ``ellipse`` (``xa``, ``za``, ``phase_x``,
        ``phase_z``, ``a``, ``b``, ``alpha_deg``: the CM in the world x–z plane), ``mean`` (``x``, ``z``,
        ``tilt``), ``periods``, ``max_constraint_violation``, the route's ``details``, ``wall_s``, ``method``
        and ``method_note`` when ``auto`` chose. Where the CM moves in 3-D, the 3-D keys beside them:
        ``cm`` and ``rotation`` (``amplitude``, ``phase`` per world axis), ``ellipse``'s ``major_axis`` and
        ``normal`` (its ``a`` and ``b`` the ellipse's in space), ``mean``'s ``y`` and ``rotation``."""
        ellipse = self.ellipse.as_dict()
        mean = {"x": float(self.cm_mean[0]), "z": float(self.cm_mean[2]), "tilt": self.mean_tilt}
        data = {}
        if self.spatial:
            data["cm"] = {"amplitude": self.cm_amplitude.tolist(), "phase": self.cm_phase.tolist()}
            data["rotation"] = {"amplitude": self.rotation_amplitude.tolist(), "phase": self.rotation_phase.tolist()}
            ellipse = {**{key: ellipse[key] for key in ("xa", "za", "phase_x", "phase_z", "alpha_deg")}, "a": self.a, "b": self.b}
            ellipse.update(major_axis=self.major_axis.tolist(), normal=self.normal.tolist())
            mean = {"x": mean["x"], "y": float(self.cm_mean[1]), "z": mean["z"], "tilt": mean["tilt"]}
            mean["rotation"] = self.mean_rotation.tolist()
        data.update(ellipse=ellipse, mean=mean, periods=self.periods, max_constraint_violation=self.max_constraint_violation)
        data.update(self.details)
        data.update(wall_s=self.wall_s, method=self.method)
        if self.note:
            data["method_note"] = self.note
        return data
