"""What a design problem may change: the drive and support values p, and the machine itself.

A design variable is named by its dotted machine-file key. Two kinds:

* **drive and support values**, the design vector p = (F0, Δφ, k, c, ω) of
  every route (:mod:`pneuvib.machine.design_parameters`): ``force_amplitude``
  (``drive.force_amplitude``), ``phase_offset`` (``drive.phase_offset``),
  ``stiffness`` (``supports.stiffness``), ``damping`` (``supports.damping``),
  ``angular_frequency`` (``drive.frequency``, in p as ω = 2π f). The dynamics
  give their derivatives exactly.
* **machine values** (:data:`MACHINE_VARIABLES`): bores, pivots (a spatial
  machine's along y too), the pivot height, the supply pressure, per-leg springs
  and per-actuator drives. The dynamics take them as numbers, through the
  parametric Functions of the machine's structure (exact derivatives); only the
  map from the values to those numbers (pivots to the chart's geometry, bores to
  areas and masses) is differenced (``GEOMETRY_STEP``), checked in the tests
  against central differences of the whole periodic solve.

Pivot variables may be tied in mirrored pairs (``mirror=True``): the leg whose
pivots mirror the varied leg's about the plane x = 0 (a spatial machine's: or
else y = 0) takes the mirrored value, opposite across the plane, equal along it.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from pneuvib.exceptions import InputError
from pneuvib.machine.parameters import Machine

# p's entries by their machine-file keys (ω enters p as 2π × drive.frequency).
DRIVE_KEYS = {
    "drive.force_amplitude": "force_amplitude",
    "drive.phase_offset": "phase_offset",
    "supports.stiffness": "stiffness",
    "supports.damping": "damping",
    "drive.frequency": "angular_frequency",
}
MACHINE_VARIABLES = (
    "legs.<name>.bore",
    "legs.<name>.base_x",
    "legs.<name>.platform_x",
    "legs.<name>.base_y",
    "legs.<name>.platform_y",
    "geometry.pivot_height",
    "pneumatics.supply_pressure",
    "legs.<name>.stiffness",
    "legs.<name>.charge_pressure",
    "legs.<name>.rod_pressure",
    "legs.<name>.force_amplitude",
    "legs.<name>.phase",
)
GEOMETRY_STEP = 1e-6  # relative step of the central differences in the machine values
MIRROR_TOLERANCE = 1e-9  # [m] pivots this close to another leg's mirror image are its mirror
PLAUSIBLE_BORES = (0.016, 0.125)  # [m] ISO 6432 / 15552 cylinder bores, Ø16 to Ø125
ROD_MARGIN = 1.25  # a bore at least this × its rod's diameter
CENTRE_CLEARANCE = 0.025  # [m] ASSUMPTION: a pivot's clevis half-width; mirrored pivots stay 50 mm apart
PIVOT_HEIGHT_RANGE = (0.5, 1.5)  # × the machine's H0
_LEG_KEY = re.compile(
    r"^legs\.([^.]+)\.(bore|base_x|platform_x|base_y|platform_y|stiffness|charge_pressure|rod_pressure|force_amplitude|phase)$"
)
PIVOT_FIELDS = ("base_x", "platform_x", "base_y", "platform_y")


@dataclass(frozen=True)
class DesignVariable:
    """One machine value a design problem varies.

    Attributes:
        name: Its dotted machine key.
        nominal: The machine's value (SI).
        mirror: For a tied pivot, the mirror leg's key, which takes ``mirror_sign`` × value.
        mirror_sign: −1 across the plane of symmetry, +1 along it.
    """

    name: str
    nominal: float
    mirror: Optional[str] = None
    mirror_sign: float = -1.0

    @property
    def scale(self) -> float:
        """The NLP's variable is value / scale [-]: |nominal|, or 1 for a zero nominal."""
        return abs(self.nominal) or 1.0


def variable_name(key: str) -> str:
    """A --vary key → the variable's name: p's entry name for a drive or support key, else the key."""
    return DRIVE_KEYS.get(key, key)


