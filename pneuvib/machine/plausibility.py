"""Values that are allowed but implausible for this kind of machine: likely unit mistakes.

A machine file is read in SI units, so ``bore = 32`` is a 32 m bore and
``phase_offset = 90`` is 90 rad. Such a value is valid, and pneuvib computes with
it, but it warns (:class:`ImplausibleValueWarning`), naming the key, the value and
the unit it was read in. The thresholds, by unit (and for a bore by its key):

| unit | implausible when | likely meant |
|---|---|---|
| rad | \\|value\\| > 2π | degrees |
| m | \\|value\\| > 5 m (a bore or rod above 0.5 m) | millimetres |
| Hz | value > 1 kHz | rad/s, or a typo |
| Pa | 0 < \\|value\\| < 1000 Pa | bar |
| kg | value > 10 000 kg | grams |
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from typing import Iterator

LARGEST_LENGTH = 5.0  # [m]
LARGEST_BORE = 0.5  # [m], a cylinder's bore or rod diameter
LARGEST_FREQUENCY = 1000.0  # [Hz]
SMALLEST_PRESSURE = 1000.0  # [Pa]: a smaller nonzero pressure is more likely bar
LARGEST_MASS = 10000.0  # [kg]
BORE_KEYS = ("bore", "rod_diameter")


class ImplausibleValueWarning(UserWarning):
    """A machine value that is allowed but implausible for this kind of machine.

    Attributes:
        key: Dotted key, e.g. ``legs.leg1.bore``.
        value: The value as read (SI).
        unit: The unit it was read in.
        reason: Why it looks wrong.
    """

    def __init__(self, key: str, value: float, unit: str, reason: str):
        self.key, self.value, self.unit, self.reason = key, value, unit, reason
        super().__init__(f"{key} = {value!r} is read in {unit}: {reason}; check its unit (machine files are in SI units)")


def implausible_values(machine) -> list[ImplausibleValueWarning]:
    """The implausible values of a machine description (any parameter dataclass), in field order."""
    found = []
    for key, value, unit in _values(machine):
        reason = _reason(key, value, unit)
        if reason:
            found.append(ImplausibleValueWarning(key, value, unit, reason))
    return found


def warn_implausible(machine) -> None:
    """Issue an :class:`ImplausibleValueWarning` for each implausible value of ``machine``."""
    for warning in implausible_values(machine):
        warnings.warn(warning, stacklevel=3)


def _reason(key: str, value: float, unit: str) -> str:
    size = abs(value)
    if unit == "rad" and size > 2.0 * math.pi:
        return f"beyond ±2π ({math.degrees(value):.4g} deg); degrees meant?"
    if unit == "m" and key.rsplit(".", 1)[-1] in BORE_KEYS and size > LARGEST_BORE:
        return f"a cylinder above {LARGEST_BORE:g} m; millimetres meant?"
    if unit == "m" and size > LARGEST_LENGTH:
        return f"a length above {LARGEST_LENGTH:g} m; millimetres meant?"
    if unit == "Hz" and value > LARGEST_FREQUENCY:
        return f"a drive above {LARGEST_FREQUENCY:g} Hz"
    if unit == "Pa" and 0.0 < size < SMALLEST_PRESSURE:
        return f"below {SMALLEST_PRESSURE:g} Pa ({value * 1e-5:.3g} bar); bar meant?"
    if unit == "kg" and value > LARGEST_MASS:
        return f"above {LARGEST_MASS:g} kg; grams meant?"
    return ""


def _values(instance, prefix: str = "") -> Iterator[tuple[str, float, str]]:
    """(dotted key, number, unit) for every number of a parameter dataclass, vectors entry by entry."""
    for field in dataclasses.fields(instance):
        value = getattr(instance, field.name)
        key = prefix + field.name
        if dataclasses.is_dataclass(value):
            yield from _values(value, key + ".")
        elif isinstance(value, tuple) and value and dataclasses.is_dataclass(value[0]):
            for index, item in enumerate(value):
                yield from _values(item, f"{key}.{getattr(item, 'name', index)}.")
        elif isinstance(value, tuple):
            unit = field.metadata.get("unit", "")
            for entry in value:
                if isinstance(entry, (int, float)) and not isinstance(entry, bool):
                    yield key, float(entry), unit
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            yield key, float(value), field.metadata.get("unit", "")
