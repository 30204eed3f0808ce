"""A spatial machine's pivots by search: seeded random layouts screened in closed form, the best checked
by the full linear model.

Coordinates: world frame, z up; base pivots in the world frame on the base plate's top (z = 0),
platform pivots in the platform frame (origin at its CM) on its underside plane (z = 0 there, as
the machine files give them). Each leg's base pivot is drawn on the base plate and its platform
pivot at a horizontal distance from it that inclines the leg within ``inclination``; a pivot
off its plate (``margin`` from the edges) is drawn again.

**Screening** (every sample, vectorised; the legs massless, the platform a uniform plate): the
leg-rate Jacobian J at the reference pose (rows (u_iᵀ, (P_i × u_i)ᵀ), unit vectors u_i along the
legs), its condition number with the rotation columns times ``characteristic_length`` (the issue's
0.425 m), the stiffness k JᵀJ and damping c JᵀJ, the mass diag(m, m, m, I), the static offset
K⁻¹ W under the weight and the mean drive, and the drive's first-harmonic response: frequencies,
offset, tilt, strokes (static + amplitude) and how three-dimensional the motion is (``lateral``:
the larger of the CM's y amplitude and the roll and yaw amplitudes times the characteristic
length, over the largest of the x and z amplitudes).

**Checking** (the ``verify`` best screened layouts): :class:`~pneuvib.linear.linear_model.LinearModel`
with the legs' masses, the springs' geometric stiffness under load and the exact static pose.
Layouts are ranked by how far they miss the aims (0 when they meet them all), then by the
condition number.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from pneuvib.exceptions import InputError, PneuvibError
from pneuvib.machine.layout import box_inertia, plate_size
from pneuvib.machine.spatial_layout import condition_numbers, leg_rate_jacobians
from pneuvib.machine.spatial_machine import SpatialMachine

GRAVITY = 9.81  # [m/s²]


@dataclass(frozen=True)
class LayoutAims:
    """What a layout should reach (the issue's reference-hexapod aims by default).

    Attributes:
        max_condition: The scaled leg-rate Jacobian's condition number at the reference pose [-].
        min_frequency: Every undamped natural frequency at least this [Hz].
        drive_margin: Every natural frequency at least this far from the drive's, relative [-]
            (the feasibility report's resonance margin), whether the aim above is met or not.
        max_offset: The CM's static offset under gravity and the mean drive [m].
        max_tilt: The platform's static tilt [rad].
        min_lateral: The motion's three-dimensionality (see the module's notes) [-].
        characteristic_length: Scales the rotations in the condition number and ``lateral`` [m].
    """

    max_condition: float = 15.0
    min_frequency: float = 20.0
    drive_margin: float = 0.10
    max_offset: float = 2e-3
    max_tilt: float = math.radians(0.5)
    min_lateral: float = 0.1
    characteristic_length: float = 0.425


@dataclass(frozen=True)
class LayoutCandidate:
    """One layout and its figures.

    Attributes:
        machine: The machine with this layout's pivots.
        condition: Condition number [-].
        frequencies: Undamped natural frequencies [Hz], ascending, shape (6,).
        offset, tilt: Static CM offset [m] and tilt [rad].
        stroke: The largest stroke at the nominal drive, static + amplitude [m].
        lateral: Three-dimensionality [-].
        misses: Each aim missed and by how much, relative to its limit (empty when it meets them all).
        checked: True when the figures are the full linear model's, False for the screen's.
    """

    machine: SpatialMachine
    condition: float
    frequencies: np.ndarray
    offset: float
    tilt: float
    stroke: float
    lateral: float
    misses: dict = field(default_factory=dict)
    checked: bool = False

    @property
    def shortfall(self) -> float:
        """The sum of the relative misses (0 when every aim is met)."""
        return float(sum(self.misses.values()))


def search_layouts(
    machine: SpatialMachine,
    *,
    samples: int = 4000,
    verify: int = 8,
    refine: int = 3,
    seed: int = 0,
    aims: LayoutAims = LayoutAims(),
    inclination: tuple[float, float] = (20.0, 60.0),
    margin: float = 0.025,
    evaluations: int = 20000,
) -> list[LayoutCandidate]:
    """Layouts for ``machine``'s legs (its other values kept), best first (see the module's notes).

    Args:
        machine: The spatial machine whose pivots are searched.
        samples: Random layouts screened.
        verify: The best screened ones checked by the full linear model.
        refine: Of those, the best refined first: Powell's method (scipy) on the screen's shortfall
            over the pivots' plate coordinates, within the plates and the inclination range.
        seed: The random generator's seed (the same seed gives the same layouts).
        aims: What to reach.
        inclination: Each leg's angle from the horizontal at the reference pose [deg], (low, high).
        margin: Pivots at least this far inside their plate's edges [m].
        evaluations: The screen's evaluations allowed to each refinement.

    Returns:
        The checked candidates, ranked by their shortfall, then their condition number.

    Raises:
        InputError: A bad count, range or margin.
    """
    for name, value, least in (("samples", samples, 1), ("verify", verify, 1), ("refine", refine, 0), ("evaluations", evaluations, 1)):
        if not (isinstance(value, int) and value >= least):
            raise InputError(name, value, f"an integer >= {least}")
    low, high = inclination
    if not 0.0 < low < high < 90.0:
        raise InputError("inclination", inclination, "(low, high) degrees with 0 < low < high < 90")
    if not 0.0 <= margin < 0.5 * min(machine.base.width, machine.platform.width):
        raise InputError("margin", margin, "a distance [m] from 0 to half the narrower plate's width")
    rng = np.random.default_rng(seed)
    base, pivot = _draw(machine, samples, rng, inclination, margin)
    screened = _screen(machine, base, pivot, aims)
    order = sorted(range(samples), key=lambda i: (screened[i]["shortfall"], screened[i]["condition"]))[: min(verify, samples)]
    layouts = [
        _refined(machine, base[i], pivot[i], aims, inclination, margin, evaluations) if rank < refine else (base[i], pivot[i])
        for rank, i in enumerate(order)
    ]
    candidates = []
    for layout_base, layout_pivot in layouts:
        layout = _with_pivots(machine, layout_base, layout_pivot)
        try:
            candidates.append(check_layout(layout, aims))
        except PneuvibError:
            continue  # no static pose (a direction the screen thought held): not a candidate
    return sorted(candidates, key=lambda c: (c.shortfall, c.condition))


def check_layout(machine: SpatialMachine, aims: LayoutAims = LayoutAims()) -> LayoutCandidate:
    """A layout's figures by the full linear model (the legs' masses, geometric stiffness, exact static pose).

    Raises:
        ComputationError: The legs cannot hold the platform (problem "static equilibrium").
    """
    from pneuvib.linear.linear_model import LinearModel

    model = LinearModel(machine)
    frequencies = model.modes().frequencies
    amplitudes = model.response().amplitudes
    offset = model.equilibrium - model.dynamics.reference_pose
    strokes = np.abs(model.mean_strokes) + np.abs(model.d_strokes @ amplitudes)
    base = np.array([leg.base for leg in machine.legs], dtype=float)
    pivot = np.array([leg.platform for leg in machine.legs], dtype=float)
    condition = float(_conditions(machine, base[None], pivot[None], aims.characteristic_length)[0])
    figures = {
        "condition": condition,
        "frequencies": frequencies,
        "offset": float(np.linalg.norm(offset[:3])),
        "tilt": float(np.linalg.norm(offset[3:])),
        "stroke": float(np.max(strokes)),
        "lateral": _lateral(amplitudes[None], aims)[0],
    }
    return LayoutCandidate(machine=machine, misses=_misses(machine, figures, aims), checked=True, **figures)


def _refined(
    machine: SpatialMachine, base: np.ndarray, pivot: np.ndarray, aims: LayoutAims, inclination, margin: float, evaluations: int = 20000
) -> tuple[np.ndarray, np.ndarray]:
    """One layout refined on the screen (see :func:`search_layouts`): the legs' inclinations outside
    their range count as misses too, relative to the range's width."""
    from scipy.optimize import minimize

    low, high = np.radians(inclination)
    height = machine.geometry.pivot_height

    def unpack(values):
        values = values.reshape(-1, 4)
        layout_base, layout_pivot = np.zeros((1, len(values), 3)), np.zeros((1, len(values), 3))
        layout_base[0, :, :2], layout_pivot[0, :, :2] = values[:, :2], values[:, 2:]
        return layout_base, layout_pivot

    def shortfall(values):
        layout_base, layout_pivot = unpack(values)
        angles = np.arctan2(height, np.linalg.norm(layout_pivot[0, :, :2] - layout_base[0, :, :2], axis=1))
        outside = np.sum(np.maximum(low - angles, 0.0) + np.maximum(angles - high, 0.0)) / (high - low)
        value = _screen(machine, layout_base, layout_pivot, aims)[0]["shortfall"] + outside
        return value if np.isfinite(value) else 1e6

    half = [
        (machine.base.length / 2 - margin),
        (machine.base.width / 2 - margin),
        (machine.platform.length / 2 - margin),
        (machine.platform.width / 2 - margin),
    ]
    start = np.concatenate([base[:, :2], pivot[:, :2]], axis=1).ravel()
    result = minimize(
        shortfall,
        start,
        method="Powell",
        bounds=[(-h, h) for h in half] * len(base),
        options={"maxfev": evaluations, "xtol": 1e-5, "ftol": 1e-9},
    )
    layout_base, layout_pivot = unpack(result.x if result.fun <= shortfall(start) else start)
    return layout_base[0], layout_pivot[0]