class DesignSpace:
    """The machine values a design problem varies, and the machines they make.

    Args:
        machine: The machine at its nominal design.
        names: Dotted keys of machine values (:data:`MACHINE_VARIABLES`).
        mirror: Tie each varied pivot to its mirror leg.

    Raises:
        InputError: An unknown key, a key with no value to start from, or a pivot
            with no mirror.
    """

    def __init__(self, machine: Machine, names: Sequence[str], *, mirror: bool = False):
        self.machine = machine
        self.variables = tuple(
            DesignVariable(name, machine_value(machine, name), *(mirror_key(machine, name) if mirror else (None,))) for name in names
        )
        mirrored = [v.mirror for v in self.variables if v.mirror is not None]
        for variable in self.variables:
            if variable.name in mirrored:
                raise InputError(
                    "variables", variable.name, "not both legs of a mirrored pair when mirrored (the mirror follows the other)"
                )
        self._machines: dict = {}
        self.bounds: dict = {}

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def nominal(self) -> np.ndarray:
        return np.array([v.nominal for v in self.variables])

    @property
    def scales(self) -> np.ndarray:
        return np.array([v.scale for v in self.variables])

    def overrides(self, values: Sequence[float]) -> dict:
        """Dotted machine key → value for the values ``values`` (in ``variables`` order), mirrors included."""
        result = {}
        for variable, value in zip(self.variables, values):
            result[variable.name] = float(value)
            if variable.mirror is not None:
                result[variable.mirror] = variable.mirror_sign * float(value)
        return result

    def machine_at(self, values: Sequence[float]) -> Machine:
        """The machine with the values ``values`` (cached; validated)."""
        key = tuple(float(v) for v in values)
        if key not in self._machines:
            self._machines[key] = self.machine.with_overrides(self.overrides(key)) if key else self.machine
        return self._machines[key]

    def derivative(self, evaluate, values: np.ndarray) -> np.ndarray:
        """∂evaluate/∂values by central differences (relative step ``GEOMETRY_STEP`` of each value's
        scale), one-sided and second order where a central step would leave the bounds (a pivot at
        its plate's edge); shape (outputs, variables)."""
        values = np.asarray(values, dtype=float)
        columns = []
        for i, variable in enumerate(self.variables):
            step = GEOMETRY_STEP * variable.scale
            low, high = self.bounds.get(variable.name, (-math.inf, math.inf))

            def at(offset):
                shifted = values.copy()
                shifted[i] += offset
                return np.asarray(evaluate(shifted), dtype=float)

            if values[i] + step > high:
                columns.append((3.0 * at(0.0) - 4.0 * at(-step) + at(-2.0 * step)) / (2.0 * step))
            elif values[i] - step < low:
                columns.append((-3.0 * at(0.0) + 4.0 * at(step) - at(2.0 * step)) / (2.0 * step))
            else:
                columns.append((at(step) - at(-step)) / (2.0 * step))
        return np.column_stack(columns) if columns else np.zeros((0, 0))

    def check_bounds(self, bounds: dict) -> None:
        """Bounds (name → (lower, upper)) must contain each value's nominal, the design the optimiser
        starts from; keep pivots on their plates; and keep every leg longer than zero. They become
        the bounds :meth:`derivative` keeps its steps within.

        Raises:
            InputError: Naming the key, the bounds and what is allowed.
        """
        self.bounds = {}
        if not self.variables:  # the machine as it is: nothing to check
            return
        machine = self.machine
        plates = {
            "base_x": machine.base.length / 2.0,
            "platform_x": machine.platform.length / 2.0,
            "base_y": machine.base.width / 2.0,
            "platform_y": machine.platform.width / 2.0,
        }
        for variable in self.variables:
            low, high = bounds[variable.name]
            if not low <= variable.nominal <= high:
                raise InputError(
                    f"limits.{variable.name}",
                    f"{low:g}:{high:g}",
                    f"bounds that contain the machine's value {variable.nominal:g}, the design the optimiser starts from",
                )
            match = _LEG_KEY.match(variable.name)
            if match and match.group(2) in plates:
                half = plates[match.group(2)]
                if low < -half or high > half:
                    plate, axis = match.group(2).split("_")
                    raise InputError(
                        f"limits.{variable.name}",
                        f"{low:g}:{high:g}",
                        f"pivots on the {plate} plate, within ±{half:g} m ({plate}.{'length' if axis == 'x' else 'width'} / 2)",
                    )
        height = self._range(bounds, "geometry.pivot_height", machine.geometry.pivot_height)
        shortest = machine.stroke_limits.shortest
        for leg in machine.legs:
            base = self._range(bounds, f"legs.{leg.name}.base_x", leg.base_x)
            top = self._range(bounds, f"legs.{leg.name}.platform_x", leg.platform_x)
            # at the reference pose the leg spans (platform_x − base_x, H0); its shortest over the bounds
            dx = (top[0] - base[1], top[1] - base[0])
            across = 0.0 if dx[0] <= 0.0 <= dx[1] else min(abs(dx[0]), abs(dx[1]))
            length = math.hypot(across, max(height[0], 0.0))
            if length + shortest <= 0.0:
                raise InputError(
                    f"limits.legs.{leg.name}",
                    f"a reference length down to {length:g} m",
                    f"bounds that keep the leg longer than zero at its shortest stroke ({shortest:g} m, stroke_limits.shortest)",
                )
        self.bounds = {v.name: tuple(bounds[v.name]) for v in self.variables}

    def _range(self, bounds: dict, key: str, value: float) -> tuple[float, float]:
        """A machine value's range over the bounds: its bounds if it varies (or its mirror does), else its value."""
        for variable in self.variables:
            if variable.name == key:
                return bounds[key]
            if variable.mirror == key:
                low, high = sorted(variable.mirror_sign * np.array(bounds[variable.name]))
                return low, high
        return value, value


