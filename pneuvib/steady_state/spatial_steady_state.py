"""A spatial machine's steady state by time simulation: the CM's path in 3-D and the platform's rocking.

The full closed chain (a free-flyer platform on six universal–prismatic–spherical legs, its loops
closed by constraint dynamics) is integrated from rest at the reference pose, period by period,
until the CM's 3-D path repeats (:func:`run_until_periodic`). Over the last period, per axis,
x(t) = x̄ + A cos(ωt + φ) for the CM (world x, y, z; z up) and for the rotation vector of the
platform's attitude (small: its first harmonics about its mean). The CM's ellipse: with
r(t) − r̄ = M (cos ωt, sin ωt), M = [Re C, −Im C] (C the complex amplitudes), its semi-axes a ≥ b
are M's singular values, its major axis the first left singular vector and the normal of its
plane the third (each signed so that its largest component is positive).
"""

from __future__ import annotations

import time as clock
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from pneuvib.ellipse.ellipse import Ellipse
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.machine.design_parameters import OMEGA
from pneuvib.dynamics.machine_dynamics import MachineDynamics
from pneuvib.machine.spatial_machine import SpatialMachine
from pneuvib.model.spatial_machine_model import SpatialMachineModel
from pneuvib.progress import ProgressCallback
from pneuvib.simulation.time_simulation import SimulationSettings, TimeSimulation
from pneuvib.simulation.trajectory import Trajectory
from pneuvib.steady_state.time_domain import run_until_periodic


@dataclass(frozen=True)
class SpatialSteadyState:
    """The periodic motion of a spatial machine's platform (world frame, z up; SI units, radians).

    Attributes:
        cm_amplitude, cm_phase: A and φ of the CM's x, y, z [m], [rad], shape (3,).
        rotation_amplitude, rotation_phase: A and φ of the attitude's rotation vector [rad], shape (3,).
        mean: The CM's mean position [m] and the rotation vector's mean [rad], shape (6,).
        a, b: The CM ellipse's semi-axes, a ≥ b [m].
        major_axis: Its major axis, a unit vector, shape (3,).
        normal: The normal of its plane, a unit vector, shape (3,).
        periods: Drive periods simulated (None for the linear model).
        change: The last period-to-period change of the CM path, relative to its size [-] (None for the linear model).
        max_constraint_violation: Largest closure violation over the run [m] (None for the linear model).
        wall_s: Wall time [s].
        trajectory: The whole simulated motion (None for the linear model).
        steps_per_period: Samples per period in ``trajectory``.
        details: What the route adds, under the planar routes' keys: ``collocation_residual`` and
            ``newton_iterations`` (the periodic orbit), ``linear_range`` (the linear model).
    """

    cm_amplitude: np.ndarray
    cm_phase: np.ndarray
    rotation_amplitude: np.ndarray
    rotation_phase: np.ndarray
    mean: np.ndarray
    a: float
    b: float
    major_axis: np.ndarray
    normal: np.ndarray
    periods: Optional[int]
    change: Optional[float]
    max_constraint_violation: Optional[float]
    wall_s: float
    trajectory: Optional[Trajectory]
    steps_per_period: int = 0
    details: dict = field(default_factory=dict)

    @classmethod
    def from_harmonics(cls, mean: np.ndarray, coefficients: np.ndarray, **rest) -> "SpatialSteadyState":
        """From the pose's mean (6,) and first harmonics c (6,), complex, y ≈ ȳ + Re(c e^{iωt}): the
        CM ellipse is the image of the unit circle under [Re c, −Im c] of its x, y, z (its singular
        values and left singular vectors); ``rest`` are the other attributes."""
        shape = np.column_stack([coefficients[:3].real, -coefficients[:3].imag])
        axes, semi_axes, _ = np.linalg.svd(shape)
        major, normal = (axis * np.sign(axis[np.argmax(np.abs(axis))]) for axis in (axes[:, 0], axes[:, 2]))
        return cls(
            cm_amplitude=np.abs(coefficients[:3]),
            cm_phase=np.angle(coefficients[:3]),
            rotation_amplitude=np.abs(coefficients[3:]),
            rotation_phase=np.angle(coefficients[3:]),
            mean=np.asarray(mean, dtype=float),
            a=float(semi_axes[0]),
            b=float(semi_axes[1]),
            major_axis=major,
            normal=normal,
            **rest,
        )

    def period_poses(self, samples: int = 16) -> np.ndarray:
        """The platform's poses over one steady period, shape (n, 6): the simulated last period (the
        time routes), or ȳ + Re(c e^{iωt}) at ``samples`` times (the linear model)."""
        if self.trajectory is not None:
            return self.trajectory.platform_pose[-self.steps_per_period - 1 : -1]
        coefficients = np.r_[self.cm_amplitude * np.exp(1j * self.cm_phase), self.rotation_amplitude * np.exp(1j * self.rotation_phase)]
        phases = np.exp(2j * np.pi * np.arange(samples) / samples)
        return self.mean + np.real(phases[:, None] * coefficients)

    def as_dict(self) -> dict:
        """The JSON of ``simulate --json`` for a spatial machine: the planar result's keys (the ellipse's
        ``xa``, ``za``, ``phase_x``, ``phase_z`` and ``alpha_deg`` of the CM's motion in the x–z plane, and
        the route's ``details``), with the 3-D ones beside them (``a`` and ``b`` are the 3-D ellipse's)."""
        in_plane = Ellipse.from_harmonics(
            float(self.cm_amplitude[0]), float(self.cm_phase[0]), float(self.cm_amplitude[2]), float(self.cm_phase[2])
        ).as_dict()
        return {
            "cm": {"amplitude": self.cm_amplitude.tolist(), "phase": self.cm_phase.tolist()},
            "rotation": {"amplitude": self.rotation_amplitude.tolist(), "phase": self.rotation_phase.tolist()},
            "ellipse": {
                **{key: in_plane[key] for key in ("xa", "za", "phase_x", "phase_z", "alpha_deg")},
                "a": self.a,
                "b": self.b,
                "major_axis": self.major_axis.tolist(),
                "normal": self.normal.tolist(),
            },
            "mean": {
                "x": float(self.mean[0]),
                "y": float(self.mean[1]),
                "z": float(self.mean[2]),
                "tilt": float(-self.mean[4]),  # the planar tilt: about −y
                "rotation": self.mean[3:].tolist(),
            },
            "periods": self.periods,
            "max_constraint_violation": self.max_constraint_violation,
            **self.details,
            "wall_s": self.wall_s,
        }


