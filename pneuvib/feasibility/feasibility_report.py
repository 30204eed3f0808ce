"""Whether the hardware can do what a steady state asks: one report with every steady state, of
either mobility.

Every item is computed from the platform's poses over the steady period (any
route: time, periodic or linear), the machine's description and, for the
resonance margin, its linear model:

* **strokes**: each leg's stroke range over the orbit, static offset included
  (closed-form vector loop), against ``stroke_limits``;
* **actuator_force**: each actuator's peak demand, the 2 F0 of F0 (sin + 1),
  against p_supply × A, and the supply pressure it would need;
* **clearance**: the smallest gap between the platform's underside and the
  base plate's top (z = 0) over the orbit;
* **leg_geometry**: each leg's inclination range, and the leg-rate Jacobian's
  worst condition number along the orbit against ``SINGULAR_CONDITION``;
* **resonance**: the drive frequency against the nearest undamped natural
  frequency (a margin below ``RESONANCE_MARGIN`` is violated), with the modal
  damping ratios;
* **foundation_loads**: the force and moment the machine puts into its
  foundation through the base pivots (a planar machine's along x and z and
  about y, a spatial one's six, at the world origin; world axes, z up, the
  force *on* the foundation): mean, first-harmonic
  amplitude and peak. The closure forces are internal, so the sum of the
  wrenches through the base's joints, by Pinocchio's RNEA along the orbit, is
  the whole moving system's Newton–Euler balance. Informative (no limit);
* **gas_pressure** (with ``supports.model = "gas"``): both chambers' pressure
  range over the orbit against the cylinders' rating.

Each item is "ok" or "violated", with its margin (positive when within the
limit, in the item's unit).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from pneuvib.ellipse.harmonics import first_harmonic
from pneuvib.ellipse.platform_period import PlatformPeriod
from pneuvib.kinematics.inverse_kinematics import SINGULAR_CONDITION
from pneuvib.machine.design_parameters import geometry_of
from pneuvib.machine.parameters import Machine
from pneuvib.kinematics import inverse_kinematics_of
from pneuvib.model.mobility import chart_of, machine_model_of
from pneuvib.pneumatics.actuator_supply import max_force
from pneuvib.pneumatics.gas_spring import GasSpring

ROUND_OFF = 1e-6  # relative slack within which a value at its limit counts as within it (optimisers stop at bounds to ~1e-8)
RESONANCE_MARGIN = 0.10  # the drive within 10 % of a natural frequency: small changes of k or mass swing the response
GRAVITY = 9.81  # [m/s²]


@dataclass(frozen=True)
class Check:
    """One item of the report.

    Attributes:
        name: The item, e.g. "strokes".
        ok: Within its limit.
        value: The worst value found (SI, ``unit``).
        limit: The limit it is held against, or None for an informative item.
        margin: How far inside the limit (positive) or beyond it (negative), in ``unit``.
        unit: SI unit of value, limit and margin.
        message: One sentence naming the worst part, its value and the limit.
        details: Per-part figures, JSON-ready.
    """

    name: str
    ok: bool
    value: float
    limit: Optional[float]
    margin: Optional[float]
    unit: str
    message: str
    details: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """JSON data: status, value, limit, margin, unit, message and the details."""
        return {
            "status": "ok" if self.ok else "violated",
            "value": self.value,
            "limit": self.limit,
            "margin": self.margin,
            "unit": self.unit,
            "message": self.message,
            **self.details,
        }


@dataclass(frozen=True)
class FeasibilityReport:
    """Every item for one steady state.

    Attributes:
        checks: The items, in a fixed order.
    """

    checks: tuple[Check, ...]

    @property
    def ok(self) -> bool:
        """No item is violated."""
        return all(check.ok for check in self.checks)

    @property
    def violations(self) -> tuple[Check, ...]:
        """The violated items."""
        return tuple(check for check in self.checks if not check.ok)

    def check(self, name: str) -> Check:
        """The item called ``name``."""
        return next(check for check in self.checks if check.name == name)

    def as_dict(self) -> dict:
        """JSON data: {"ok", "items": {name: item}}."""
        return {"ok": self.ok, "items": {check.name: check.as_dict() for check in self.checks}}

    def columns(self) -> dict:
        """Flat columns for a sweep's row: ``feasible``, per item its status and margin, and the
        foundation loads' mean, amplitude and peak of each component."""
        row = {"feasible": self.ok}
        for check in self.checks:
            row[f"{check.name}_ok"] = check.ok
            row[f"{check.name}_margin"] = float("nan") if check.margin is None else float(check.margin)
            if check.name == "foundation_loads":
                for component in FOUNDATION_COMPONENTS:
                    for figure in FOUNDATION_FIGURES:
                        row[f"foundation_{component}_{figure}"] = float(check.details[component][figure])
        return row


