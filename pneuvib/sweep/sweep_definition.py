"""What a sweep evaluates, and the key that names each of its designs.

A sweep is defined by its base machine, its swept keys and how they are
sampled (a full grid or a Latin hypercube), its steady-state method and that
method's options. Every design is named by a key made of the method, the
method's options and every override with its value (12 significant digits,
so that a value computed two ways is one design), so that a dataset can be
resumed or extended and still hold each design exactly once.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, Mapping, Optional, Sequence

from pneuvib.exceptions import InputError
from pneuvib.steady_state.methods import METHODS as STEADY_STATE_METHODS
from pneuvib.sweep.design_points import GridAxis, design_points

METHODS = tuple(m for m in STEADY_STATE_METHODS if m != "auto")  # a sweep's rows each say which method made them
# Each method's options and their defaults (time: relative period-to-period change, most
# periods, integration steps per period; periodic: harmonics of the collocation).
METHOD_OPTIONS = {
    "linear": {},
    "periodic": {"harmonics": None},  # None: the collocation's default for the machine's drive model
    "time": {"tolerance": 1e-6, "max_periods": 200, "steps_per_period": 64},
}
FORMAT = 1  # version of the manifest's layout


def design_key(method: str, options: Mapping[str, Any], overrides: Mapping[str, float]) -> str:
    """The canonical name of one design: method, options and overrides, as compact sorted JSON."""
    rounded = {key: float(format(float(value), ".12g")) for key, value in overrides.items()}
    return json.dumps({"method": method, "options": dict(options), "overrides": rounded}, sort_keys=True, separators=(",", ":"))


@dataclass(frozen=True)
class SweepDefinition:
    """One run's definition of a sweep.

    Attributes:
        machine: The base machine as plain data (``Machine.to_dict()``); each
            design overrides the swept keys.
        axes: The swept keys with their ranges.
        method: One of ``METHODS``.
        options: The method's options (``METHOD_OPTIONS`` fills the defaults).
        latin_hypercube: Number of Latin-hypercube samples over the axes'
            ranges, or None for the full grid.
        seed: Seed of the Latin hypercube.

    Raises:
        InputError: An unknown method or option; a key swept twice, or a Latin hypercube of no samples.
    """

    machine: dict
    axes: tuple[GridAxis, ...]
    method: str = "linear"
    options: dict = field(default_factory=dict)
    latin_hypercube: Optional[int] = None
    seed: int = 0

    def __post_init__(self):
        if self.method not in METHODS:
            raise InputError("method", self.method, "one of " + ", ".join(METHODS))
        allowed = METHOD_OPTIONS[self.method]
        unknown = sorted(set(self.options) - set(allowed))
        if unknown:
            raise InputError(
                f"options.{unknown[0]}",
                self.options[unknown[0]],
                f"an option of the {self.method} method: {', '.join(allowed) or 'it has none'}",
            )
        object.__setattr__(self, "options", {**allowed, **self.options})
        object.__setattr__(self, "axes", tuple(self.axes))
        self.designs()  # the whole definition checked (repeated keys, the sample count) before anything is written

    @property
    def keys(self) -> tuple[str, ...]:
        """The swept machine keys, in axis order."""
        return tuple(axis.key for axis in self.axes)

    def designs(self) -> list[dict]:
        """The designs' overrides, one dict per design, in a fixed order."""
        return design_points(self.axes, self.latin_hypercube, self.seed)

    def key(self, overrides: Mapping[str, float]) -> str:
        """The design key of ``overrides`` under this definition's method and options."""
        return design_key(self.method, self.options, overrides)

    def sampling(self) -> dict:
        """How the designs are sampled, as JSON data."""
        axes = [{"key": a.key, "low": a.low, "high": a.high, "count": a.count} for a in self.axes]
        if self.latin_hypercube is None:
            return {"kind": "grid", "axes": axes}
        return {"kind": "latin_hypercube", "samples": self.latin_hypercube, "seed": self.seed, "axes": axes}

    def manifest(self, runs: Sequence[dict] = ()) -> dict:
        """The dataset's record of its definition: what every design shares, and each run's sampling."""
        sampling = self.sampling()
        return {
            "format": FORMAT,
            "machine": self.shared_machine(),
            "swept_keys": list(self.keys),
            "method": self.method,
            "options": self.options,
            "runs": list(runs) + ([sampling] if sampling not in runs else []),
        }

    def shared_machine(self) -> dict:
        """The base machine's values that no axis sweeps, as dotted key → value (JSON data)."""
        flat = flatten(json.loads(json.dumps(self.machine)))
        return {key: value for key, value in flat.items() if key not in self.keys}

    def differences(self, manifest: Mapping[str, Any]) -> list[str]:
        """What keeps this run from adding to a dataset with ``manifest``: empty when it may.

        Designs may be added (another grid or more samples over the same keys);
        the base machine, the method, its options and the swept keys must stay.
        """
        found = []
        if manifest.get("format") != FORMAT:
            return [f"the dataset's format is {manifest.get('format')!r}, this pneuvib writes {FORMAT}"]
        if manifest["method"] != self.method:
            found.append(f"method: the dataset has {manifest['method']!r}, this run {self.method!r}")
        if manifest["options"] != self.options:
            found.append(f"method options: the dataset has {manifest['options']}, this run {self.options}")
        if list(manifest["swept_keys"]) != list(self.keys):
            found.append(f"swept keys: the dataset sweeps {', '.join(manifest['swept_keys'])}; this run {', '.join(self.keys)}")
        stored, current = manifest["machine"], self.shared_machine()
        for key in sorted(set(stored) | set(current)):
            if key in self.keys or key in manifest["swept_keys"]:
                continue
            if stored.get(key) != current.get(key):
                found.append(f"machine value {key}: the dataset has {stored.get(key)!r}, this run {current.get(key)!r}")
        return found

    def check(self, manifest: Mapping[str, Any], path: str) -> None:
        """Raise :class:`InputError` unless this run may add to the dataset at ``path``."""
        found = self.differences(manifest)
        if found:
            raise InputError.mismatch(path, found)


def flatten(data: Mapping[str, Any], prefix: str = "") -> dict:
    """Nested machine data → dotted key → value; legs by name (``legs.leg1.bore``)."""
    flat = {}
    for key, value in data.items():
        if key == "legs" and not prefix:
            for leg in value:
                flat.update(flatten({k: v for k, v in leg.items() if k != "name"}, f"legs.{leg['name']}."))
        elif isinstance(value, Mapping):
            flat.update(flatten(value, f"{prefix}{key}."))
        else:
            flat[prefix + key] = value
    return flat
