"""Steady state by time simulation: integrate period by period until the CM path repeats."""

from __future__ import annotations

import time as clock
from typing import Optional

import numpy as np

from pneuvib.interruption import raise_if_interrupted
from pneuvib.dynamics.machine_dynamics import MachineDynamics
from pneuvib.exceptions import ComputationError, InputError, PneuvibError
from pneuvib.machine.parameters import Machine
from pneuvib.model.mobility import chart_of, machine_model_of
from pneuvib.progress import Progress, ProgressCallback
from pneuvib.simulation.time_simulation import SimulationSettings, TimeSimulation
from pneuvib.simulation.trajectory import Trajectory
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.steady_state.steady_motion import SteadyState

STALL_WINDOW = 10  # periods: the change has stalled when it fell by less than STALL_FACTOR over the last two windows
STALL_FACTOR = 0.95


def steady_state_by_simulation(
    simulation: TimeSimulation,
    *,
    tolerance: float = 1e-6,
    max_periods: int = 200,
    progress: Optional[ProgressCallback] = None,
) -> SteadyState:
    """Simulate from rest at the reference pose until the CM path is periodic.

    After each period the CM samples are compared with those of the period
    before; the run stops when the largest difference is below ``tolerance``
    times the ellipse's size (the largest distance of the CM from its mean).

    Args:
        simulation: The configured time simulation.
        tolerance: Relative period-to-period change accepted [-].
        max_periods: Periods allowed before giving up.
        progress: Called after each period with its count (no total: the run ends on
            convergence) and the figure ``change``.

    Raises:
        ComputationError: Still not periodic after ``max_periods``, or the change
            stopped falling above ``tolerance`` (its ``stalled`` is then True).
    """
    start = clock.perf_counter()
    chart = chart_of(simulation.machine_model)
    cm = [axis for axis in chart.cm_axes if axis is not None]
    trajectory, periods, change = run_until_periodic(
        simulation, lambda piece: piece.platform_pose[:, cm], tolerance=tolerance, max_periods=max_periods, progress=progress
    )
    n = simulation.settings.steps_per_period
    window = slice(len(trajectory) - 1 - n, len(trajectory) - 1)
    return SteadyState(
        method="time",
        period=PlatformPeriod(trajectory.time[window], trajectory.platform_pose[window], simulation.parameters.angular_frequency),
        cm_axes=chart.cm_axes,
        tilt_axis=chart.tilt_axis,
        turn_axes=chart.turn_axes,
        wall_s=clock.perf_counter() - start,
        periods=periods,
        change=float(change),
        max_constraint_violation=trajectory.max_constraint_violation,
        trajectory=trajectory,
    )


def run_until_periodic(
    simulation: TimeSimulation, path, *, tolerance: float = 1e-6, max_periods: int = 200, progress: Optional[ProgressCallback] = None
) -> tuple[Trajectory, int, float]:
    """Simulate from rest at the reference pose, period by period, until ``path`` (a trajectory's
    CM samples, (n, d)) repeats: the largest difference from the period before below ``tolerance``
    times the path's size (its largest distance from its mean). Returns (the whole trajectory,
    the periods simulated, the last change).

    Raises:
        ComputationError: Still not periodic after ``max_periods``, or the change
            stopped falling above ``tolerance`` (its ``stalled`` is then True).
    """
    if not 0.0 < tolerance < 1.0:
        raise InputError("tolerance", tolerance, "a number in (0, 1)")
    if not (isinstance(max_periods, int) and max_periods >= 2):
        raise InputError("periods", max_periods, "an integer >= 2")
    n = simulation.settings.steps_per_period
    pieces: list[Trajectory] = [simulation.run(n)]
    change = np.inf
    changes = []
    while True:
        raise_if_interrupted()  # a signal that an import or a library caught still ends the run here
        last = pieces[-1]
        periods = len(pieces)
        if not np.all(np.isfinite(last.q[-1])):
            raise ComputationError.numerical(
                "the time simulation",
                f"its state diverged (not finite) by t = {last.time[-1]:.4g} s",
                "use more steps per period, or check the machine's values",
            )
        if periods >= 2:
            change = period_change(path(pieces[-2])[1:], path(last)[1:])
            changes.append(change)
            if progress is not None:
                progress(Progress(periods, None, "periods", {"change": change}))
            if change < tolerance:
                break
            if _stalled(changes):
                raise ComputationError.no_steady_state(periods, change, tolerance, stalled=True)
        if periods >= max_periods:
            raise ComputationError.no_steady_state(periods, change, tolerance)
        pieces.append(simulation.run(n, t0=float(last.time[-1]), q0=last.q[-1], v0=last.v[-1], w0=last.auxiliary[-1]))
    return Trajectory.concatenate(pieces), periods, float(change)