def feasibility_report(
    machine, period: PlatformPeriod, *, modes=None, resonance: bool = True, foundation: bool = True
) -> FeasibilityReport:
    """The report of ``machine``, planar or spatial, in its steady ``period``.

    Args:
        machine: The machine.
        period: The platform's poses over the steady period, in its chart's coordinates.
        modes: The linear model's :class:`~pneuvib.linear.Modes`; None computes them.
        resonance: Include the resonance margin (it needs the linear model).
        foundation: Include the foundation loads (Pinocchio's RNEA along the orbit).
    """
    kinematics = inverse_kinematics_of(machine)
    poses = period.poses
    strokes = kinematics.strokes(poses)  # (n, legs)
    checks = [
        _strokes(machine, strokes),
        _actuator_force(machine),
        _clearance_check(float(kinematics.lowest_point(poses))),
        _leg_geometry(machine, kinematics, poses),
    ]
    if resonance:
        checks.append(_resonance(machine, modes))
    if foundation:
        checks.append(foundation_loads(machine, period))
    if machine.supports.model == "gas":
        checks.append(_gas_pressure(machine, strokes))
    return FeasibilityReport(tuple(checks))


def stroke_margins(machine: Machine, low: np.ndarray, high: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each leg's margin to its stroke limits from its stroke range (low, high), shapes (..., legs):
    (margins (..., legs), the worst leg's margin (...), within the limits (...))."""
    limits = machine.stroke_limits
    margins = np.minimum(limits.longest - high, low - limits.shortest)
    worst = np.argmin(margins, axis=-1)
    worst_margin = np.take_along_axis(margins, worst[..., None], axis=-1)[..., 0]
    longest_side = np.take_along_axis(limits.longest - high < low - limits.shortest, worst[..., None], axis=-1)[..., 0]
    limit = np.where(longest_side, limits.longest, limits.shortest)
    return margins, worst_margin, worst_margin >= -ROUND_OFF * np.abs(limit)


FOUNDATION_COMPONENTS = ("force_x", "force_z", "moment_y")
FOUNDATION_FIGURES = ("mean", "amplitude", "peak")


def feasibility_columns(
    machine: Machine,
    poses: np.ndarray,
    *,
    force_amplitude: np.ndarray,
    frequencies: np.ndarray,
    drive_frequency: np.ndarray,
    foundation: dict,
) -> dict:
    """:meth:`FeasibilityReport.columns` for many designs of one machine at once, as arrays.

    Args:
        machine: The machine the designs share (linear springs: no gas-pressure item).
        poses: Each design's orbit, shape (d, n, the chart's coordinates).
        force_amplitude: Each design's F0 [N], shape (d,).
        frequencies: Each design's undamped natural frequencies [Hz], shape (d, modes).
        drive_frequency: Each design's drive frequency [Hz], shape (d,).
        foundation: {component: {figure: (d,)}} for ``FOUNDATION_COMPONENTS`` and ``FOUNDATION_FIGURES``
            (the load on the foundation, as :func:`foundation_loads` gives it).
    """
    kinematics = inverse_kinematics_of(machine)
    strokes = kinematics.strokes(poses.reshape(-1, poses.shape[-1])).reshape(*poses.shape[:2], -1)
    _, stroke_margin, stroke_ok = stroke_margins(machine, strokes.min(axis=1), strokes.max(axis=1))
    _, _, force_margins, force_ok = actuator_margins(machine, force_amplitude)
    clearance = kinematics.lowest_point(poses)
    condition = worst_condition(kinematics, poses)
    _, distance = resonance_margins(frequencies, drive_frequency)
    items = {
        "strokes": (stroke_ok, stroke_margin),
        "actuator_force": (np.all(force_ok, axis=1), force_margins.min(axis=1)),
        "clearance": (clearance > 0.0, clearance),
        "leg_geometry": (condition < SINGULAR_CONDITION, SINGULAR_CONDITION - condition),
        "resonance": (np.nan_to_num(distance, nan=-1.0) >= RESONANCE_MARGIN, distance - RESONANCE_MARGIN),
        "foundation_loads": (np.ones(len(poses), dtype=bool), np.full(len(poses), np.nan)),
    }
    columns = {"feasible": np.logical_and.reduce([ok for ok, _ in items.values()])}
    for name, (ok, margin) in items.items():
        columns[f"{name}_ok"], columns[f"{name}_margin"] = ok, margin
    for component in FOUNDATION_COMPONENTS:
        for figure in FOUNDATION_FIGURES:
            columns[f"foundation_{component}_{figure}"] = foundation[component][figure]
    return columns


WRENCH_COMPONENTS = ("force_x", "force_y", "force_z", "moment_x", "moment_y", "moment_z")


def harmonic_foundation_loads(wrench_mean: np.ndarray, wrench_amplitudes: np.ndarray) -> dict:
    """The foundation loads of harmonic steady states, W(t) = W0 + Re(W1 e^{iωt}) of the base's
    wrench on the machine (force, moment (..., 6): world axes about the world origin; the load on
    the foundation is −W), as :func:`feasibility_columns` takes them: the mean, the amplitude and
    the peak, mean ± amplitude on the mean's side, of x, z and about y."""
    loads = {}
    for name, index in zip(FOUNDATION_COMPONENTS, (0, 2, 4)):
        mean, amplitude = -wrench_mean[..., index], np.abs(wrench_amplitudes[..., index])
        loads[name] = {"mean": mean, "amplitude": amplitude, "peak": mean + np.where(mean < 0.0, -amplitude, amplitude)}
    return loads


def _strokes(machine: Machine, strokes: np.ndarray) -> Check:
    limits = machine.stroke_limits
    low, high = strokes.min(axis=0), strokes.max(axis=0)
    margins, worst, within = stroke_margins(machine, low, high)
    i = int(np.argmin(margins))
    legs = {leg.name: {"min": float(low[k]), "max": float(high[k]), "margin": float(margins[k])} for k, leg in enumerate(machine.legs)}
    side, value, limit = (
        ("longest", float(high[i]), limits.longest)
        if limits.longest - high[i] < low[i] - limits.shortest
        else ("shortest", float(low[i]), limits.shortest)
    )
    ok, margin = bool(within), float(worst)
    verb = "stays within" if ok else "passes"
    message = (
        f"{machine.legs[i].name} stroke reaches {value * 1e3:+.2f} mm: it {verb} its {side} limit {limit * 1e3:+.2f} mm "
        f"(stroke_limits.{side}) by {abs(margin) * 1e3:.2f} mm"
    )
    return Check("strokes", ok, value, limit, margin, "m", message, {"legs": legs})


def actuator_margins(machine: Machine, force_amplitude: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each actuator's peak demand 2 F0 (its own F0, or the design's ``force_amplitude`` (...) [N])
    against p_supply × A: (demands, available (n_a,), margins, both (..., n_a); each design's
    worst margin is their minimum, within its round-off of the available force)."""
    acting = [leg for leg in machine.legs if leg.is_actuator]
    force_amplitude = np.asarray(force_amplitude, dtype=float)[..., None]
    own = np.array([np.nan if leg.force_amplitude is None else leg.force_amplitude for leg in acting])
    demands = 2.0 * np.where(np.isnan(own), force_amplitude, own)  # the peak of F0 (sin + 1)
    available = np.array([max_force(machine, leg) for leg in acting])
    return demands, available, available - demands, available - demands >= -ROUND_OFF * available


def _actuator_force(machine: Machine) -> Check:
    acting = [leg for leg in machine.legs if leg.is_actuator]
    demands, available, margins, within = actuator_margins(machine, machine.drive.force_amplitude)
    i = int(np.argmin(margins))
    needed = demands / np.array([leg.piston_area for leg in acting])  # gauge supply pressure [Pa]
    actuators = {
        leg.name: {"peak_force": float(demands[k]), "max_force": float(available[k]), "supply_pressure_needed": float(needed[k])}
        for k, leg in enumerate(acting)
    }
    ok = bool(within[i])
    message = (
        f"{acting[i].name} must push {demands[i]:.0f} N at its peak (2 F0) against {available[i]:.0f} N from the "
        f"{machine.pneumatics.supply_pressure / 1e5:g} bar gauge supply (pneumatics.supply_pressure); it needs "
        f"{needed[i] / 1e5:.2f} bar"
    )
    return Check("actuator_force", ok, float(demands[i]), float(available[i]), float(margins[i]), "N", message, {"actuators": actuators})


def _clearance_check(value: float) -> Check:
    ok = value > 0.0
    message = (
        f"the platform's underside comes within {value * 1e3:.2f} mm of the base plate's top"
        if ok
        else f"the platform's underside goes {-value * 1e3:.2f} mm into the base plate (below its top face, z = 0)"
    )
    return Check("clearance", ok, value, 0.0, value, "m", message)


def _leg_geometry(machine, kinematics, poses: np.ndarray) -> Check:
    angles = kinematics.inclinations(poses)  # (n, legs): from the horizontal
    legs = {
        leg.name: {"inclination_min_deg": float(angles[:, i].min()), "inclination_max_deg": float(angles[:, i].max())}
        for i, leg in enumerate(machine.legs)
    }
    condition = float(worst_condition(kinematics, poses))
    ok = condition < SINGULAR_CONDITION
    message = f"the leg-rate Jacobian's condition number reaches {condition:.3g} along the orbit (singular above {SINGULAR_CONDITION:g})"
    return Check("leg_geometry", ok, condition, SINGULAR_CONDITION, SINGULAR_CONDITION - condition, "-", message, {"legs": legs})


def worst_condition(kinematics, poses: np.ndarray) -> np.ndarray:
    """The leg-rate Jacobian's largest condition number over each orbit's poses (..., n, k), shape (...)."""
    return kinematics.condition(poses.reshape(-1, poses.shape[-1])).reshape(poses.shape[:-1]).max(axis=-1)


def resonance_margins(frequencies: np.ndarray, drive: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The drive's relative distance from the nearest undamped natural frequency, from the
    frequencies (..., modes) and the drive (...) [Hz]: (its index (...), the distance (...), NaN
    where a mode is unstable)."""
    distances = np.abs(frequencies - np.asarray(drive)[..., None]) / frequencies
    nearest = np.argmin(np.where(np.isnan(distances), np.inf, distances), axis=-1)
    distance = np.take_along_axis(distances, nearest[..., None], axis=-1)[..., 0]
    return nearest, np.where(np.all(np.isfinite(frequencies), axis=-1), distance, np.nan)


def _resonance(machine: Machine, modes) -> Check:
    if modes is None:
        from pneuvib.exceptions import PneuvibError
        from pneuvib.linear.linear_model import LinearModel

        try:
            modes = LinearModel(machine).modes()
        except PneuvibError as error:  # no loaded equilibrium to linearise about: no natural frequency to keep away from
            return Check(
                "resonance",
                False,
                float("nan"),
                RESONANCE_MARGIN,
                None,
                "-",
                f"no natural frequencies: the linear model finds no static equilibrium ({error})",
            )
    drive = machine.drive.frequency
    if not np.all(np.isfinite(modes.frequencies)):
        return Check(
            "resonance",
            False,
            float("nan"),
            RESONANCE_MARGIN,
            None,
            "-",
            "the loaded equilibrium is unstable: a mode has negative stiffness (no natural frequency)",
            {"natural_frequencies_hz": [float(f) for f in modes.frequencies]},
        )
    nearest, margin = resonance_margins(modes.frequencies, drive)
    nearest, margin = int(nearest), float(margin)
    ok = margin >= RESONANCE_MARGIN
    message = (
        f"the {drive:g} Hz drive is {margin * 100:.1f} % from the nearest natural frequency, "
        f"{modes.frequencies[nearest]:.2f} Hz (modal damping {modes.damping_ratios[nearest]:.2f}); "
        f"{modes.regime}; at least {RESONANCE_MARGIN * 100:.0f} % wanted"
    )
    details = {
        "natural_frequencies_hz": modes.frequencies.tolist(),
        "damping_ratios": modes.damping_ratios.tolist(),
        "drive_frequency_hz": drive,
        "regime": modes.regime,
    }
    return Check("resonance", ok, margin, RESONANCE_MARGIN, margin - RESONANCE_MARGIN, "-", message, details)


def foundation_loads(machine, period: PlatformPeriod) -> Check:
    """The force and moment on the foundation along the orbit (see the module's notes): the
    components the chart's motion excites (:attr:`~pneuvib.model.pose_chart.PoseChart.wrench_axes`:
    a planar machine's force along x and z and moment about y, a spatial one's six), world axes
    about the world origin (z up, on the base plate's top). Informative."""
    model, data, chart = _chain_of(geometry_of(machine))
    omega = period.angular_frequency
    names = tuple(WRENCH_COMPONENTS[axis] for axis in chart.wrench_axes)
    loads = _foundation_wrenches(model, data, chart, period.poses, omega)[:, list(chart.wrench_axes)]
    items = _load_figures(period.times, loads, omega, names)
    weight = -items["force_z"]["mean"]
    if "force_y" in items:
        horizontal = max(items["force_x"]["amplitude"], items["force_y"]["amplitude"])
        moment = max(items[name]["amplitude"] for name in names if name.startswith("moment"))
        message = (
            f"the foundation carries {weight:.1f} N on average, ±{items['force_z']['amplitude']:.1f} N vertically and up to "
            f"±{horizontal:.1f} N horizontally at {machine.drive.frequency:g} Hz, and up to ±{moment:.1f} N m about a world axis"
        )
    else:
        message = (
            f"the foundation carries {weight:.1f} N on average, ±{items['force_z']['amplitude']:.1f} N vertically and "
            f"±{items['force_x']['amplitude']:.1f} N horizontally at {machine.drive.frequency:g} Hz, and "
            f"±{items['moment_y']['amplitude']:.1f} N m about y"
        )
    return Check(
        "foundation_loads",
        True,
        float(abs(items["force_z"]["peak"])),
        None,
        None,
        "N",
        message,
        {"units": {"force": "N", "moment": "N m"}, **items},
    )


def _foundation_wrenches(model, data, chart, poses: np.ndarray, omega: float) -> np.ndarray:
    """The wrench on the foundation at each of the steady poses (n, the chart's coordinates) at
    uniform times over one period, (force, moment) in world axes about the world origin [N, N m],
    shape (n, 6): the rates and accelerations by the spectral derivative of the poses, the joints'
    motion from the chart, and minus the sum of the base joints' forces from Pinocchio's RNEA (the
    base pushes the machine; the closures are internal)."""
    import pinocchio as pin

    derivative = _spectral_derivative(len(poses))
    rates = omega * derivative @ poses
    configurations, velocities, accelerations = chart.motion(poses, rates, omega * derivative @ rates)
    roots = [j for j in range(1, model.njoints) if model.parents[j] == 0]  # the joints on the base
    wrenches = np.empty((len(configurations), 6))
    for k, (q, v, a) in enumerate(zip(configurations, velocities, accelerations)):
        pin.rnea(model, data, q, v, a)
        pin.updateGlobalPlacements(model, data)  # RNEA leaves the joints' world placements as they were
        total = pin.Force.Zero()
        for j in roots:
            total += data.oMi[j].act(data.f[j])  # each base joint's force in world axes, about the world origin
        wrenches[k] = -total.vector
    return wrenches


def _load_figures(times: np.ndarray, loads: np.ndarray, omega: float, names: tuple) -> dict:
    """{name: {mean, amplitude, phase, peak}} of each column of ``loads`` (n, len(names)) over one period."""
    items = {}
    for index, name in enumerate(names):
        mean, amplitude, phase = first_harmonic(times, loads[:, index], omega)
        items[name] = {
            "mean": mean,
            "amplitude": amplitude,
            "phase": phase,
            "peak": float(loads[np.argmax(np.abs(loads[:, index])), index]),
        }
    return items


@functools.lru_cache(maxsize=8)
def _chain_of(geometry):
    """(Pinocchio model, its data, the pose chart) of a geometry, built once (a sweep's designs share
    it; another geometry of the same tree updates the last model built rather than building anew)."""
    last = _LAST_MODEL[0] if _LAST_MODEL else None
    if last is not None and type(last.machine) is type(geometry):
        machine_model = last.with_geometry(geometry)
    else:
        machine_model = machine_model_of(geometry)
    _LAST_MODEL[:] = [machine_model]
    return machine_model.model, machine_model.model.createData(), chart_of(machine_model)


_LAST_MODEL: list = []  # the last machine model _chain_of made, the template of the next


@functools.lru_cache(maxsize=8)
def _spectral_derivative(samples: int) -> np.ndarray:
    """d/dθ of the trigonometric interpolant through ``samples`` equally spaced values (for an even
    number, the Nyquist term dropped); built once per number of samples."""
    from pneuvib.steady_state.periodic_orbit import spectral_derivative

    if samples % 2:
        return spectral_derivative(samples)
    wavenumbers = np.fft.fftfreq(samples, d=1.0 / samples)
    wavenumbers[samples // 2] = 0.0
    identity = np.eye(samples)
    return np.real(np.fft.ifft(1j * wavenumbers[:, None] * np.fft.fft(identity, axis=0), axis=0))


def _gas_pressure(machine: Machine, strokes: np.ndarray) -> Check:
    air = machine.pneumatics
    rating = air.atmospheric_pressure + air.max_pressure
    legs, worst = {}, None
    for i, leg in enumerate(machine.legs):
        spring = GasSpring.of_leg(machine, leg)
        p1, p2 = spring.pressures(strokes[:, i])
        high = float(max(p1.max(), p2.max()))
        legs[leg.name] = {"cap_min": float(p1.min()), "cap_max": float(p1.max()), "rod_min": float(p2.min()), "rod_max": float(p2.max())}
        if worst is None or rating - high < worst[1]:
            worst = (leg.name, rating - high, high)
    name, margin, high = worst
    ok = margin >= -ROUND_OFF * rating
    message = (
        f"{name}'s chambers reach {high / 1e5:.2f} bar absolute against the cylinders' rating "
        f"{rating / 1e5:.2f} bar (pneumatics.max_pressure, gauge {air.max_pressure / 1e5:g} bar)"
    )
    return Check("gas_pressure", ok, high, rating, margin, "Pa", message, {"legs": legs})