def _draw(machine: SpatialMachine, samples: int, rng, inclination, margin) -> tuple[np.ndarray, np.ndarray]:
    """Base and platform pivots (samples, legs, 3) (see the module's notes)."""
    legs, height = len(machine.legs), machine.geometry.pivot_height
    near, far = (height / math.tan(math.radians(angle)) for angle in reversed(inclination))
    base_half = np.array([machine.base.length / 2 - margin, machine.base.width / 2 - margin])
    plate_half = np.array([machine.platform.length / 2 - margin, machine.platform.width / 2 - margin])
    base, pivot = np.zeros((samples, legs, 3)), np.zeros((samples, legs, 3))
    todo = np.ones((samples, legs), dtype=bool)
    while np.any(todo):
        count = int(todo.sum())
        start = rng.uniform(-1, 1, (count, 2)) * base_half
        angle, reach = rng.uniform(0, 2 * math.pi, count), rng.uniform(near, far, count)
        end = start + reach[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
        fits = np.all(np.abs(end) <= plate_half, axis=1)
        rows, columns = np.nonzero(todo)
        base[rows[fits], columns[fits], :2], pivot[rows[fits], columns[fits], :2] = start[fits], end[fits]
        todo[rows[fits], columns[fits]] = False
    return base, pivot


def _jacobians(machine: SpatialMachine, base: np.ndarray, pivot: np.ndarray) -> np.ndarray:
    """The leg-rate Jacobians ∂L/∂(x, y, z, rotation) at the reference pose, (samples, legs, 6)."""
    return leg_rate_jacobians(base, pivot, machine.geometry.pivot_height)


def _conditions(machine, base, pivot, characteristic_length) -> np.ndarray:
    return condition_numbers(_jacobians(machine, base, pivot), characteristic_length)


def _lateral(amplitudes: np.ndarray, aims: LayoutAims) -> np.ndarray:
    size = np.abs(amplitudes)
    out_of_plane = np.maximum(size[:, 1], aims.characteristic_length * np.maximum(size[:, 3], size[:, 5]))
    return out_of_plane / np.maximum(size[:, 0], size[:, 2])


def _screen(machine: SpatialMachine, base: np.ndarray, pivot: np.ndarray, aims: LayoutAims) -> list[dict]:
    """The closed-form figures of every sample (see the module's notes)."""
    n = len(base)
    jacobian = _jacobians(machine, base, pivot)  # (n, legs, 6)
    stiffness = np.array([machine.supports.stiffness if leg.stiffness is None else leg.stiffness for leg in machine.legs])
    k = np.einsum("nli,l,nlj->nij", jacobian, stiffness, jacobian)
    c = machine.supports.damping * np.einsum("nli,nlj->nij", jacobian, jacobian)
    mass = np.zeros((6, 6))
    mass[:3, :3] = machine.platform.mass * np.eye(3)
    mass[3:, 3:] = box_inertia(machine.platform.mass, plate_size(machine.platform))
    drive = machine.drive
    acting = np.array([leg.is_actuator for leg in machine.legs])
    amplitude = np.array(
        [
            (drive.force_amplitude if leg.force_amplitude is None else leg.force_amplitude) if leg.is_actuator else 0.0
            for leg in machine.legs
        ]
    )
    lag = np.array([(leg.phase if leg.phase is not None else drive.phase_offset if leg.actuator == "lag" else 0.0) for leg in machine.legs])
    weight = np.r_[0.0, 0.0, -machine.platform.mass * GRAVITY, 0.0, 0.0, 0.0]
    static_load = weight + np.einsum("nli,l->ni", jacobian, amplitude * acting)
    omega = drive.angular_frequency
    forcing = np.einsum("nli,l->ni", jacobian, amplitude * -1j * np.exp(-1j * lag))
    with np.errstate(all="ignore"):
        offsets = np.linalg.solve(k, static_load[:, :, None])[:, :, 0]
        amplitudes = np.linalg.solve(k - omega**2 * mass + 1j * omega * c, forcing[:, :, None])[:, :, 0]
        squared = np.linalg.eigvals(np.linalg.solve(mass, k))
        frequencies = np.sort(np.sqrt(np.abs(squared.real)), axis=1) / (2.0 * math.pi)
    strokes = np.abs(np.einsum("nli,ni->nl", jacobian, offsets)) + np.abs(np.einsum("nli,ni->nl", jacobian, amplitudes))
    conditions = _conditions(machine, base, pivot, aims.characteristic_length)
    lateral = _lateral(amplitudes, aims)
    screened = []
    for i in range(n):
        figures = {
            "condition": float(conditions[i]),
            "frequencies": frequencies[i],
            "offset": float(np.linalg.norm(offsets[i, :3])),
            "tilt": float(np.linalg.norm(offsets[i, 3:])),
            "stroke": float(np.max(strokes[i])),
            "lateral": float(lateral[i]),
        }
        misses = _misses(machine, figures, aims)
        finite = all(np.all(np.isfinite(value)) for value in figures.values())
        screened.append({**figures, "shortfall": sum(misses.values()) if finite else math.inf})
    return screened


def _misses(machine: SpatialMachine, figures: dict, aims: LayoutAims) -> dict:
    """Each aim a layout misses, by how much relative to its limit."""
    limit = min(machine.stroke_limits.longest, -machine.stroke_limits.shortest)
    checks = {
        "condition": figures["condition"] / aims.max_condition - 1.0,
        "frequency": 1.0 - float(np.min(figures["frequencies"])) / aims.min_frequency,
        "resonance": 1.0 - float(np.min(np.abs(figures["frequencies"] / machine.drive.frequency - 1.0))) / aims.drive_margin,
        "offset": figures["offset"] / aims.max_offset - 1.0,
        "tilt": figures["tilt"] / aims.max_tilt - 1.0,
        "stroke": figures["stroke"] / limit - 1.0,
        "lateral": 1.0 - figures["lateral"] / aims.min_lateral,
    }
    return {name: float(miss) for name, miss in checks.items() if not miss <= 0.0}


def _with_pivots(machine: SpatialMachine, base: np.ndarray, pivot: np.ndarray) -> SpatialMachine:
    legs = tuple(
        replace(leg, base=tuple(float(v) for v in b), platform=tuple(float(v) for v in p))
        for leg, b, p in zip(machine.legs, np.round(base, 4), np.round(pivot, 4))
    )
    return replace(machine, legs=legs)


# The shipped spatial reference machine (pneuvib/machine/reference_hexapod.toml) is this search's best
# layout for the reference machine's values; tests/test_spatial_dynamics.py checks that it still is.
HEXAPOD_SEARCH = {"samples": 20000, "verify": 12, "refine": 8, "seed": 1}


def reference_hexapod_data() -> dict:
    """The spatial reference machine's file data: :func:`hexapod_structure` with its pivots from
    :func:`search_layouts` with ``HEXAPOD_SEARCH``.

    The search's Powell refinement follows round-off on a nonsmooth shortfall, so the pivots it
    returns differ from one processor to another (an AMD EPYC gives another layout than the one
    shipped); the shipped file keeps the layout it was written with, whose figures its header states.
    """
    from pneuvib.machine.machine_file import machine_from_dict

    data = hexapod_structure()
    best = search_layouts(machine_from_dict(data), **HEXAPOD_SEARCH)[0]
    for entry, leg in zip(data["legs"], best.machine.legs):
        entry["base"], entry["platform"] = list(leg.base), list(leg.platform)
    return data


def hexapod_structure() -> dict:
    """The spatial reference machine's file data but its pivots (placeholders): the planar reference
    machine's platform, base, pivot height, bores, leg masses, springs, dampers and drive on six
    spatial legs (four supports, two actuators, lead and lag)."""
    from pneuvib.machine.machine_file import machine_data

    planar = machine_data()
    data = {
        "mobility": "spatial",
        **{key: planar[key] for key in ("platform", "base", "geometry", "leg_masses", "supports")},
        "drive": {key: planar["drive"][key] for key in ("force_amplitude", "phase_offset", "frequency")},
    }
    data["legs"] = [
        {
            "name": leg["name"],
            "base": [0.0, 0.0, 0.0],
            "platform": [0.05 * (i + 1), 0.0, 0.0],
            "bore": leg["bore"],
            **({"actuator": leg["actuator"]} if "actuator" in leg else {}),
        }
        for i, leg in enumerate(sorted(planar["legs"], key=lambda leg: leg["name"]))
    ]
    return data