def simulate_machine(
    machine: Machine,
    settings: Optional[SimulationSettings] = None,
    *,
    tolerance: float = 1e-6,
    max_periods: int = 200,
    progress: Optional[ProgressCallback] = None,
) -> SteadyState:
    """Steady state of a machine at its nominal parameters, by time simulation.

    Builds the closed-chain model from the machine's URDF and simulates it with the integrator
    ``settings.integrator`` names (the full chain, or the reduced coordinates), by
    :func:`steady_state_by_simulation`.
    """
    settings = settings or SimulationSettings()
    try:
        return _simulate(machine, settings, tolerance=tolerance, max_periods=max_periods, progress=progress)
    except ComputationError as error:
        if error.case != "no_steady_state":
            raise
        raise diagnosed(error, machine, settings) from None


def _simulate(
    machine: Machine, settings: SimulationSettings, *, tolerance: float, max_periods: int, progress: Optional[ProgressCallback]
) -> SteadyState:
    if settings.integrator == "reduced":
        from pneuvib.simulation.reduced_time_simulation import ReducedTimeSimulation

        return steady_state_by_simulation(
            ReducedTimeSimulation(machine, settings), tolerance=tolerance, max_periods=max_periods, progress=progress
        )
    dynamics = MachineDynamics(machine_model_of(machine), baumgarte_kp=settings.baumgarte_kp, baumgarte_kd=settings.baumgarte_kd)
    return steady_state_by_simulation(TimeSimulation(dynamics, settings), tolerance=tolerance, max_periods=max_periods, progress=progress)


def _stalled(changes: list) -> bool:
    """The period-to-period change no longer falls: the last window's best is not below the one before's."""
    if len(changes) < 2 * STALL_WINDOW:
        return False
    recent, before = min(changes[-STALL_WINDOW:]), min(changes[-2 * STALL_WINDOW : -STALL_WINDOW])
    return recent > STALL_FACTOR * before


def period_change(previous: np.ndarray, current: np.ndarray) -> float:
    """The steady-state rule: the largest distance between two periods' CM samples (n, 2), relative
    to the ellipse's size (the largest distance of the current period's samples from their mean)."""
    size = float(np.max(np.linalg.norm(current - current.mean(axis=0), axis=1)))
    difference = float(np.max(np.linalg.norm(current - previous, axis=1)))
    return difference / size if size > 0.0 else difference


RK4_STABLE_STEP = 2.5  # |λ| dt below RK4's stability limit on the real axis (2.79), with a margin
FLOOR_CHANGE = 1e-4  # a stalled change below this is the integration's accuracy floor, not a transient


def diagnosed(error: ComputationError, machine: Machine, settings: SimulationSettings) -> ComputationError:
    """``error`` with its cause told from the linear model's damped modes about the static equilibrium.

    A growing mode makes the machine unstable; a mode of (nearly) no damping never lets the
    transient die out; the slowest mode's decay rate σ gives the periods a transient needs,
    ln(1/tolerance) / (σ T); the fastest eigenvalue against the step h tells whether RK4 is
    stable (|λ| h < 2.5). A stall below ``FLOOR_CHANGE`` is the accuracy floor. Without an
    equilibrium to linearise about, the error is returned as it was.
    """
    from pneuvib.linear.linear_model import LinearModel

    try:
        modes = LinearModel(machine).damped_modes()
    except PneuvibError:
        return error
    period = 2.0 * np.pi / machine.drive.angular_frequency
    step = period / settings.steps_per_period
    rates = np.array([mode.growth_rate for mode in modes])
    fastest = max(abs(mode.eigenvalue) for mode in modes)
    slowest = float(-np.max(rates))  # the slowest decay rate σ [1/s] (negative: a mode grows)
    needed = np.log(1.0 / error.tolerance) / (slowest * period) if slowest > 0 else np.inf
    if any(mode.growing for mode in modes):
        growing = sorted(rates[rates > 0], reverse=True)
        cause, detail = (
            "unstable",
            "the linear model about the static equilibrium has growing modes, " + ", ".join(f"exp({rate:+.3g} t)" for rate in growing),
        )
    elif settings.integrator == "full" and fastest * step > RK4_STABLE_STEP:
        cause, detail = (
            "step",
            (
                f"the step {step * 1e3:.3g} ms times the fastest mode's rate {fastest:.3g} 1/s is {fastest * step:.2g}, "
                f"above RK4's stable {RK4_STABLE_STEP}"
            ),
        )
    elif error.stalled and error.change < FLOOR_CHANGE and needed <= error.periods:
        cause, detail = "floor", ""
    elif slowest * period < 1e-6:
        cause, detail = "undamped", f"the slowest mode hardly decays (Re λ = {-slowest:.2g} 1/s)"
    elif needed > error.periods:
        cause, detail = (
            "slow_transient",
            (
                f"the slowest mode decays as exp({-slowest:.3g} t): about {needed:.3g} periods "
                f"to settle to the tolerance, {error.periods} were simulated"
            ),
        )
    else:
        cause, detail = ("floor" if error.stalled else "periods"), ""
    return ComputationError.no_steady_state(error.periods, error.change, error.tolerance, error.stalled, cause, detail)
