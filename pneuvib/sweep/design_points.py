"""The designs a sweep evaluates: a full grid or a Latin hypercube over machine keys."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

from pneuvib.exceptions import InputError
from pneuvib.machine.parameters import Machine


@dataclass(frozen=True)
class GridAxis:
    """One swept machine value.

    Attributes:
        key: Dotted machine key, e.g. ``supports.stiffness``.
        low: Lowest value (SI).
        high: Highest value (SI).
        count: Grid points, >= 1 (1 takes ``low``).
    """

    key: str
    low: float
    high: float
    count: int

    @classmethod
    def parse(cls, text: str, machine: Machine) -> "GridAxis":
        """``KEY=lo:hi:n``, checked against the machine.

        Raises:
            InputError: Malformed text, lo > hi or n <= 0 (key ``grid``); or KEY names no machine value.
        """
        key, sep, spec = text.partition("=")
        parts = spec.split(":")
        if not sep or len(parts) != 3:
            raise InputError("grid", text, "KEY=lo:hi:n, e.g. supports.stiffness=7e4:1.3e5:5")
        try:
            low, high, count = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise InputError("grid", text, "KEY=lo:hi:n with numbers lo and hi and an integer n") from None
        if low > high:
            raise InputError("grid", text, f"lo <= hi (here lo = {low:g} is above hi = {high:g})")
        if count <= 0:
            raise InputError("grid", text, f"a positive number of points n (here {count})")
        machine.with_overrides({key.strip(): low})  # unknown keys and invalid values fail here
        machine.with_overrides({key.strip(): high})
        return cls(key.strip(), low, high, count)

    def values(self) -> np.ndarray:
        """The axis' grid values."""
        return np.linspace(self.low, self.high, self.count) if self.count > 1 else np.array([self.low])


def design_points(axes: Sequence[GridAxis], latin_hypercube: Optional[int] = None, seed: int = 0) -> list[dict]:
    """Design overrides, one dict per point, in a fixed order (the row ids).

    Args:
        axes: The swept keys.
        latin_hypercube: Number of Latin-hypercube samples over the axes' ranges;
            None takes the full grid.
        seed: Seed of the Latin hypercube.
    """
    keys = [axis.key for axis in axes]
    if len(set(keys)) != len(keys):
        raise InputError("grid", ",".join(keys), "each key swept once")
    if latin_hypercube is None:
        return [dict(zip(keys, map(float, combination))) for combination in itertools.product(*(a.values() for a in axes))]
    if latin_hypercube <= 0:
        raise InputError("latin_hypercube", latin_hypercube, "a positive number of samples")
    from scipy.stats import qmc

    unit = qmc.LatinHypercube(d=len(axes), seed=seed).random(latin_hypercube)
    low = np.array([a.low for a in axes])
    high = np.array([a.high for a in axes])
    return [dict(zip(keys, map(float, row))) for row in low + unit * (high - low)]