def machine_value(machine: Machine, key: str) -> float:
    """The value a machine key has in effect (a leg's own value, or the common one it follows).

    Raises:
        InputError: Not a key in :data:`MACHINE_VARIABLES`, or a value with no default.
    """
    allowed = "a drive or support key (" + ", ".join(DRIVE_KEYS) + ") or one of " + ", ".join(MACHINE_VARIABLES)
    if key == "geometry.pivot_height":
        return machine.geometry.pivot_height
    if key == "pneumatics.supply_pressure":
        return machine.pneumatics.supply_pressure
    match = _LEG_KEY.match(key)
    if not match:
        raise InputError("variables", key, allowed)
    name, field = match.groups()
    legs = {leg.name: leg for leg in machine.legs}
    if name not in legs:
        raise InputError("variables", key, "a leg of the machine: " + ", ".join(legs))
    leg = legs[name]
    if not hasattr(leg, field):
        raise InputError("variables", key, "a pivot's x on a planar machine (its legs have no y to vary)")
    value = getattr(leg, field)
    if value is not None:
        return float(value)
    if field in ("force_amplitude", "phase") and not leg.is_actuator:
        raise InputError("variables", key, f"an actuator's drive; {name} is a support")
    if field == "stiffness":
        if leg.charge_pressure is not None:
            raise InputError("variables", key, f"{name}.charge_pressure instead: its charge sets its stiffness")
        return machine.supports.stiffness
    if field == "force_amplitude":
        return machine.drive.force_amplitude
    if field == "phase":
        return machine.drive.phase_offset if leg.actuator == "lag" else 0.0
    raise InputError("variables", key, f"a value set in the machine file (legs.{name}.{field} has none to start from; set it there)")


