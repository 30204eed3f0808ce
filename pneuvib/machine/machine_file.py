"""Reading machine TOML files into validated :class:`Machine` objects.

A machine file has one table per section of :class:`Machine` and one
``[[legs]]`` entry per leg; ``reference_machine.toml`` beside this module is
the reference machine and the default everywhere. Any value can be overridden
with a dotted key: ``supports.stiffness=7e4``, ``leg_masses.piston=1e-6`` or,
for one leg, ``legs.leg1.bore=0.03``.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import tomllib
import typing
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any, Optional, Union

from pneuvib.exceptions import (
    InvalidParameterError,
    MachineFileError,
    MissingKeyError,
    OverrideSyntaxError,
    UnknownKeyError,
)
from pneuvib.machine.parameters import Leg, Machine

REFERENCE_MACHINE_FILE = "reference_machine.toml"


def reference_machine_path() -> Path:
    """Path of the reference machine file shipped with pneuvib."""
    return Path(str(resources.files("pneuvib.machine").joinpath(REFERENCE_MACHINE_FILE)))


def load_machine(
    path: Optional[Union[str, Path]] = None,
    overrides: Union[Mapping[str, Any], Iterable[str]] = (),
) -> Machine:
    """Load and validate a machine file.

    Args:
        path: Machine TOML file; None loads the reference machine.
        overrides: Dotted-key overrides, as a mapping or as ``"KEY=VALUE"``
            strings, e.g. ``["supports.stiffness=7e4"]``.

    Returns:
        The validated, immutable machine description.

    Raises:
        MachineFileError: The file cannot be read or is not valid TOML.
        MissingKeyError, UnknownKeyError, InvalidParameterError: The content
            does not describe a valid machine.
    """
    path = Path(path) if path is not None else reference_machine_path()
    try:
        with open(path, "rb") as stream:
            data = tomllib.load(stream)
    except OSError as error:
        raise MachineFileError(str(path), error.strerror or str(error)) from None
    except tomllib.TOMLDecodeError as error:
        raise MachineFileError(str(path), f"invalid TOML: {error}") from None
    return machine_from_dict(apply_overrides(data, overrides))


def machine_from_dict(data: Mapping[str, Any]) -> Machine:
    """Build a validated :class:`Machine` from nested plain data shaped like the file."""
    machine = _build(Machine, data, "")
    _check_legs(machine)
    return machine


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``"KEY=VALUE"``; VALUE is read as a TOML value, else as a bare string.

    Raises:
        OverrideSyntaxError: There is no ``=`` or no key.
    """
    key, sep, raw = text.partition("=")
    key, raw = key.strip(), raw.strip()
    if not sep or not key or not raw:
        raise OverrideSyntaxError(text)
    try:
        value = tomllib.loads(f"value = {raw}")["value"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def apply_overrides(
    data: Mapping[str, Any], overrides: Union[Mapping[str, Any], Iterable[str]]
) -> dict:
    """A deep copy of ``data`` with dotted-key overrides applied.

    Keys are checked against the machine schema, so an override may set an
    optional key that the file leaves out, but not invent one.

    Raises:
        UnknownKeyError: A key names no parameter (the error lists the valid ones).
        OverrideSyntaxError: A string override is not ``KEY=VALUE``.
    """
    result = copy.deepcopy(dict(data))
    items = overrides.items() if isinstance(overrides, Mapping) else map(parse_override, overrides)
    for key, value in items:
        _set_dotted(result, key, value)
    return result


def _set_dotted(data: dict, key: str, value: Any) -> None:
    parts = key.split(".")
    section = parts[0]
    sections = _field_types(Machine)
    if section not in sections:
        raise UnknownKeyError(key, sections)
    if section == "legs":
        legs = data.get("legs", [])
        names = [leg.get("name") for leg in legs]
        if len(parts) != 3 or parts[1] not in names:
            raise UnknownKeyError(key, [f"legs.{name}.<field>" for name in names])
        table, field_type, name = legs[names.index(parts[1])], Leg, parts[2]
    else:
        if len(parts) != 2:
            raise UnknownKeyError(key, [f"{section}.{f}" for f in _field_types(sections[section])])
        table, field_type, name = data.setdefault(section, {}), sections[section], parts[1]
    if name not in _field_types(field_type):
        raise UnknownKeyError(key, [f"{'.'.join(parts[:-1])}.{f}" for f in _field_types(field_type)])
    table[name] = value


def parameter_unit(key: str) -> str:
    """The SI unit of a dotted machine key, e.g. ``"N/m"`` for ``supports.stiffness`` ("-" if dimensionless).

    Raises:
        UnknownKeyError: The key names no parameter.
    """
    parts = key.split(".")
    sections = _field_types(Machine)
    if parts[0] not in sections:
        raise UnknownKeyError(key, sections)
    cls, name = (Leg, parts[-1]) if parts[0] == "legs" and len(parts) == 3 else (sections[parts[0]], parts[-1])
    if len(parts) != (3 if parts[0] == "legs" else 2) or not dataclasses.is_dataclass(cls) or name not in _field_types(cls):
        raise UnknownKeyError(key, [f"{parts[0]}.{f}" for f in _field_types(cls)] if dataclasses.is_dataclass(cls) else sections)
    field = next(f for f in dataclasses.fields(cls) if f.name == name)
    return field.metadata.get("unit") or "-"


@functools.cache  # type hints of the parameter classes: resolving them dominates loading a machine
def _field_types(cls) -> dict[str, Any]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def _build(cls, table: Any, prefix: str):
    """Instantiate dataclass ``cls`` from ``table``, validating every key."""
    if not isinstance(table, Mapping):
        raise InvalidParameterError(prefix.rstrip("."), table, "a table")
    types = _field_types(cls)
    unknown = set(table) - set(types)
    if unknown:
        raise UnknownKeyError(prefix + sorted(unknown)[0], [prefix + name for name in types])
    values = {}
    for field in dataclasses.fields(cls):
        key = prefix + field.name
        if field.name not in table:
            if field.default is dataclasses.MISSING:
                raise MissingKeyError(key)
            continue
        values[field.name] = _convert(types[field.name], table[field.name], key, field)
    return cls(**values)


def _convert(field_type, value: Any, key: str, field: dataclasses.Field):
    if dataclasses.is_dataclass(field_type):
        return _build(field_type, value, key + ".")
    if typing.get_origin(field_type) is tuple:
        (item_type, _) = typing.get_args(field_type)
        if not isinstance(value, list) or not value:
            raise InvalidParameterError(key, value, "a non-empty array of tables")
        items = []
        for index, item in enumerate(value):
            name = item.get("name", index) if isinstance(item, Mapping) else index
            items.append(_build(item_type, item, f"{key}.{name}."))
        return tuple(items)
    if typing.get_origin(field_type) is Union:  # Optional[X]
        field_type = next(t for t in typing.get_args(field_type) if t is not type(None))
    value = _check_type(field_type, value, key)
    rule = field.metadata.get("rule")
    if rule is not None and not rule.test(value):
        unit = field.metadata.get("unit")
        allowed = rule.description + (f" [{unit}]" if unit and unit != "-" else "")
        raise InvalidParameterError(key, value, allowed)
    return value


def _check_type(field_type, value: Any, key: str):
    if field_type is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InvalidParameterError(key, value, "a number")
        return float(value)
    if field_type is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InvalidParameterError(key, value, "an integer")
        return value
    if field_type is str:
        if not isinstance(value, str) or not value:
            raise InvalidParameterError(key, value, "a non-empty string")
        return value
    raise TypeError(f"unsupported parameter type {field_type!r} for {key}")


def _check_legs(machine: Machine) -> None:
    names = [leg.name for leg in machine.legs]
    for leg in machine.legs:
        if names.count(leg.name) > 1:
            raise InvalidParameterError(f"legs.{leg.name}.name", leg.name, "a name used by one leg only")
        length = math.hypot(leg.platform_x - leg.base_x, machine.geometry.pivot_height)
        if not length > 0.0:
            raise InvalidParameterError(
                f"legs.{leg.name}",
                f"length {length} m",
                "a leg length > 0 (base and platform pivots must differ)",
            )