def simulate_spatial_machine(
    machine: SpatialMachine,
    settings: Optional[SimulationSettings] = None,
    *,
    tolerance: float = 1e-6,
    max_periods: int = 200,
    progress: Optional[ProgressCallback] = None,
) -> SpatialSteadyState:
    """The steady state of a spatial machine at its nominal design, by time simulation: the full
    chain's, or with ``settings.integrator = "reduced"`` the platform's six coordinates through the
    closed-form chart (:class:`~pneuvib.simulation.reduced_time_simulation.ReducedTimeSimulation`).

    Raises:
        SteadyStateNotReachedError: Not periodic within ``max_periods`` (see :func:`run_until_periodic`).
    """
    start = clock.perf_counter()
    settings = settings or SimulationSettings()
    if settings.integrator == "reduced":
        from pneuvib.simulation.reduced_time_simulation import ReducedTimeSimulation

        simulation = ReducedTimeSimulation(machine, settings)
    else:
        dynamics = MachineDynamics(SpatialMachineModel(machine), baumgarte_kp=settings.baumgarte_kp, baumgarte_kd=settings.baumgarte_kd)
        simulation = TimeSimulation(dynamics, settings)
    trajectory, periods, change = run_until_periodic(
        simulation, lambda piece: piece.platform_pose[:, :3], tolerance=tolerance, max_periods=max_periods, progress=progress
    )
    n = settings.steps_per_period
    window = slice(len(trajectory) - 1 - n, len(trajectory) - 1)
    omega = simulation.parameters.angular_frequency
    t, poses = trajectory.time[window], trajectory.platform_pose[window]
    coefficients = 2.0 * np.mean(poses * np.exp(-1j * omega * t)[:, None], axis=0)  # x ≈ x̄ + Re(c e^{iωt})
    return SpatialSteadyState.from_harmonics(
        poses.mean(axis=0),
        coefficients,
        periods=periods,
        change=change,
        max_constraint_violation=trajectory.max_constraint_violation,
        wall_s=clock.perf_counter() - start,
        trajectory=trajectory,
        steps_per_period=n,
    )