def mirror_key(machine: Machine, key: str) -> tuple[Optional[str], float]:
    """(the key of the leg whose pivots mirror ``key``'s leg, its sign), or (None, −1) for a non-pivot
    key: about the plane x = 0 (a base_x or platform_x opposite, the rest equal), or on a spatial
    machine, whose legs give vectors, else about y = 0; across the plane the sign is −1, along it +1.

    Raises:
        InputError: A pivot key whose leg has no mirror.
    """
    match = _LEG_KEY.match(key)
    if not match or match.group(2) not in PIVOT_FIELDS:
        return None, -1.0
    legs = {leg.name: leg for leg in machine.legs}
    leg, field = legs[match.group(1)], match.group(2)
    planes = ("x",) if hasattr(leg, "depth_y") else ("x", "y")  # a planar leg's pivots lie in the x–z plane
    for plane in planes:
        for other in machine.legs:
            if other.name != leg.name and all(abs(a - b) < MIRROR_TOLERANCE for a, b in zip(_pivots(other), _pivots(leg, mirrored=plane))):
                return f"legs.{other.name}.{field}", -1.0 if field.endswith("_" + plane) else 1.0
    where = (
        "about x = 0 or y = 0 (opposite across the plane, equal along it)"
        if len(planes) > 1
        else ("about x = 0 (same depth_y, opposite base_x and platform_x)")
    )
    raise InputError("mirror", key, "a leg with a mirror image " + where)


def _pivots(leg, mirrored: Optional[str] = None) -> tuple[float, ...]:
    """A leg's pivot coordinates (a planar leg's base_x, platform_x and depth_y; a spatial one's
    base and platform), reflected about the plane ``mirrored`` = 0."""
    if hasattr(leg, "depth_y"):
        return (-leg.base_x, -leg.platform_x, leg.depth_y) if mirrored == "x" else (leg.base_x, leg.platform_x, leg.depth_y)
    flip = np.array([-1.0, 1.0, 1.0] if mirrored == "x" else [1.0, -1.0, 1.0] if mirrored == "y" else [1.0, 1.0, 1.0])
    return (*(flip * leg.base), *(flip * leg.platform))


def default_machine_bounds(machine: Machine, key: str) -> tuple[float, float]:
    """Plausible limits of a machine value, stated: bores Ø16 to Ø125 mm, and at least 1.25 × the
    rod's diameter (``pneumatics.actuator_rod_diameter`` or ``support_rod_diameter``); pivots on their own half
    of their plates, 25 mm clear of its centre line (``CENTRE_CLEARANCE``, so that mirrored pivots
    keep a clevis width apart); the pivot height 0.5 to 1.5 × H0; the supply 1 bar up to the cylinders' rating
    (``pneumatics.max_pressure``, gauge); charges from atmospheric to the rating; phases over a
    circle; a leg's stiffness ±50 % of its value; an actuator's F0 from 0 to what the rating can
    push (2 F0 ≤ p_max A)."""
    value = machine_value(machine, key)
    if key == "geometry.pivot_height":
        return PIVOT_HEIGHT_RANGE[0] * value, PIVOT_HEIGHT_RANGE[1] * value
    if key == "pneumatics.supply_pressure":
        return 1.0e5, machine.pneumatics.max_pressure
    name, field = _LEG_KEY.match(key).groups()
    leg = next(leg for leg in machine.legs if leg.name == name)
    if field == "bore":  # and wider than its rod, by a quarter at least
        rod = machine.pneumatics.actuator_rod_diameter if leg.is_actuator else machine.pneumatics.support_rod_diameter
        return max(PLAUSIBLE_BORES[0], ROD_MARGIN * rod), PLAUSIBLE_BORES[1]
    if field in PIVOT_FIELDS:  # its own half of its plate, clear of the centre line
        plate = machine.base if field.startswith("base") else machine.platform
        half = (plate.length if field.endswith("_x") else plate.width) / 2.0
        return (-half, max(-CENTRE_CLEARANCE, value)) if value < 0.0 else (min(CENTRE_CLEARANCE, value), half)
    if field in ("charge_pressure", "rod_pressure"):
        atmosphere = machine.pneumatics.atmospheric_pressure
        return atmosphere, atmosphere + machine.pneumatics.max_pressure
    if field == "phase":
        return -math.pi, math.pi
    if field == "force_amplitude":
        return 0.0, machine.pneumatics.max_pressure * leg.piston_area / 2.0
    return 0.5 * value, 1.5 * value  # stiffness