def linear_spatial_steady_state(machine: SpatialMachine, *, dynamics=None) -> SpatialSteadyState:
    """The steady state of a spatial machine's linear model (:class:`~pneuvib.linear.linear_model.LinearModel`):
    the static pose and y = y0 + Re(Y e^{iωt}); no periods, no trajectory. ``dynamics``, the
    machine's reduced dynamics, is reused across designs (F0, Δφ, k, c and ω are its inputs).

    Raises:
        UnstableEquilibriumError: The static pose is unstable: no steady state about it.
    """
    from pneuvib.linear.linear_model import LinearModel, check_stable, linear_range

    start = clock.perf_counter()
    model = LinearModel(machine, dynamics=dynamics)
    check_stable(model.damped_modes(), "linear steady state")
    response = model.response()
    return SpatialSteadyState.from_harmonics(
        model.equilibrium,
        response.amplitudes,
        periods=None,
        change=None,
        max_constraint_violation=None,
        wall_s=clock.perf_counter() - start,
        trajectory=None,
        details={"linear_range": linear_range(response, machine)},
    )


def periodic_spatial_steady_state(machine: SpatialMachine, *, harmonics: Optional[int] = None) -> SpatialSteadyState:
    """The periodic orbit of a spatial machine at its nominal design, by Fourier collocation
    (:class:`~pneuvib.steady_state.periodic_orbit.PeriodicOrbit`) from its linear model's orbit: no
    transient; ``trajectory`` holds the orbit at the collocation phases over one period (the first
    sample repeated at its end), its legs from the chart.

    Raises:
        PeriodicOrbitError: Newton's method did not converge (its last residual is given).
        UnstableEquilibriumError: The static pose is unstable: no steady state about it.
    """
    from pneuvib.exceptions import PeriodicOrbitError
    from pneuvib.linear.linear_model import LinearModel, check_stable
    from pneuvib.model.assembly import closure_violation
    from pneuvib.steady_state.periodic_orbit import PeriodicOrbit

    start = clock.perf_counter()
    collocation = PeriodicOrbit(machine, harmonics=harmonics)
    orbit = collocation.solve(sensitivities=False)
    if orbit.stable is False:  # about an unstable equilibrium a periodic orbit is no steady state: say why, with the rates
        check_stable(LinearModel(machine, dynamics=collocation.dynamics).damped_modes(), "periodic steady state")
    if not orbit.success:
        raise PeriodicOrbitError(orbit.iterations, orbit.residual, orbit.status)
    chart, model = collocation.dynamics.chart, collocation.dynamics.machine_model
    omega = float(orbit.parameters[OMEGA])
    rates = omega * collocation.derivative @ orbit.samples
    poses, rates = np.vstack([orbit.samples, orbit.samples[:1]]), np.vstack([rates, rates[:1]])
    q, v = chart.states(poses, rates)
    data = model.chain.model.createData()
    violation = float(max(np.max(np.abs(closure_violation(model.chain, data, configuration))) for configuration in q))
    trajectory = Trajectory(
        time=np.r_[collocation.theta, 2.0 * np.pi] / omega,
        q=q,
        v=v,
        platform_pose=poses,
        max_constraint_violation=violation,
        projections=0,
        auxiliary=np.vstack([orbit.auxiliary, orbit.auxiliary[:1]]),
    )
    return SpatialSteadyState.from_harmonics(
        orbit.samples.mean(axis=0),
        orbit.first_harmonics,
        periods=None,
        change=None,
        max_constraint_violation=violation,
        wall_s=clock.perf_counter() - start,
        trajectory=trajectory,
        steps_per_period=collocation.samples,
        details={"collocation_residual": orbit.residual, "newton_iterations": orbit.iterations},
    )


def spatial_steady_state(machine: SpatialMachine, method: str) -> tuple[SpatialSteadyState, str]:
    """(the steady state, the route taken) of a spatial machine by ``method``: the linear model, the
    periodic orbit where the compiled dynamics reach, else (time, auto, or periodic beyond them) the
    time simulation, of the reduced coordinates where the leg laws compile and of the full chain where not."""
    from pneuvib.forces.leg_force_law import compiles
    from pneuvib.simulation.time_simulation import SimulationSettings

    if method == "linear":
        return linear_spatial_steady_state(machine), "linear"
    if method == "periodic" and compiles(machine):
        return periodic_spatial_steady_state(machine), "periodic"
    return simulate_spatial_machine(machine, SimulationSettings(integrator="reduced" if compiles(machine) else "full")), "time"


def spatial_period(machine: SpatialMachine, steady: SpatialSteadyState, samples: int = 16) -> PlatformPeriod:
    """The platform's poses (x, y, z, rotation vector) over one steady period, at uniform times."""
    poses = steady.period_poses(samples)
    omega = machine.drive.angular_frequency
    return PlatformPeriod(2.0 * np.pi * np.arange(len(poses)) / (len(poses) * omega), poses, omega)
